//! Same-binary A/B timing of the filter update, built and run by `scripts/ab.sh`: `dlkf` is the
//! working tree's crate, `dlkf_base` the baseline's; both run the `update` bench's record in
//! alternating rounds, and the best time of each over all rounds gives the ratio new/old.

#[allow(dead_code)] // only the record is used: `run` is generic over the working tree's trait
mod common;

use std::hint::black_box;
use std::time::Instant;

/// `fn $name(data, paper, mag) -> ns per update` for the crate `$krate`.
macro_rules! timer {
    ($name:ident, $krate:ident) => {
        #[inline(never)]
        fn $name(data: &[([f64; 3], [f64; 3], [f64; 3])], paper: bool, mag: bool) -> f64 {
            use $krate::{Dlkf, OrientationFilter, Settings};
            let preset = if paper { Settings::paper() } else { Settings::default() };
            let settings = Settings { magnetic_stage: mag, ..preset };
            let Ok(mut f) = Dlkf::<f64>::new(settings) else {
                return f64::NAN;
            };
            let start = Instant::now();
            let mut acc = 0.0;
            for (g, a, m) in data {
                f.update(*g, *a, mag.then_some(*m), 0.01);
                if let Some(e) = f.estimate() {
                    acc += black_box(e.best_quaternion()).w;
                }
            }
            black_box(acc);
            start.elapsed().as_secs_f64() / data.len() as f64 * 1e9
        }
    };
}
timer!(time_new, dlkf);
timer!(time_old, dlkf_base);

fn main() {
    let data = common::record::<f64>();
    let rounds: usize = std::env::var("ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    println!("ns per update, best of {rounds} alternating rounds");
    for (label, paper, mag) in [
        ("6D default()", false, false),
        ("9D default()", false, true),
        ("6D paper()", true, false),
        ("9D paper()", true, true),
    ] {
        let (mut old, mut new) = (f64::MAX, f64::MAX);
        for _ in 0..rounds {
            old = old.min(time_old(black_box(&data), paper, mag));
            new = new.min(time_new(black_box(&data), paper, mag));
        }
        println!("{label:13} base {old:7.2}  new {new:7.2}  new/base {:.3}", new / old);
    }
}
