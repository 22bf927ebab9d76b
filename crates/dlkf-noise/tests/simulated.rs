//! Validation on simulated records with known parameters (issue 5), using the simulator's
//! generators (`dlkf_sim::error_models`). Each record has 10⁶ samples.
//!
//! Coverage criterion: a parameter must be inside its 95% interval for at least 8 of 10 seeds.
//! With a true coverage of 95%, P(≤ 7 of 10) = 1.2%, so a correct method rarely fails, while
//! intervals half as wide as they should be (true coverage ≈ 66%) fail with probability ≈ 0.7.
//! Calibration criterion: the mean reported standard error is within a factor 2 of the spread of
//! the estimates over the seeds (the sample SD of 10 values is uncertain by ≈ 24%).

use dlkf_noise::gmwm::{self, GmwmFit, GmwmSettings};
use dlkf_noise::units::white_density;
use dlkf_noise::{
    allan_deviation, allan_readout, wavelet_variance, AllanSettings, ModelSpec, ReadoutSettings,
    WaveletSettings,
};
use dlkf_sim::error_models::{ErrorModel, ErrorTerm, Table1Model};

const N: usize = 1_000_000;
const SEEDS: u64 = 10;

fn fit(model: &ErrorModel, spec: &str, seed: u64) -> GmwmFit {
    let x = model.series(N, seed);
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
    gmwm::fit(
        &wv,
        &ModelSpec::parse(spec).unwrap(),
        &GmwmSettings::default(),
        &mut |_| {},
    )
    .unwrap()
}

/// Fits `spec` on `SEEDS` records of `model` and checks coverage of `truth` (per-sample
/// parameters in fit order) and, for the parameters flagged in `calibrated`, the SE calibration.
fn check_coverage(model: &ErrorModel, spec: &str, truth: &[f64], calibrated: &[bool]) {
    let fits: Vec<GmwmFit> = (0..SEEDS).map(|s| fit(model, spec, 100 + s)).collect();
    for (k, &t) in truth.iter().enumerate() {
        let name = fits[0].parameters[k].name;
        let covered = fits
            .iter()
            .filter(|f| {
                let p = &f.parameters[k];
                matches!((p.ci_low, p.ci_high), (Some(lo), Some(hi)) if lo <= t && t <= hi)
            })
            .count();
        let est: Vec<f64> = fits.iter().map(|f| f.parameters[k].estimate).collect();
        let mean = est.iter().sum::<f64>() / est.len() as f64;
        let sd =
            (est.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (est.len() - 1) as f64).sqrt();
        let ses: Vec<f64> = fits
            .iter()
            .filter_map(|f| f.parameters[k].std_error)
            .collect();
        let mean_se = ses.iter().sum::<f64>() / ses.len().max(1) as f64;
        eprintln!("{spec} param {k} ({name}): truth {t:e} mean {mean:e} sd {sd:e} mean SE {mean_se:e} covered {covered}/{SEEDS}");
        assert!(
            covered >= 8,
            "{spec} parameter {k} ({name}) covered in only {covered}/{SEEDS} seeds"
        );
        if calibrated[k] {
            let ratio = mean_se / sd;
            assert!(
                (0.5..=2.0).contains(&ratio),
                "{spec} parameter {k}: SE/SD = {ratio}"
            );
        }
    }
}

#[test]
fn white_noise_wavelet_variance_is_sigma2_over_tau_within_its_interval() {
    let sigma2 = 4.654064e-6;
    let x = ErrorModel::table1(Table1Model::Model1).series(N, 1);
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
    assert_eq!(wv.len(), 19);
    for j in 0..wv.len() {
        let want = sigma2 / wv.tau[j] as f64;
        assert!(
            wv.ci_low[j] <= want && want <= wv.ci_high[j],
            "tau {}: {want:e} not in [{:e}, {:e}]",
            wv.tau[j],
            wv.ci_low[j],
            wv.ci_high[j]
        );
    }
    // The test has teeth: at τ = 2 the interval is narrower than ±1%.
    assert!(wv.ci_high[0] / wv.ci_low[0] < 1.02);
}

#[test]
fn white_noise_fit_covers_the_truth() {
    check_coverage(
        &ErrorModel::table1(Table1Model::Model1),
        "wn",
        &[4.654064e-6],
        &[true],
    );
}

