//! Records and models the estimators cannot describe fully: a scale without variance, the
//! goodness of fit of a model with drift, intervals that reach beyond a parameter's range.

use dlkf_noise::gmwm::{self, GmwmSettings, ParameterEstimate};
use dlkf_noise::{wavelet_variance, ModelSpec, NoiseError, TermKind, WaveletSettings};
use dlkf_sim::error_models::{ErrorModel, ErrorTerm};

fn fit(x: &[f64], spec: &str) -> dlkf_noise::Result<gmwm::GmwmFit> {
    let wv = wavelet_variance(x, &WaveletSettings::default(), &mut |_| {})?;
    let spec = ModelSpec::parse(spec).unwrap();
    gmwm::fit(&wv, &spec, &GmwmSettings::default(), &mut |_| {})
}

/// A record alternating ±1 has no variance at τ = 4 and beyond: a data problem, not a setting.
#[test]
fn a_scale_without_variance_is_named_as_a_data_problem() {
    let x: Vec<f64> = (0..4096)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let e = fit(&x, "wn").unwrap_err();
    assert_eq!(e, NoiseError::ZeroVariance { tau: 4 });
    assert!(
        e.to_string().contains("(a constant or saturated record?)"),
        "{e}"
    );
}

/// A model with `dr` has a χ² like any other (`rᵀΣ⁺r` on rank Σ = J − p dof), and on its own
/// record it does not reject it.
#[test]
fn a_model_with_drift_has_a_chi_square() {
    let x = ErrorModel::new(vec![
        ErrorTerm::White { sigma: 1.0 },
        ErrorTerm::Drift { slope: 1e-5 },
    ])
    .series(100_000, 3);
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
    let with_drift = fit(&x, "wn+dr").unwrap();
    assert_eq!(with_drift.dof, wv.len() as i64 - 2);
    assert!(with_drift.chi_square.is_some_and(|c| c >= 0.0));
    assert!(
        with_drift.p_value.is_some_and(|p| p > 0.01),
        "{with_drift:?}"
    );
    let without = fit(&x, "wn+rw").unwrap();
    assert!(without.chi_square.is_some() && without.p_value.is_some());
}

fn estimate(name: &'static str, kind: TermKind, ci: (f64, f64)) -> ParameterEstimate {
    ParameterEstimate {
        term: 0,
        kind,
        name,
        estimate: (ci.0 + ci.1) / 2.0,
        std_error: Some((ci.1 - ci.0) / 3.92),
        ci_low: Some(ci.0),
        ci_high: Some(ci.1),
    }
}

/// A φ's interval is clipped to [0, 1], a variance's at 0; one inside its range is unchanged.
#[test]
fn clipped_intervals_lie_in_the_parameter_range() {
    let phi = estimate("phi", TermKind::Ar1, (-0.06, 1.02));
    assert_eq!(phi.clipped_interval(), Some([0.0, 1.0]));
    let sigma2 = estimate("sigma2", TermKind::White, (-5.36e-6, 8.72e-6));
    assert_eq!(sigma2.clipped_interval(), Some([0.0, 8.72e-6]));
    let inside = estimate("phi", TermKind::Ar1, (0.2, 0.4));
    assert_eq!(inside.clipped_interval(), Some([0.2, 0.4]));
    let loose = ParameterEstimate {
        ci_low: None,
        ci_high: None,
        std_error: None,
        ..inside
    };
    assert_eq!(loose.clipped_interval(), None);
}

/// Within the CLI's reading limit (1e±75) the fit is exact up to the unit: white noise scaled by
/// 1e±74 gives the unscaled estimate and interval scaled by 1e±148.
#[test]
fn a_scale_of_1e74_either_way_changes_nothing_but_the_unit() {
    let x = ErrorModel::new(vec![ErrorTerm::White { sigma: 1.0 }]).series(100_000, 4);
    let reference = &fit(&x, "wn").unwrap().parameters[0];
    for scale in [1e74, 1e-74] {
        let scaled: Vec<f64> = x.iter().map(|v| v * scale).collect();
        let p = &fit(&scaled, "wn").unwrap().parameters[0];
        let unit = scale * scale;
        for (a, b) in [
            (p.estimate, reference.estimate),
            (p.ci_low.unwrap(), reference.ci_low.unwrap()),
            (p.ci_high.unwrap(), reference.ci_high.unwrap()),
        ] {
            assert!((a / unit / b - 1.0).abs() < 1e-6, "{scale}: {a} vs {b}");
        }
    }
}
