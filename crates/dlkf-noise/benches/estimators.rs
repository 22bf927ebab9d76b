//! Cost of the estimators on a 10⁶-sample record (Table 1 Model 3 gyro noise).

use criterion::{criterion_group, criterion_main, Criterion};
use dlkf_noise::gmwm::{self, GmwmSettings};
use dlkf_noise::{allan_deviation, wavelet_variance, AllanSettings, ModelSpec, WaveletSettings};
use dlkf_sim::error_models::{ErrorModel, Table1Model};
use std::hint::black_box;

fn estimators(c: &mut Criterion) {
    let x = ErrorModel::table1(Table1Model::Model3).series(1_000_000, 1);
    let mut g = c.benchmark_group("1e6 samples");
    g.sample_size(10);
    g.bench_function("wavelet_variance", |b| {
        b.iter(|| {
            wavelet_variance(black_box(&x), &WaveletSettings::default(), &mut |_| {}).unwrap()
        })
    });
    g.bench_function("allan_deviation", |b| {
        b.iter(|| {
            allan_deviation(black_box(&x), 0.01, &AllanSettings::default(), &mut |_| {}).unwrap()
        })
    });
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
    let spec = ModelSpec::parse("gm+gm+gm").unwrap();
    g.bench_function("gmwm_fit_gm+gm+gm", |b| {
        b.iter(|| gmwm::fit(black_box(&wv), &spec, &GmwmSettings::default(), &mut |_| {}).unwrap())
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // no plots: criterion's plotters backend panics where no system font is installed
    config = Criterion::default().without_plots();
    targets = estimators
}
criterion_main!(benches);
