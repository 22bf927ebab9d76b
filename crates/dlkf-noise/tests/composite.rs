//! A composite of white noise, quantisation noise (the gmwm QN process, which the simulator does
//! not generate) and drift, fitted with the model string "wn+qn+dr".

use dlkf_noise::gmwm::{self, GmwmSettings};
use dlkf_noise::{wavelet_variance, ModelSpec, WaveletSettings};
use dlkf_sim::error_models::{ErrorModel, ErrorTerm};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn white_quantisation_and_drift_are_recovered() {
    let (sigma2, q2, omega): (f64, f64, f64) = (1.0, 4.0, 1e-5);
    let n = 1_000_000;
    let mut x = ErrorModel::new(vec![
        ErrorTerm::White {
            sigma: sigma2.sqrt(),
        },
        ErrorTerm::Drift { slope: omega },
    ])
    .series(n, 5);
    // QN: √Q² (U_{t+1} − U_t), U = √12 (Unif(0,1) − ½) of unit variance.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let u: Vec<f64> = (0..=n)
        .map(|_| 12f64.sqrt() * (rng.random::<f64>() - 0.5))
        .collect();
    for (t, v) in x.iter_mut().enumerate() {
        *v += q2.sqrt() * (u[t + 1] - u[t]);
    }
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
    let spec = ModelSpec::parse("wn+qn+dr").unwrap();
    let fit = gmwm::fit(&wv, &spec, &GmwmSettings::default(), &mut |_| {}).unwrap();
    for (p, truth) in fit.parameters.iter().zip([sigma2, q2, omega]) {
        let (lo, hi) = (p.ci_low.unwrap(), p.ci_high.unwrap());
        eprintln!(
            "{} {:e} [{lo:e}, {hi:e}] truth {truth:e}",
            p.name, p.estimate
        );
        assert!(
            lo <= truth && truth <= hi,
            "{}: {truth} not in [{lo}, {hi}]",
            p.name
        );
        assert!(hi - lo < 0.2 * truth, "{}: interval too wide", p.name);
    }
}
