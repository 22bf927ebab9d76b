//! `dlkf bench`: time per filter update on this machine, in process, on a simulated 9D record
//! held in memory (so file parsing is not measured).
//!
//! The record is a sensor turning about all three axes (roll ±29°, pitch ±23°, yaw at 86 °/s) at
//! 100 Hz, with small deterministic pseudo-random noise; every method runs over the whole record
//! several times and the median time per update is reported.

use dlkf::{Dlkf, OrientationFilter, Quaternion, Real, Settings, Zhu, ZhuSettings};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Sample rate of the simulated record, Hz.
const RATE_HZ: f64 = 100.0;
/// Earth field in NED, µT (horizontal 20 µT, dip ≈ 66°).
const FIELD_NED: [f64; 3] = [20.0, 0.0, 45.0];

/// Arguments of `dlkf bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Samples in the simulated record, 100 to 10 million (each method runs over all of them per
    /// repetition; the record takes 108 bytes per sample in memory).
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(100..=10_000_000))]
    pub samples: u64,
    /// Repetitions per method, 1 to 1000; the median is reported.
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub repeats: u64,
    /// Print one JSON object `{"ns_per_update": {...}}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Median nanoseconds per update of each configuration.
#[derive(Serialize, Debug)]
struct NsPerUpdate {
    dual9d_f64: f64,
    dual6d_f64: f64,
    zhu_f64: f64,
    dual9d_f32: f64,
    dual6d_f32: f64,
    zhu_f32: f64,
}

#[derive(Serialize)]
struct Output {
    ns_per_update: NsPerUpdate,
}

/// One simulated sample: gyro (rad/s), specific force (m/s²), field (µT).
type Sample<T> = ([T; 3], [T; 3], [T; 3]);

/// Runs `dlkf bench`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let n = usize::try_from(args.samples)?;
    let reps = usize::try_from(args.repeats)?;
    let r64 = record(n);
    let r32: Vec<Sample<f32>> = r64
        .iter()
        .map(|(g, a, m)| {
            (
                g.map(|v| v as f32),
                a.map(|v| v as f32),
                m.map(|v| v as f32),
            )
        })
        .collect();
    let result = NsPerUpdate {
        dual9d_f64: time_dual(&r64, true, reps)?,
        dual6d_f64: time_dual(&r64, false, reps)?,
        zhu_f64: time_zhu(&r64, reps)?,
        dual9d_f32: time_dual(&r32, true, reps)?,
        dual6d_f32: time_dual(&r32, false, reps)?,
        zhu_f32: time_zhu(&r32, reps)?,
    };
    if args.json {
        out!(
            "{}",
            serde_json::to_string(&Output {
                ns_per_update: result
            })?
        );
    } else {
        print_table(&result, n, reps);
    }
    Ok(())
}

fn print_table(r: &NsPerUpdate, n: usize, reps: usize) {
    out!("time per update, median of {reps} runs over {n} simulated samples at {RATE_HZ} Hz:");
    out!("{:<22} {:>10} {:>10}", "method", "f64 (ns)", "f32 (ns)");
    for (name, a, b) in [
        ("dual-linear 9D", r.dual9d_f64, r.dual9d_f32),
        ("dual-linear 6D", r.dual6d_f64, r.dual6d_f32),
        ("Zhu (Method B) 9D", r.zhu_f64, r.zhu_f32),
    ] {
        out!("{name:<22} {a:>10.1} {b:>10.1}");
    }
}

fn time_dual<T: Real>(rec: &[Sample<T>], with_mag: bool, reps: usize) -> anyhow::Result<f64> {
    let settings = Settings {
        magnetic_stage: with_mag,
        ..Settings::default()
    };
    Dlkf::new(settings).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(median_ns(reps, rec.len(), || {
        run_filter(Dlkf::new(settings).expect("validated above"), rec, with_mag)
    }))
}

