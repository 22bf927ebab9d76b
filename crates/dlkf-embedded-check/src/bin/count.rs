//! Counts the instructions of the f32 filter's update on a Cortex-M4 emulated by QEMU
//! (`scripts/m4-instructions.sh`): with `-icount shift=0` every instruction advances QEMU's
//! virtual clock by 1 ns, and SysTick, clocked by the MPS2-AN386 board's 25 MHz system clock,
//! ticks once per 40 instructions. Each case runs the filter over the same rotating 9D record and
//! prints instructions per update; the first line, a loop of known length, lets one check the
//! 40-to-1 ratio by hand (1.0 M instructions at opt-level 3, 2.8 M at "s"). QEMU counts
//! instructions, not cycles: on a real Cortex-M4F a VDIV.F32 or VSQRT.F32 takes 14 cycles and a
//! load 2, so cycles are somewhat higher, but a call into software floating point is counted
//! instruction by instruction, as it runs. The program also checks the filter's final
//! roll, pitch (and in 9D heading) against the record's truth and exits with a failure status
//! when one is more than 1° off, so that CI runs the f32 filter on the target's instruction set.

#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m::peripheral::{syst::SystClkSource, Peripherals, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use dlkf::{Dlkf, Estimate, EulerAngles, OrientationFilter, Quaternion, Settings};
use panic_halt as _;

/// Samples per case.
const N: usize = 2_000;
/// Instructions per SysTick tick under `-icount shift=0` (1 ns each) at 25 MHz.
const INSTRUCTIONS_PER_TICK: u32 = 40;

/// One sample: gyro (rad/s), accelerometer (m/s²), magnetometer (µT).
type Sample = ([f32; 3], [f32; 3], [f32; 3]);

/// A sensor turning about a tilted, slowly changing axis at 100 Hz (rates up to 0.7 rad/s), NED,
/// in a field of 48 µT at 65° dip (no declination), without noise: the gates, the small-angle
/// Rodrigues series and both stages' corrections are all on their usual paths. Returns the
/// samples and the true orientation after the last one.
fn record() -> ([Sample; N], Quaternion<f32>) {
    let mut q = Quaternion::<f32>::from_euler(EulerAngles::new(0.2, -0.3, 0.5));
    let field = [20.3, 0.0, 43.5];
    let samples = core::array::from_fn(|k| {
        let t = k as f32 * 0.01;
        let w = [0.3 * libm::sinf(0.5 * t), 0.2, -0.6 * libm::cosf(0.3 * t)];
        let rate = libm::sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        let axis = [w[0] / rate, w[1] / rate, w[2] / rate];
        q = (q * Quaternion::from_axis_angle(axis, rate * 0.01)).normalized();
        let to_body = q.conjugate();
        let [x, y, z] = to_body.rotate([0.0, 0.0, 9.81]);
        (w, [-x, -y, -z], to_body.rotate(field))
    });
    (samples, q)
}

/// SysTick ticks while `f` runs (the counter counts down from its 24-bit reload).
fn ticks(f: impl FnOnce()) -> u32 {
    let start = SYST::get_current();
    f();
    start.wrapping_sub(SYST::get_current()) & 0x00ff_ffff
}

/// The largest of the roll, pitch and (in 9D) heading errors of `e` against `truth`, rad;
/// infinite when one is not finite or the heading is missing in 9D.
fn largest_error(e: &Estimate<f32>, truth: &Quaternion<f32>, mag: bool) -> f32 {
    let t = truth.to_euler();
    let wrap = |a: f32| libm::atan2f(libm::sinf(a), libm::cosf(a)).abs();
    let heading = match (mag, e.heading()) {
        (false, _) => 0.0,
        (true, Some(h)) => wrap(h - t.yaw),
        (true, None) => f32::INFINITY,
    };
    let errors = [wrap(e.roll() - t.roll), wrap(e.pitch() - t.pitch), heading];
    if errors.iter().all(|x| x.is_finite()) {
        errors.into_iter().fold(0.0, f32::max)
    } else {
        f32::INFINITY
    }
}

/// Instructions per update of a filter with `settings` over the record (9D or 6D), and its
/// final error against `truth` (rad).
fn run(
    data: &[Sample; N],
    truth: &Quaternion<f32>,
    settings: Settings<f32>,
    mag: bool,
) -> (u32, f32) {
    let Ok(mut filter) = Dlkf::<f32>::new(settings) else {
        return (0, f32::INFINITY);
    };
    // the filter through an opaque reference (as one kept in a static or a struct is reached)
    // and the time step as a run-time value (as a measured one is): with a local filter beside
    // the 72 kB record and a constant step, the counts moved by up to 10 % when `Settings` grew
    // by 8 bytes, through the stack's addressing alone (docs/speed.md)
    let filter = black_box(&mut filter);
    let t = ticks(|| {
        for (gyro, accel, field) in data {
            let m = mag.then_some(*field);
            filter.update(
                black_box(*gyro),
                black_box(*accel),
                black_box(m),
                black_box(0.01),
            );
            if let Some(e) = filter.estimate() {
                let q = e.best_quaternion();
                black_box([q.w, q.x, q.y, q.z]);
            }
        }
    });
    let error = filter
        .estimate()
        .map_or(f32::INFINITY, |e| largest_error(&e, truth, mag));
    (t * INSTRUCTIONS_PER_TICK / N as u32, error)
}

#[entry]
fn main() -> ! {
    let status = if count_all() {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    };
    debug::exit(status);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Starts SysTick, prints the calibration and every case's count and error; `false` when the
/// peripherals are taken or a final error exceeds 1°.
fn count_all() -> bool {
    let Some(mut p) = Peripherals::take() else {
        return false;
    };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00ff_ffff);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    // 100,000 rounds of 8 `nop`s: 1.0 M instructions when the compiler unrolls the 8 (opt-level 3:
    // 8 + 2 per round), 2.8 M when it does not (opt-level "s": 3 per `nop` + 4 per round)
    let calibration = ticks(|| {
        for _ in 0..black_box(100_000u32) {
            for _ in 0..8 {
                cortex_m::asm::nop();
            }
        }
    });
    hprintln!(
        "calibration: 100,000 × 8 nops: {} instructions by SysTick",
        calibration * INSTRUCTIONS_PER_TICK
    );
    let (data, truth) = record();
    let mut ok = true;
    for (label, settings, mag) in [
        ("6D default()", Settings::default(), false),
        ("9D default()", Settings::default(), true),
        ("6D paper()", Settings::paper(), false),
        ("9D paper()", Settings::paper(), true),
    ] {
        let (n, error) = run(&data, &truth, settings, mag);
        let degrees = error.to_degrees();
        hprintln!(
            "{}: {} instructions per f32 update, final error {}°",
            label,
            n,
            degrees
        );
        ok &= degrees < 1.0;
    }
    if !ok {
        hprintln!("FAILED: a final error exceeds 1°");
    }
    ok
}
