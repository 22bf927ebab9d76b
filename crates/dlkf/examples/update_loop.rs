//! The `update` bench's loop outside criterion, for counting instructions
//! (`scripts/instructions.sh`): `update_loop REPS PRESET` runs Method A 9D in f64 with the
//! `paper` or `default` settings REPS times over the bench's record and prints a checksum.

#[path = "../benches/common/mod.rs"]
mod common;

use dlkf::{Dlkf, Settings};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (reps, settings) = match args.as_slice() {
        [reps, preset] => match (reps.parse::<usize>(), preset.as_str()) {
            (Ok(r), "paper") => (r, Settings::paper()),
            (Ok(r), "default") => (r, Settings::default()),
            _ => return usage(),
        },
        _ => return usage(),
    };
    let data = common::record::<f64>();
    let mut checksum = 0.0;
    for _ in 0..reps {
        let Ok(mut f) = Dlkf::<f64>::new(settings) else {
            return ExitCode::FAILURE;
        };
        checksum += common::run(&mut f, std::hint::black_box(&data), true);
    }
    println!("{} updates, checksum {checksum}", reps * common::N);
    ExitCode::SUCCESS
}

fn usage() -> ExitCode {
    eprintln!("usage: update_loop REPS paper|default");
    ExitCode::from(2)
}
