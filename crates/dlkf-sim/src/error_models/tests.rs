use super::*;

/// Overlapping Allan variance at cluster length `m` samples (method-notes §5.5).
fn allan_variance(x: &[f64], m: usize) -> f64 {
    let mut cum = Vec::with_capacity(x.len() + 1);
    cum.push(0.0);
    for v in x {
        cum.push(cum.last().copied().unwrap_or(0.0) + v);
    }
    let mean = |k: usize| (cum[k + m] - cum[k]) / m as f64;
    let count = x.len() - 2 * m + 1;
    let sum: f64 = (0..count).map(|k| (mean(k + m) - mean(k)).powi(2)).sum();
    0.5 * sum / count as f64
}

/// Log–log slope of the Allan deviation between cluster lengths `m1` and `m2`.
fn adev_slope(x: &[f64], m1: usize, m2: usize) -> f64 {
    let a1 = allan_variance(x, m1).sqrt();
    let a2 = allan_variance(x, m2).sqrt();
    (a2 / a1).ln() / (m2 as f64 / m1 as f64).ln()
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (
        mean,
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0),
    )
}

fn autocorrelation(x: &[f64], lag: usize) -> f64 {
    let (mean, var) = mean_var(x);
    let n = x.len();
    let c: f64 = (0..n - lag)
        .map(|i| (x[i] - mean) * (x[i + lag] - mean))
        .sum();
    c / (n as f64 - 1.0) / var
}

/// Theoretical Haar wavelet variance of AR(1) at scale τ (method-notes §5.2).
fn ar1_wv(phi: f64, s2: f64, tau: f64) -> f64 {
    let h = tau / 2.0;
    s2 * (h - 3.0 * phi - h * phi * phi + 4.0 * phi.powf(h + 1.0) - phi.powf(tau + 1.0))
        / (2.0 * h * h * (1.0 - phi).powi(2) * (1.0 - phi * phi))
}

#[test]
fn white_noise_variance_and_allan_slope() {
    let sigma = 0.5;
    let x = ErrorModel::new(vec![ErrorTerm::White { sigma }]).series(200_000, 1);
    let (mean, var) = mean_var(&x);
    // Relative SE of the variance: sqrt(2/n) = 0.32 %; allow 5 SE.
    assert!((var / (sigma * sigma) - 1.0).abs() < 0.016, "var {var}");
    assert!(
        mean.abs() < 5.0 * sigma / (200_000f64).sqrt(),
        "mean {mean}"
    );
    let slope = adev_slope(&x, 10, 1000);
    assert!((slope + 0.5).abs() < 0.05, "white ADEV slope {slope}");
    // Level: ADEV(m) = σ/√m.
    let adev100 = allan_variance(&x, 100).sqrt();
    assert!(
        (adev100 / (sigma / 10.0) - 1.0).abs() < 0.05,
        "adev(100) {adev100}"
    );
}

#[test]
fn ar1_variance_and_autocorrelation() {
    let (phi, iv) = (0.9, 0.19);
    let x = ErrorModel::new(vec![ErrorTerm::Ar1 {
        phi,
        innovation_variance: iv,
    }])
    .series(200_000, 2);
    let (_, var) = mean_var(&x);
    // Stationary variance 1.0; relative SE ≈ sqrt(2(1+φ²)/((1−φ²)n)) ≈ 1 %.
    assert!((var - 1.0).abs() < 0.05, "var {var}");
    let r1 = autocorrelation(&x, 1);
    let r10 = autocorrelation(&x, 10);
    // Bartlett SE: 0.001 at lag 1, 0.0055 at lag 10.
    assert!((r1 - phi).abs() < 0.006, "lag-1 autocorrelation {r1}");
    assert!(
        (r10 - phi.powi(10)).abs() < 0.03,
        "lag-10 autocorrelation {r10}"
    );
}

#[test]
fn ar1_starts_stationary() {
    // Across seeds, the first sample already has the stationary variance.
    let model = ErrorModel::new(vec![ErrorTerm::Ar1 {
        phi: 0.999,
        innovation_variance: 1.999e-3,
    }]);
    let first: Vec<f64> = (0..4000).map(|s| model.series(1, s)[0]).collect();
    let (_, var) = mean_var(&first);
    // Stationary variance 1.0, relative SE sqrt(2/4000) = 2.2 %.
    assert!((var - 1.0).abs() < 0.12, "first-sample variance {var}");
}

