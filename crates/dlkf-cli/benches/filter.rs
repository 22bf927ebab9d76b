//! End-to-end throughput of `dlkf filter`, in rows per second: the release binary as a user runs
//! it (process start, CSV parsing, the filter with the built-in default settings, output
//! formatting, temporary file and rename), on the simulated §6.2 record written by
//! `dlkf sim --scenario magnetic-disturbance` (31,120 rows at 100 Hz: sensor columns plus the
//! truth), with and without the magnetometer (`--no-mag`); and the latency of the live pipe
//! (`dlkf filter --input - --output -`, as on a board reading a serial port): the time from
//! writing one row to its standard input to reading its output row, the process kept running.
//! Run: `cargo bench -p dlkf-cli --bench filter`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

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
    live_round_trip(c, &text);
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

/// One row in, one row out through a running `dlkf filter --input - --output -`: the record's
/// sensor columns (gyro, accelerometer, magnetometer) in a loop, with times 10 ms apart.
fn live_round_trip(c: &mut Criterion, record: &str) {
    let sensors = |line: &str| {
        line.split(',')
            .skip(1)
            .take(9)
            .collect::<Vec<_>>()
            .join(",")
    };
    let rows: Vec<String> = record.lines().skip(1).map(sensors).collect();
    let mut child = dlkf()
        .args(["filter", "--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("dlkf starts");
    let mut stdin = child.stdin.take().expect("piped standard input");
    let mut stdout = BufReader::new(child.stdout.take().expect("piped standard output"));
    let mut line = String::new();
    writeln!(stdin, "t,gx,gy,gz,ax,ay,az,mx,my,mz").expect("header written");
    stdout.read_line(&mut line).expect("output header");
    let mut k = 0usize;
    c.bench_function("dlkf_filter/live_row_round_trip", |b| {
        b.iter(|| {
            let row = &rows[k % rows.len()];
            writeln!(stdin, "{},{row}", k as f64 * 0.01).expect("row written");
            stdin.flush().expect("row flushed");
            line.clear();
            stdout.read_line(&mut line).expect("output row");
            assert!(line.ends_with('\n'), "dlkf filter stopped: {line:?}");
            k += 1;
        })
    });
    drop(stdin);
    assert!(child.wait().expect("dlkf exits").success());
}

criterion_group! {
    name = benches;
    // no plots: criterion's plotting needs system fonts, which a minimal machine lacks
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
