//! Parsing throughput of the IMU CSV reader, in rows per second, on a BROAD-like table held in
//! memory (15 columns: t, gyro, accel, mag, truth quaternion, mask; 9 significant digits as in
//! the BROAD files), plain and gzip-compressed. Run: `cargo bench -p dlkf-io --bench parse`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dlkf_io::{CsvReader, ImuReader, ImuReaderOptions};
use std::hint::black_box;
use std::io::Write;

const ROWS: usize = 100_000;

/// A deterministic BROAD-like table (no RNG needed: smooth signals with irrational frequencies).
fn table() -> Vec<u8> {
    let mut out = Vec::with_capacity(ROWS * 180);
    out.extend_from_slice(b"t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,movement\n");
    for i in 0..ROWS {
        let t = i as f64 * 0.0035;
        let v: Vec<String> = (0..13)
            .map(|k| {
                let x = (t * (1.0 + k as f64 * 0.618_034)).sin() * [0.5, 9.8, 40.0, 0.7][k / 4];
                format!("{:.8e}", x)
                    .parse::<f64>()
                    .map(|y| format!("{y}"))
                    .unwrap_or_default()
            })
            .collect();
        writeln!(out, "{t:.6},{},{}", v.join(","), u8::from(i % 3 == 0)).unwrap();
    }
    out
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn read_all(data: &'static [u8]) -> usize {
    let csv = CsvReader::from_reader("bench.csv", data).unwrap();
    let reader = ImuReader::new(csv, &ImuReaderOptions::default()).unwrap();
    let mut n = 0;
    for s in reader {
        black_box(s.unwrap());
        n += 1;
    }
    n
}

fn bench(c: &mut Criterion) {
    let plain: &'static [u8] = Box::leak(table().into_boxed_slice());
    let gz: &'static [u8] = Box::leak(gzip(plain).into_boxed_slice());
    assert_eq!(read_all(plain), ROWS);
    let mut g = c.benchmark_group("imu_reader");
    g.throughput(Throughput::Elements(ROWS as u64));
    g.sample_size(20);
    g.bench_function("plain_csv_15_columns", |b| b.iter(|| read_all(plain)));
    g.bench_function("gzip_csv_15_columns", |b| b.iter(|| read_all(gz)));
    g.finish();
}

criterion_group! {
    name = benches;
    // no plots: criterion's plotters backend panics where no system font is installed
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
