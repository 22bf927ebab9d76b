//! ns per update (with the quaternion output) of Method A (6D and 9D, default and paper
//! settings) and Method B, in f32 and f64, on a simulated record of 10,000 samples held in
//! memory, and of the peer filters (VQF, Madgwick, Mahony, Fusion: crates/dlkf-peers) on the same
//! record in the same run. Run: `cargo bench -p dlkf --bench update`; divide the times by 10,000.
//! The `clock` benchmarks, first and last, give the clock frequency during the run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dlkf::{Dlkf, Real, Settings, Zhu, ZhuSettings};
use std::hint::black_box;

mod common;

use common::{record, run, DT, N};
use criterion::measurement::WallTime;
use criterion::BenchmarkGroup;
use dlkf_peers as peers;

fn bench_type<T: Real + peers::AhrsReal>(
    c: &mut Criterion,
    name: &str,
    more_peers: impl FnOnce(&mut BenchmarkGroup<WallTime>, &[common::Sample<T>]),
) {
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
    let flu = peers::to_flu(&data);
    for (label, mag) in [("madgwick9d", true), ("madgwick6d", false)] {
        bench_peer(&mut group, label, &flu, || peers::madgwick(DT, mag));
    }
    for (label, mag) in [("mahony9d", true), ("mahony6d", false)] {
        bench_peer(&mut group, label, &flu, || peers::mahony(DT, mag));
    }
    more_peers(&mut group, &flu);
    group.finish();
}

/// Runs `step` over `data`, using every quaternion (as `common::run` does for dlkf).
fn run_peer<T: Real, S>(data: &[S], mut step: impl FnMut(&S) -> [T; 4]) -> T {
    let mut acc = T::zero();
    for s in data {
        let q = black_box(step(s));
        acc += q[0];
    }
    acc
}

/// Times a peer filter (made anew for each pass by `make`) over `data`.
fn bench_peer<T: Real, S, F: FnMut(&S) -> [T; 4]>(
    group: &mut BenchmarkGroup<WallTime>,
    label: &str,
    data: &[S],
    make: impl Fn() -> F,
) {
    group.bench_function(BenchmarkId::from_parameter(label), |b| {
        b.iter(|| black_box(run_peer(black_box(data), make())))
    });
}

/// VQF (f64 only: its f32 build is a feature of the crate).
fn vqf(group: &mut BenchmarkGroup<WallTime>, flu: &[common::Sample<f64>]) {
    for (label, mag) in [("vqf9d", true), ("vqf6d", false)] {
        bench_peer(group, label, flu, || peers::vqf(DT, mag));
    }
}

/// x-io's Fusion (f32 only), in its units.
fn fusion(group: &mut BenchmarkGroup<WallTime>, flu: &[common::Sample<f32>]) {
    let data = peers::fusion_samples(flu);
    for (label, mag) in [("fusion9d", true), ("fusion6d", false)] {
        bench_peer(group, label, &data, || peers::fusion(DT, mag));
    }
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
    bench_type::<f64>(c, "f64", vqf);
    bench_type::<f32>(c, "f32", fusion);
    clock(c, "last");
}

criterion_group! {
    name = update;
    // no plots: criterion's plotters backend panics where no system font is installed
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(update);
