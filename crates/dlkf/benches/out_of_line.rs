//! ns per update of Method A 9D (f64, default and paper settings) when the compiler cannot inline
//! the filter into the loop: called through `&mut dyn OrientationFilter`, as when `update` is
//! called from several places of one program or once per interrupt. The filter then reloads its
//! settings and tests their options on every sample, where the inlined loop of the `update` bench
//! decides them once. Run: `cargo bench -p dlkf --bench out_of_line`; divide by 10,000. The last
//! benchmark updates two paper-preset filters side by side (what bounds the update: see
//! docs/speed.md); it lives here because a second call site makes the compiler call `update` out
//! of line, and it would change how the `update` bench's loops are compiled.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dlkf::{Dlkf, OrientationFilter, Settings};
use std::hint::black_box;

mod common;

use common::{record, run, N};

fn benches(c: &mut Criterion) {
    let data = record::<f64>();
    let mut group = c.benchmark_group("out_of_line_f64");
    group.throughput(Throughput::Elements(N as u64));
    for (label, preset) in [
        ("dual9d", Settings::default()),
        ("dual9d_paper", Settings::paper()),
    ] {
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                let mut f = Dlkf::<f64>::new(preset).expect("valid");
                let filter: &mut dyn OrientationFilter<f64> = black_box(&mut f);
                black_box(run(filter, black_box(&data), true))
            })
        });
    }
    // two filters, on the record forwards and backwards: the time per pair of samples, twice
    // that of one filter when the update is bound by the number of its instructions, less when
    // chains of dependent operations leave the core room for the other filter's work
    group.bench_function(
        BenchmarkId::from_parameter("dual9d_paper_two_side_by_side"),
        |b| {
            b.iter(|| {
                let new = || Dlkf::<f64>::new(Settings::paper()).expect("valid");
                let (mut f, mut g) = (new(), new());
                let f: &mut dyn OrientationFilter<f64> = black_box(&mut f);
                let g: &mut dyn OrientationFilter<f64> = black_box(&mut g);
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
        },
    );
    group.finish();
}

criterion_group! {
    name = out_of_line;
    // no plots: criterion's plotters backend panics where no system font is installed
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(out_of_line);
