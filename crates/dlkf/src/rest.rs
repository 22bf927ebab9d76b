//! Gyro bias estimation at rest (beyond the paper): a rest detector on gyro and accelerometer
//! steadiness and a scalar-covariance Kalman filter on the bias.

use crate::real::{max, min};
use crate::state::{BiasState, RestState};
use crate::vector::{from_na, to_na};
use crate::{Real, RestBias};
use nalgebra::Vector3;

/// The gain `dt/τ` of a first-order low-pass, at most 1.
pub(crate) fn lowpass_gain<T: Real>(dt: T, tau: T) -> T {
    min(dt / tau, T::one())
}

/// `max(a, 1/n)`: a low-pass gain `a` with the growing-memory floor of the `n`-th sample (the
/// running mean while `1/n` is the larger). The division is taken only while the floor applies,
/// i.e. in the first `≈ τ/dt` samples.
#[inline(always)]
pub(crate) fn growing_memory_gain<T: Real>(a: T, n: T) -> T {
    if a * n >= T::one() {
        a
    } else {
        T::one() / n
    }
}

impl<T: Real> RestState<T> {
    /// Feeds one gyro sample (bias included, rad/s) to the gyro low-pass.
    pub(crate) fn feed_gyro(&mut self, s: &RestBias<T>, gyro: &Vector3<T>, dt: T) {
        let lp = to_na(self.gyro_lowpass);
        self.gyro_lowpass = from_na(&(lp + (gyro - lp) * lowpass_gain(dt, s.filter_time)));
    }

    /// Feeds one accelerometer sample (m/s²) with the last gyro sample and time step; returns
    /// whether the sensor is at rest: every sample within the deviation thresholds of its
    /// low-pass and the low-passed rate below `max_rate`, continuously for `min_duration`.
    pub(crate) fn feed_accel(
        &mut self,
        s: &RestBias<T>,
        accel: &Vector3<T>,
        gyro: &Vector3<T>,
        dt: T,
    ) -> bool {
        let Some(alp) = self.accel_lowpass.map(to_na) else {
            self.accel_lowpass = Some(from_na(accel));
            return false;
        };
        let alp = alp + (accel - alp) * lowpass_gain(dt, s.filter_time);
        self.accel_lowpass = Some(from_na(&alp));
        let glp = to_na(self.gyro_lowpass);
        let sq = |x: T| x * x;
        let steady = (gyro - glp).norm_squared() < sq(s.max_gyro_deviation)
            && (accel - alp).norm_squared() < sq(s.max_accel_deviation)
            && glp.norm_squared() < sq(s.max_rate);
        self.steady_time = if steady {
            self.steady_time + dt
        } else {
            T::zero()
        };
        self.at_rest = self.steady_time >= s.min_duration;
        self.at_rest
    }
}

/// How long the samples at rest must disagree with the bias estimate (outside the bias filter's
/// gate) while agreeing with each other (each within 5σ of the gyro noise of their mean), in a
/// row, before they are taken for a new bias, s: the estimate's variance then goes back to the
/// initial one, so that the next samples pass the gate and are learned.
///
/// Once the estimate has converged the gate admits about 0.5 °/s, so a bias that changed since
/// (a shock, a power cycle with a stale `set_bias`), or a wrong one learned from a slow rotation
/// that the detector took for rest, was rejected at every rest until the random walk had regrown
/// the variance: a step of 0.75–1.5 °/s per axis was not learned within 60 s of rest, one of
/// 2.5 °/s not within an hour. The start of a move changes its rate within a second; a slow
/// swing that the detector calls rest keeps its rate near the peak of its sine for a while (a
/// 10° swing with a 40 s period within 0.6 °/s for 12 s; a 20° one of 60 s for 22 s): with 10 s
/// those two were learned as bias (5.6° and 6.4° of tilt against 1.7° and 2.4°), with 30 s none
/// of the five swings tested (docs/extensions.md §2). A steady turn that slow is learned, as it
/// would be at the first rest.
pub const BIAS_REOPEN_TIME: f64 = 30.0;

impl<T: Real> BiasState<T> {
    /// The initial estimate: zero bias with the settings' initial uncertainty.
    pub(crate) fn initial(s: &RestBias<T>) -> Self {
        Self {
            bias: [T::zero(); 3],
            variance: s.initial_std * s.initial_std,
            ..Self::default()
        }
    }

