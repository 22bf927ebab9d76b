//! ns per update (with the quaternion output) of Method A (6D and 9D, default and paper
//! settings) and Method B, in f32 and f64, on a simulated record of 10,000 samples held in
//! memory. Run: `cargo bench -p dlkf --bench update`; divide the times by 10,000. The `clock`
//! benchmarks, first and last, give the clock frequency during the run; `interleaved` times two
//! filters updated side by side (what bounds the update: see docs/speed.md).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dlkf::{Dlkf, OrientationFilter, Real, Settings, Zhu, ZhuSettings};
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

/// Two paper-preset 9D filters (f64) updated side by side in one loop, on the record forwards and
/// backwards: the time per pair of samples. Twice the time of one filter when the update is bound
/// by the number of its instructions; less when chains of dependent operations leave the core
/// room for the other filter's work.
fn bench_interleaved(c: &mut Criterion) {
    let data = record::<f64>();
    let mut group = c.benchmark_group("interleaved_f64");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function(BenchmarkId::from_parameter("dual9d_paper_x2"), |b| {
        b.iter(|| {
            let new = || Dlkf::<f64>::new(Settings::paper()).expect("valid");
            let (mut f, mut g) = (new(), new());
            let d = black_box(&data);
            let mut acc = 0.0;
            for (x, y) in d.iter().zip(d.iter().rev()) {
                f.update(x.0, x.1, Some(x.2), 0.01);
                g.update(y.0, y.1, Some(y.2), 0.01);
                for e in [f.estimate(), g.estimate()].into_iter().flatten() {
                    acc += black_box(e.best_quaternion()).w;
                }
            }
            acc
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
    bench_interleaved(c);
    clock(c, "last");
}

criterion_group!(update, benches);
criterion_main!(update);
