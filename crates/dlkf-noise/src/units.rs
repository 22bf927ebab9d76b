//! Unit conversions between per-sample model parameters and the usual sensor specifications.
//!
//! Per-sample parameters (Table 1 style) are in the record's unit u (e.g. rad/s) and its square;
//! the physical forms below need the sample rate `fs` (Hz) (`ts = 1/fs`).

use crate::process::{GaussMarkov, Term};

/// Degrees per radian.
pub const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

/// Angle random walk / noise density from a rad/s/√Hz (= rad/√s) value to °/√h.
pub fn rad_per_sqrt_s_to_deg_per_sqrt_h(n: f64) -> f64 {
    n * DEG_PER_RAD * 60.0
}

/// A rate from rad/s to °/h (bias instability).
pub fn rad_per_s_to_deg_per_h(b: f64) -> f64 {
    b * DEG_PER_RAD * 3600.0
}

/// Rate random walk from rad/s/√s to °/h/√h.
pub fn rad_per_s_sqrt_s_to_deg_per_h_sqrt_h(k: f64) -> f64 {
    k * DEG_PER_RAD * 3600.0 * 60.0
}

/// Rate ramp from rad/s² to °/h².
pub fn rad_per_s2_to_deg_per_h2(r: f64) -> f64 {
    r * DEG_PER_RAD * 3600.0 * 3600.0
}

/// Noise density (u/√Hz) of white noise with per-sample variance `sigma2` (u²) at `fs` (Hz):
/// `N = σ √ts`.
pub fn white_density(sigma2: f64, fs: f64) -> f64 {
    (sigma2 / fs).sqrt()
}

/// Per-sample standard deviation (u) of white noise of density `n` (u/√Hz) at `fs` (Hz).
pub fn white_std_from_density(n: f64, fs: f64) -> f64 {
    n * fs.sqrt()
}

/// A term in physical units at sample rate `fs` (Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhysicalTerm {
    /// White noise: density N (u/√Hz) (the IEEE angle random walk for a gyro).
    White {
        /// Density (u/√Hz).
        density: f64,
    },
    /// Quantisation: IEEE Q (u·s) (`√Q² · ts`).
    Quantization {
        /// Q (u·s).
        q: f64,
    },
    /// Random walk: IEEE K (u/√s) (`γ √fs`).
    RandomWalk {
        /// K (u/√s).
        k: f64,
    },
    /// Drift: IEEE rate ramp R (u/s) (`ω fs`).
    Drift {
        /// R (u/s).
        r: f64,
    },
    /// Gauss–Markov: correlation time and stationary standard deviation.
    GaussMarkov {
        /// Correlation time `1/β` (s).
        correlation_time_s: f64,
        /// Stationary standard deviation σ_GM (u).
        std: f64,
    },
}

/// Converts a per-sample term to physical units at `fs` (Hz). An AR1 with φ outside (0, 1)
/// has no Gauss–Markov equivalent and gives `None`.
pub fn physical(term: &Term, fs: f64) -> Option<PhysicalTerm> {
    Some(match *term {
        Term::White { sigma2 } => PhysicalTerm::White {
            density: white_density(sigma2, fs),
        },
        Term::Quantization { q2 } => PhysicalTerm::Quantization { q: q2.sqrt() / fs },
        Term::RandomWalk { gamma2 } => PhysicalTerm::RandomWalk {
            k: (gamma2 * fs).sqrt(),
        },
        Term::Drift { omega } => PhysicalTerm::Drift { r: omega * fs },
        Term::Ar1 { phi, sigma2 } => {
            let gm = GaussMarkov::from_ar1(phi, sigma2, 1.0 / fs)?;
            PhysicalTerm::GaussMarkov {
                correlation_time_s: gm.correlation_time_s(),
                std: gm.variance.sqrt(),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_white_noise_converts_to_the_paper_arw() {
        // method-notes §5.5: σ² = 4.654064e-6 (rad/s)² at 100 Hz → N = 2.157e-4 rad/√s = 0.742 °/√h.
        let n = white_density(4.654064e-6, 100.0);
        assert!((n - 2.157e-4).abs() < 1e-7);
        assert!((rad_per_sqrt_s_to_deg_per_sqrt_h(n) - 0.742).abs() < 1e-3);
        assert!((white_std_from_density(n, 100.0).powi(2) - 4.654064e-6).abs() < 1e-15);
    }

    #[test]
    fn table1_slow_component_has_the_documented_correlation_time() {
        let p = physical(
            &Term::Ar1 {
                phi: 0.9990636,
                sigma2: 9.246705e-12,
            },
            100.0,
        )
        .unwrap();
        let PhysicalTerm::GaussMarkov {
            correlation_time_s,
            std,
        } = p
        else {
            unreachable!()
        };
        assert!(
            (correlation_time_s - 10.67).abs() < 0.01,
            "{correlation_time_s}"
        );
        assert!((std * std - 4.94e-9).abs() < 0.01e-9);
    }

    #[test]
    fn random_walk_and_ramp_conversions() {
        let PhysicalTerm::RandomWalk { k } =
            physical(&Term::RandomWalk { gamma2: 1e-12 }, 100.0).unwrap()
        else {
            unreachable!()
        };
        assert!((k - 1e-5).abs() < 1e-18);
        assert!((rad_per_s_to_deg_per_h(1.0) - 206_264.8).abs() < 0.1);
        assert!(
            (rad_per_s2_to_deg_per_h2(1.0) / rad_per_s_to_deg_per_h(1.0) - 3600.0).abs() < 1e-9
        );
        // by hand: 1 rad/s/√s = 57.2958° · 3600/h · 60/√h; 1 rad/√s = 57.2958° · 60/√h
        assert!((rad_per_s_sqrt_s_to_deg_per_h_sqrt_h(1.0) - 12_375_888.37).abs() < 0.01);
        assert!((rad_per_sqrt_s_to_deg_per_sqrt_h(1.0) - 3_437.746_8).abs() < 1e-4);
    }
}