#[test]
fn random_walk_allan_slope_and_level() {
    let gamma = 0.01;
    let x = ErrorModel::new(vec![ErrorTerm::RandomWalk { gamma }]).series(200_000, 3);
    let slope = adev_slope(&x, 10, 1000);
    assert!((slope - 0.5).abs() < 0.1, "random-walk ADEV slope {slope}");
    // AVAR(m) = γ² (2m² + 1)/(6m) for the discrete walk.
    let m = 100.0;
    let expected = gamma * gamma * (2.0 * m * m + 1.0) / (6.0 * m);
    let got = allan_variance(&x, 100);
    assert!(
        (got / expected - 1.0).abs() < 0.25,
        "AVAR(100) {got} vs {expected}"
    );
}

#[test]
fn flicker_theoretical_allan_floor_is_flat() {
    let b = 1.0;
    for m in [10.0, 100.0, 1e3, 1e4, 1e5, 1e6] {
        let avar: f64 = flicker_components(b)
            .map(|(phi, iv)| 2.0 * ar1_wv(phi, iv, 2.0 * m))
            .sum();
        let ratio = avar.sqrt() / b;
        assert!(
            (ratio / 0.6643 - 1.0).abs() < 0.04,
            "m = {m}: ADEV/B = {ratio}"
        );
    }
}

#[test]
fn flicker_simulated_allan_floor() {
    let b = 2.0;
    let x = ErrorModel::new(vec![ErrorTerm::Flicker {
        bias_instability: b,
    }])
    .series(1 << 19, 4);
    for m in [30, 300, 3000] {
        let ratio = allan_variance(&x, m).sqrt() / b;
        assert!(
            (ratio / 0.6643 - 1.0).abs() < 0.15,
            "m = {m}: ADEV/B = {ratio}"
        );
    }
    let slope = adev_slope(&x, 30, 3000);
    assert!(slope.abs() < 0.08, "flicker ADEV slope {slope}");
}

#[test]
fn deterministic_terms_and_turn_on_bias() {
    let x = ErrorModel::new(vec![
        ErrorTerm::Drift { slope: 0.25 },
        ErrorTerm::Constant { bias: 1.5 },
    ])
    .series(5, 0);
    assert_eq!(x, vec![1.5, 1.75, 2.0, 2.25, 2.5]);
    let model = ErrorModel::new(vec![ErrorTerm::TurnOnBias { sigma: 3.0 }]);
    let run = model.series(10, 7);
    assert!(
        run.iter().all(|v| *v == run[0]),
        "turn-on bias is constant within a run"
    );
    let biases: Vec<f64> = (0..4000).map(|s| model.series(1, s)[0]).collect();
    let (_, var) = mean_var(&biases);
    assert!(
        (var.sqrt() / 3.0 - 1.0).abs() < 0.06,
        "turn-on bias std {}",
        var.sqrt()
    );
}

#[test]
fn seeds_and_streams() {
    let model = ErrorModel::table1(Table1Model::Model3);
    let a = model.series(1000, 42);
    assert_eq!(a, model.series(1000, 42));
    let streamed: Vec<f64> = model.generator(42, 0).take(1000).collect();
    assert_eq!(a, streamed);
    assert_ne!(a, model.series(1000, 43));
    let other: Vec<f64> = model.generator(42, 1).take(1000).collect();
    assert_ne!(a, other);
}

#[test]
fn table1_presets() {
    let v = |m| -> f64 {
        ErrorModel::table1(m)
            .terms
            .iter()
            .filter_map(|t| t.stationary_variance())
            .sum()
    };
    assert!((v(Table1Model::Model1) - 4.654064e-6).abs() < 1e-15);
    // Model 2: σ²/(1−φ²) = 4.667e-6 (method-notes §5.4).
    assert!(
        (v(Table1Model::Model2) - 4.667e-6).abs() < 2e-9,
        "{}",
        v(Table1Model::Model2)
    );
    let m3 = ErrorModel::table1(Table1Model::Model3);
    assert_eq!(m3.terms.len(), 3);
    // Slow components: stationary variances 4.94e-9 and 3.16e-8 (method-notes §5.4).
    let slow: Vec<f64> = m3.terms[..2]
        .iter()
        .filter_map(|t| t.stationary_variance())
        .collect();
    assert!((slow[0] / 4.94e-9 - 1.0).abs() < 0.01, "{}", slow[0]);
    assert!((slow[1] / 3.16e-8 - 1.0).abs() < 0.01, "{}", slow[1]);
    let x = ErrorModel::table1(Table1Model::Model1).series(100_000, 5);
    let (_, var) = mean_var(&x);
    assert!((var / 4.654064e-6 - 1.0).abs() < 0.03, "{var}");
    for m in [
        Table1Model::Model1,
        Table1Model::Model2,
        Table1Model::Model3,
    ] {
        assert_eq!(ErrorModel::table1(m).validate(), Ok(()));
    }
}