    /// Random-walk growth of the variance over `dt` seconds, up to the initial uncertainty (the
    /// prior on any sensor's bias).
    pub(crate) fn predict(&mut self, s: &RestBias<T>, dt: T) {
        let grown = self.variance + s.random_walk * s.random_walk * dt;
        self.variance = min(grown, s.initial_std * s.initial_std);
    }

    /// At rest the gyro measures the bias: `z = ω`, `R = measurement_std²`; the estimate is then
    /// clipped to `±clip` per axis, except on an axis already beyond it (set with
    /// `Dlkf::set_bias`), which keeps its value. `dt`: the time since the previous accelerometer
    /// sample, s.
    pub(crate) fn update_at_rest(&mut self, s: &RestBias<T>, gyro: &Vector3<T>, dt: T) {
        self.widen_after_motion(s);
        let r = s.measurement_std * s.measurement_std;
        let b = to_na(self.bias);
        // innovation gate: a sample that disagrees with the bias estimate by more than its
        // uncertainty allows is motion, not bias (the slow start of a move that the detector,
        // lagging by its low-pass, still calls rest; a slow swing). For the noise the χ² radius
        // of 3 degrees of freedom (p ≈ 0.001); for the estimate's own uncertainty the corner of
        // the box of 4σ per axis: initially 3.5 °/s, beyond the clip's corner, where 4σ in all
        // (2.06 °/s) never let a bias of 1.5 °/s on each axis through
        if (gyro - b).norm_squared() > T::lit(16.0) * (T::lit(3.0) * self.variance + r) {
            self.reject(s, gyro, dt, r);
            return;
        }
        self.candidate_time = T::zero();
        let k = self.variance / (self.variance + r);
        self.set_clipped(&(b + (gyro - b) * k), s.clip);
        self.variance *= T::one() - k;
    }

    /// At the first sample at rest after the bias estimation in motion moved the estimate: the
    /// variance becomes at least the squared length of that move (up to the initial variance),
    /// so that the gate admits the bias the estimate had before, and the move is forgotten.
    /// Without it, a wrong bias learned in motion (a fast turn about a tilted axis, before
    /// `MotionBias::max_rate`) was rejected at the rest that followed for [`BIAS_REOPEN_TIME`],
    /// the tilt of a still sensor drifting meanwhile (9–10° in a review's case).
    // out of line: inlined, it changed the Cortex-M4's opt-level "s" inlining of the whole
    // accelerometer update (+290–420 instructions per update, the paper preset's too, which
    // never calls it); called only at rest
    #[inline(never)]
    fn widen_after_motion(&mut self, s: &RestBias<T>) {
        let moved = to_na(self.moved_in_motion).norm_squared();
        let widened = min(moved, s.initial_std * s.initial_std);
        self.variance = max(self.variance, widened);
        self.moved_in_motion = [T::zero(); 3];
    }

    /// Stores the updated bias estimate `b` (rad/s) clipped to `±clip` per axis, except on an
    /// axis whose estimate lies beyond the clip already (set so with `Dlkf::set_bias`, e.g. from
    /// `dlkf calib gyro`), which keeps its value: the filter's own updates do not undo a
    /// calibration.
    pub(crate) fn set_clipped(&mut self, b: &Vector3<T>, clip: T) {
        for (estimate, updated) in self.bias.iter_mut().zip(b.iter()) {
            if estimate.abs() <= clip {
                *estimate = min(max(*updated, -clip), clip);
            }
        }
    }

    /// A sample at rest outside the gate (`r`: its noise variance): it continues the candidate
    /// when within the noise radius of its mean, else starts a new one; a candidate that lasts
    /// [`BIAS_REOPEN_TIME`] resets the variance to the initial one.
    fn reject(&mut self, s: &RestBias<T>, gyro: &Vector3<T>, dt: T, r: T) {
        let mean = to_na(self.candidate);
        let continues =
            self.candidate_time > T::zero() && (gyro - mean).norm_squared() <= T::lit(25.0) * r;
        if continues {
            let time = self.candidate_time + dt;
            self.candidate = from_na(&(mean + (gyro - mean) * (dt / time)));
            self.candidate_time = time;
        } else {
            (self.candidate, self.candidate_time) = (from_na(gyro), dt);
        }
        if self.candidate_time >= T::lit(BIAS_REOPEN_TIME) {
            self.variance = s.initial_std * s.initial_std;
            self.candidate_time = T::zero();
        }
    }
}
