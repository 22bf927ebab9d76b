//! ns per update (with the quaternion output) of Method A (6D and 9D, default and paper
//! settings) and Method B, in f32 and f64, on a simulated record of 10,000 samples held in
//! memory. Run: `cargo bench -p dlkf --bench update`; divide the times by 10,000. The `clock`
//! benchmarks, first and last, give the clock frequency during the run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dlkf::{Dlkf, Real, Settings, Zhu, ZhuSettings};
use std::hint::black_box;

mod common;

use common::{record, run, N};

fn bench_type<T: Real>(c: &mut Criterion, name: &str) {
    let data = record::<T>();
    let mut group = c.benchmark_group(format!("update_{name}"));
    group.throughput(Throughput::Elements(N as u64));
    let presets = [
        ("dual6d", false, Settings::default()),
        ("dual9d", true, Settings::default()),
        ("dual6d_paper", false, Settings::paper()),
        ("dual9d_paper", true, Settings::paper()),
    ];
    for (label, mag, preset) in presets {
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                let s = Settings {
                    magnetic_stage: mag,
                    ..preset
                };
                let mut f = Dlkf::<T>::new(s).expect("valid");
                black_box(run(&mut f, black_box(&data), mag))
            })
        });
    }
    group.bench_function(BenchmarkId::from_parameter("zhu9d"), |b| {
        b.iter(|| {
            let mut f = Zhu::<T>::new(ZhuSettings::default()).expect("valid");
            black_box(run(&mut f, black_box(&data), true))
        })
    });
    group.finish();
}

/// The clock during the run: 1,000 dependent 64-bit multiplications take 3,000 cycles on current
/// x86-64 cores (3 cycles each), so `3000 / ns` is the frequency in GHz, which converts the other
/// figures to cycles (a shared machine's clock varies between runs).
fn clock(c: &mut Criterion, when: &str) {
    // one chain through all iterations, so that the processor cannot overlap them
    let mut x = black_box(3u64);
    c.bench_function(&format!("clock/imul_chain_1000_{when}"), |b| {
        b.iter(|| {
            for _ in 0..1000 {
                x = x.wrapping_mul(x);
            }
            x
        })
    });
}

fn benches(c: &mut Criterion) {
    clock(c, "first");
    bench_type::<f64>(c, "f64");
    bench_type::<f32>(c, "f32");
    clock(c, "last");
}

criterion_group! {
    name = update;
    // no plots: criterion's plotters backend panics where no system font is installed
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(update);