#[test]
fn datasheet_conversions() {
    // ARW 0.742 °/√h at 100 Hz ↔ σ = 2.157e-3 rad/s (method-notes §5.5).
    let ErrorTerm::White { sigma } = ErrorTerm::white_from_arw_deg_per_sqrt_h(0.742, 100.0) else {
        panic!("white expected")
    };
    assert!((sigma / 2.1584e-3 - 1.0).abs() < 1e-3, "{sigma}");
    // 100 µg/√Hz at 100 Hz: 100e-6 · 9.80665 · 10 = 9.80665e-3 m/s².
    let ErrorTerm::White { sigma } = ErrorTerm::white_from_density_ug_per_sqrt_hz(100.0, 100.0)
    else {
        panic!("white expected")
    };
    assert!((sigma - 9.80665e-3).abs() < 1e-15, "{sigma}");
    // 19 °/h ↔ 9.21e-5 rad/s.
    let ErrorTerm::Flicker { bias_instability } = ErrorTerm::flicker_from_deg_per_h(19.0) else {
        panic!("flicker expected")
    };
    assert!((bias_instability - 19.0 * PI / 180.0 / 3600.0).abs() < 1e-18);
    assert!((bias_instability / 9.2115e-5 - 1.0).abs() < 1e-3);
    let ErrorTerm::Flicker { bias_instability } = ErrorTerm::flicker_from_ug(50.0) else {
        panic!("flicker expected")
    };
    assert!((bias_instability - 50e-6 * STANDARD_GRAVITY).abs() < 1e-18);
    // 1 °/h/√h = 8.0808e-8 rad/s/√s; per-sample γ at 100 Hz is a tenth of that.
    let ErrorTerm::RandomWalk { gamma } =
        ErrorTerm::random_walk_from_rrw_deg_per_h_sqrt_h(1.0, 100.0)
    else {
        panic!("random walk expected")
    };
    assert!((gamma / 8.0808e-9 - 1.0).abs() < 1e-4, "{gamma}");
    // Gauss–Markov: T_c = 10 s at 100 Hz → φ = e^{-0.001}; stationary σ preserved.
    let gm = ErrorTerm::gauss_markov(10.0, 0.3, 100.0);
    let ErrorTerm::Ar1 { phi, .. } = gm else {
        panic!("ar1 expected")
    };
    assert!((phi - (-0.001f64).exp()).abs() < 1e-15);
    assert!((gm.stationary_variance().unwrap_or(0.0) - 0.09).abs() < 1e-15);
    assert_eq!(
        ErrorTerm::drift_from_rate_per_s(2.0, 100.0),
        ErrorTerm::Drift { slope: 0.02 }
    );
    let ErrorTerm::White { sigma } = ErrorTerm::white_from_density(0.01, 400.0) else {
        panic!("white expected")
    };
    assert!((sigma - 0.2).abs() < 1e-15);
}

#[test]
fn validation_rejects_bad_parameters() {
    let bad = [
        ErrorTerm::Ar1 {
            phi: 1.0,
            innovation_variance: 1.0,
        },
        ErrorTerm::White { sigma: -1.0 },
        ErrorTerm::RandomWalk { gamma: f64::NAN },
        ErrorTerm::Flicker {
            bias_instability: f64::INFINITY,
        },
    ];
    for t in bad {
        assert!(t.validate(0).is_err(), "{t:?} accepted");
    }
    let e = ErrorModel::new(vec![
        ErrorTerm::White { sigma: 1.0 },
        ErrorTerm::TurnOnBias { sigma: -2.0 },
    ])
    .validate();
    assert_eq!(
        e,
        Err(ErrorModelError::Negative {
            index: 1,
            name: "sigma"
        })
    );
    // Not stationary but still generates finite values.
    let x = ErrorModel::new(vec![ErrorTerm::Ar1 {
        phi: 1.0,
        innovation_variance: 1.0,
    }])
    .series(10, 0);
    assert!(x.iter().all(|v| v.is_finite()));
}

#[test]
fn serde_form() {
    let m: ErrorModel = toml::from_str(
        "terms = [{ type = \"white\", sigma = 0.1 }, { type = \"ar1\", phi = 0.5, innovation_variance = 2.0 }]",
    )
    .expect("parses");
    assert_eq!(
        m.terms[1],
        ErrorTerm::Ar1 {
            phi: 0.5,
            innovation_variance: 2.0
        }
    );
    assert!(toml::from_str::<ErrorModel>("terms = [{ type = \"white\", sigmaa = 0.1 }]").is_err());
}