fn time_zhu<T: Real>(rec: &[Sample<T>], reps: usize) -> anyhow::Result<f64> {
    let settings = ZhuSettings::default();
    Zhu::new(settings).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(median_ns(reps, rec.len(), || {
        run_filter(Zhu::new(settings).expect("validated above"), rec, true)
    }))
}

/// Runs one filter over the record; returns the elapsed nanoseconds.
fn run_filter<T: Real, F: OrientationFilter<T>>(
    mut f: F,
    rec: &[Sample<T>],
    with_mag: bool,
) -> f64 {
    let dt = T::lit(1.0 / RATE_HZ);
    let start = Instant::now();
    for (g, a, m) in rec {
        let mag = with_mag.then_some(*m);
        black_box(f.update(black_box(*g), black_box(*a), black_box(mag), dt));
    }
    black_box(f.estimate());
    start.elapsed().as_nanos() as f64
}

/// The median over `reps` runs of `run()` nanoseconds, per sample.
fn median_ns(reps: usize, samples: usize, mut run: impl FnMut() -> f64) -> f64 {
    let mut t: Vec<f64> = (0..reps).map(|_| run() / samples as f64).collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// The simulated 9D record (NED, sensor at rest apart from rotation).
fn record(n: usize) -> Vec<Sample<f64>> {
    let dt = 1.0 / RATE_HZ;
    let attitude = |t: f64| {
        Quaternion::from_euler(dlkf::EulerAngles::new(
            0.5 * (0.7 * t).sin(),
            0.4 * (0.5 * t + 1.0).sin(),
            1.5 * t,
        ))
    };
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    (0..n)
        .map(|k| {
            let (q0, q1) = (attitude(k as f64 * dt), attitude((k + 1) as f64 * dt));
            let gyro = body_rate(&q0, &q1, dt).map(|w| w + 0.005 * noise.next());
            let inv = q1.conjugate();
            let accel = inv
                .rotate([0.0, 0.0, -dlkf::STANDARD_GRAVITY])
                .map(|a| a + 0.02 * noise.next());
            let mag = inv.rotate(FIELD_NED).map(|m| m + 0.5 * noise.next());
            (gyro, accel, mag)
        })
        .collect()
}

/// The constant body rate (rad/s) turning `q0` into `q1` in `dt` seconds.
fn body_rate(q0: &Quaternion<f64>, q1: &Quaternion<f64>, dt: f64) -> [f64; 3] {
    let d = (q0.conjugate() * *q1).canonical();
    let v = [d.x, d.y, d.z];
    let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if s == 0.0 {
        return [0.0; 3];
    }
    let angle = 2.0 * s.atan2(d.w);
    v.map(|c| c / s * angle / dt)
}

/// A small xorshift generator giving deterministic noise, uniform in [−1, 1).
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_rate_recovers_a_known_rotation() {
        let q0 = Quaternion::from_euler(dlkf::EulerAngles::new(0.3, -0.2, 1.0));
        let w: [f64; 3] = [0.5, -1.0, 2.0];
        let dt = 0.01;
        let n = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        let q1 = q0 * Quaternion::from_axis_angle(w, n.sqrt() * dt);
        let r = body_rate(&q0, &q1, dt);
        for (a, b) in r.iter().zip(w) {
            assert!((a - b).abs() < 1e-9, "{r:?}");
        }
    }

    #[test]
    fn simulated_record_is_at_rest_apart_from_rotation() {
        let rec = record(500);
        for (_, a, m) in &rec {
            let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let nm = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            assert!((na - 9.80665).abs() < 0.1, "{na}");
            assert!((nm - 49.25).abs() < 2.0, "{nm}");
        }
    }

    #[test]
    fn noise_is_within_its_range() {
        let mut n = Noise(1);
        let v: Vec<f64> = (0..10_000).map(|_| n.next()).collect();
        assert!(v.iter().all(|x| (-1.0..1.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.03, "{mean}");
    }
}