#[test]
fn one_ar1_fit_covers_the_truth() {
    let model = ErrorModel::new(vec![ErrorTerm::Ar1 {
        phi: 0.99,
        innovation_variance: 1e-6,
    }]);
    check_coverage(&model, "ar1", &[0.99, 1e-6], &[true, true]);
}

#[test]
fn table1_model3_fit_covers_the_truth() {
    // Truth sorted by increasing φ, as the fit reports the AR1 terms.
    let truth = [
        3.307696e-2,
        4.658634e-6,
        9.990636e-1,
        9.246705e-12,
        9.999861e-1,
        8.794771e-13,
    ];
    check_coverage(
        &ErrorModel::table1(Table1Model::Model3),
        "gm+gm+gm",
        &truth,
        &[true, true, false, false, false, false],
    );
}

#[test]
fn white_plus_random_walk_fit_covers_the_truth() {
    let (sigma, gamma) = (2e-3, 1e-6);
    let model = ErrorModel::new(vec![
        ErrorTerm::White { sigma },
        ErrorTerm::RandomWalk { gamma },
    ]);
    check_coverage(
        &model,
        "wn+rw",
        &[sigma * sigma, gamma * gamma],
        &[true, true],
    );
}

#[test]
fn allan_readout_recovers_arw_and_bias_instability() {
    // 100 Hz gyro: N = 2.157e-4 rad/s/√Hz (Table 1 white part) and flicker B = 5e-4 rad/s.
    let fs = 100.0;
    let n_true = white_density(4.654064e-6, fs);
    let b_true = 5e-4;
    let model = ErrorModel::new(vec![
        ErrorTerm::white_from_density(n_true, fs),
        ErrorTerm::Flicker {
            bias_instability: b_true,
        },
    ]);
    let x = model.series(N, 7);
    let adev = allan_deviation(&x, 1.0 / fs, &AllanSettings::default(), &mut |_| {}).unwrap();
    let r = allan_readout(&adev, &ReadoutSettings::default()).unwrap();
    let n = r.angle_random_walk.expect("ARW region");
    let b = r.bias_instability.expect("bias-instability floor");
    eprintln!(
        "N {:e} (true {n_true:e}) over {}..{} s; B {:e} (true {b_true:e}) over {}..{} s",
        n.value, n.tau_from_s, n.tau_to_s, b.value, b.tau_from_s, b.tau_to_s
    );
    assert!((n.value / n_true - 1.0).abs() < 0.1);
    assert!((b.value / b_true - 1.0).abs() < 0.1);
}

#[test]
fn allan_deviation_of_white_noise_follows_sigma_over_sqrt_m() {
    let sigma2 = 4.654064e-6;
    let x = ErrorModel::table1(Table1Model::Model1).series(N, 3);
    let adev = allan_deviation(&x, 0.01, &AllanSettings::default(), &mut |_| {}).unwrap();
    let inside = (0..adev.adev.len())
        .filter(|&i| {
            let want = (sigma2 / adev.cluster_lengths[i] as f64).sqrt();
            adev.ci_low[i] <= want && want <= adev.ci_high[i]
        })
        .count();
    // 19 octaves, 95% intervals: at most 3 misses (P < 2% for independent points).
    assert!(
        inside + 3 >= adev.adev.len(),
        "{inside}/{}",
        adev.adev.len()
    );
    let r = allan_readout(&adev, &ReadoutSettings::default()).unwrap();
    let n = r.angle_random_walk.unwrap().value;
    assert!((n / white_density(sigma2, 100.0) - 1.0).abs() < 0.02, "{n}");
}

#[test]
fn goodness_of_fit_separates_models_1_and_3() {
    // On a Table-1 Model-3 record, white noise alone must be rejected and Model 3 accepted.
    let model = ErrorModel::table1(Table1Model::Model3);
    let m1 = fit(&model, "wn", 42);
    let m3 = fit(&model, "gm+gm+gm", 42);
    let (p1, p3) = (m1.p_value.unwrap(), m3.p_value.unwrap());
    eprintln!(
        "wn: chi2 {:?} dof {} p {p1}; gm+gm+gm: chi2 {:?} dof {} p {p3}",
        m1.chi_square, m1.dof, m3.chi_square, m3.dof
    );
    assert!(p1 < 1e-3, "{p1}");
    assert!(p3 > 0.01, "{p3}");
    assert!(m3.objective < m1.objective);
}
