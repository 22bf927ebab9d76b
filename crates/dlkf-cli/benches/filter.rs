//! End-to-end throughput of `dlkf filter`, in rows per second: the release binary as a user runs
//! it (process start, CSV parsing, the filter with the built-in default settings, output
//! formatting, temporary file and rename), on the simulated §6.2 record written by
//! `dlkf sim --scenario magnetic-disturbance` (31,120 rows at 100 Hz: sensor columns plus the
//! truth), with and without the magnetometer (`--no-mag`).
//! Run: `cargo bench -p dlkf-cli --bench filter`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::process::Command;

fn dlkf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dlkf"))
}

/// Runs the command and panics with its error output if it fails.
fn run(command: &mut Command) {
    let out = command.output().expect("dlkf starts");
    assert!(
        out.status.success(),
        "{command:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (input, output) = (dir.path().join("in.csv"), dir.path().join("out.csv"));
    run(dlkf()
        .args(["sim", "--scenario", "magnetic-disturbance", "--output"])
        .arg(&input));
    let text = std::fs::read_to_string(&input).expect("simulated record");
    let rows = text.lines().count() - 1;
    let mut g = c.benchmark_group("dlkf_filter");
    g.throughput(Throughput::Elements(rows as u64));
    g.sample_size(20);
    for (label, extra) in [("9d_default", &[][..]), ("6d_default", &["--no-mag"][..])] {
        g.bench_function(label, |b| {
            b.iter(|| {
                run(dlkf()
                    .arg("filter")
                    .arg("--input")
                    .arg(&input)
                    .arg("--output")
                    .arg(&output)
                    .args(extra))
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // no plots: criterion's plotting needs system fonts, which a minimal machine lacks
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
