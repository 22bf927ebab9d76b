//! ns per update (with the quaternion output) of Method A (6D and 9D, default and paper
//! settings) and Method B, in f32 and f64, on a simulated record of 10,000 samples held in
//! memory. Run: `cargo bench -p dlkf --bench update`; divide the times by 10,000.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dlkf::{Dlkf, OrientationFilter, Quaternion, Real, Settings, Zhu, ZhuSettings};
use std::hint::black_box;

const N: usize = 10_000;

/// A tumbling sensor at 100 Hz with small deterministic perturbations: (gyro, accel, mag).
fn record<T: Real>() -> Vec<([T; 3], [T; 3], [T; 3])> {
    let mut q = Quaternion::<f64>::identity();
    let dt = 0.01;
    (0..N)
        .map(|k| {
            let t = k as f64 * dt;
            let w = [
                1.5 * (0.7 * t).sin(),
                1.0 * (0.4 * t).cos(),
                0.5 + 0.3 * (0.2 * t).sin(),
            ];
            let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            q = (q * Quaternion::from_axis_angle(w, n * dt)).normalized();
            let g = q.conjugate().rotate([0.0, 0.0, 9.80665]);
            let m = q.conjugate().rotate([30.0, 0.0, 40.0]);
            let wiggle = 0.01 * ((k * 7919) % 13) as f64;
            let c = |v: [f64; 3], s: f64| [T::lit(v[0] + s), T::lit(v[1] - s), T::lit(v[2])];
            (
                c(w, 0.001 * wiggle),
                c([-g[0], -g[1], -g[2]], wiggle),
                c(m, 10.0 * wiggle),
            )
        })
        .collect()
}

fn run<T: Real, F: OrientationFilter<T>>(
    filter: &mut F,
    data: &[([T; 3], [T; 3], [T; 3])],
    mag: bool,
) -> T {
    let dt = T::lit(0.01);
    let mut acc = T::zero();
    for (g, a, m) in data {
        filter.update(*g, *a, mag.then_some(*m), dt);
        if let Some(e) = filter.estimate() {
            // the whole quaternion is used, so none of it can be optimised away
            let q = black_box(e.best_quaternion());
            acc += q.w;
        }
    }
    acc
}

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

fn benches(c: &mut Criterion) {
    bench_type::<f64>(c, "f64");
    bench_type::<f32>(c, "f32");
}

criterion_group!(update, benches);
criterion_main!(update);
