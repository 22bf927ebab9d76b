//! A bare-metal program that runs the f32 dual-linear Kalman filter (9D, default settings) on a
//! Cortex-M4F. Samples pass through `black_box` so nothing is optimised away; with the `filter`
//! feature off the program only moves the samples, which gives the size baseline.

#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m_rt::entry;
use panic_halt as _;

/// The latest gyro (rad/s), accelerometer (m/s²) and magnetometer (µT) sample; `black_box`
/// stands for the sensor driver, so the compiler cannot assume anything about the values.
fn read_sample() -> [f32; 9] {
    black_box([0.01, 0.0, 0.0, 0.0, 0.0, -9.81, 20.0, 0.0, 40.0])
}

/// Hands the orientation (w, x, y, z) to the rest of the firmware.
fn write_output(q: [f32; 4]) {
    black_box(q);
}

#[cfg(feature = "filter")]
#[entry]
fn main() -> ! {
    use dlkf::{Dlkf, OrientationFilter, Settings};
    // the default settings validate; were they refused, the program would idle here
    let Ok(mut filter) = Dlkf::<f32>::new(Settings::default()) else {
        loop {
            core::hint::spin_loop();
        }
    };
    loop {
        let s = read_sample();
        filter.update(
            [s[0], s[1], s[2]],
            [s[3], s[4], s[5]],
            Some([s[6], s[7], s[8]]),
            0.01,
        );
        if let Some(e) = filter.estimate() {
            let q = e.best_quaternion();
            write_output([q.w, q.x, q.y, q.z]);
        }
    }
}

#[cfg(not(feature = "filter"))]
#[entry]
fn main() -> ! {
    loop {
        let s = read_sample();
        write_output([s[0] + s[3], s[1] + s[4], s[2] + s[5], s[6] + s[7] + s[8]]);
    }
}
