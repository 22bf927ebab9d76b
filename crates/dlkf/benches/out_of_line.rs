//! ns per update of Method A 9D (f64, default and paper settings) when the compiler cannot inline
//! the filter into the loop: called through `&mut dyn OrientationFilter`, as when `update` is
//! called from several places of one program or once per interrupt. The filter then reloads its
//! settings and tests their options on every sample, where the inlined loop of the `update` bench
//! decides them once. Run: `cargo bench -p dlkf --bench out_of_line`; divide by 10,000.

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
    group.finish();
}

criterion_group!(out_of_line, benches);
criterion_main!(out_of_line);
