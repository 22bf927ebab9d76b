//! The core filter on noise-free simulated data: with the magnetic stage on, the estimate
//! of the paper's filter (`Settings::paper()`) stays within 0.01° of the truth from an exact
//! start and converges to within 0.01° from a wrong one.

use dlkf::{Dlkf, OrientationFilter, Quaternion, Settings};
use dlkf_sim::Scenario;

const TOLERANCE_DEG: f64 = 0.01;

/// Runs the filter with `settings` over the noise-free scenario, first initialising it (when `offset` is given)
/// on the first sample's readings seen from an attitude `offset` away; returns the largest orientation error and the
/// largest pitch error (degrees) after `settle_s`.
fn worst_errors(
    name: &str,
    settings: Settings<f64>,
    offset: Option<Quaternion<f64>>,
    settle_s: f64,
) -> (f64, f64) {
    let scenario = Scenario::builtin(name).expect("parses").noise_free();
    let mut filter = Dlkf::<f64>::new(settings).expect("valid settings");
    let mut samples = scenario
        .simulate(1)
        .expect("valid")
        .map(|s| s.expect("finite"))
        .peekable();
    let first = *samples.peek().expect("rows");
    if let Some(offset) = offset {
        let wrong = |v: [f64; 3]| offset.conjugate().rotate(v);
        filter.update(
            [0.0; 3],
            wrong(first.accel.expect("accelerometer on every row")),
            first.mag.map(wrong),
            0.01,
        );
    }
    let (mut worst, mut worst_pitch) = (0.0f64, 0.0f64);
    for s in samples {
        filter.update(
            s.gyro,
            s.accel.expect("accelerometer on every row"),
            s.mag,
            0.01,
        );
        let e = filter.estimate().expect("initialised");
        if s.t < settle_s {
            continue;
        }
        let truth = s.truth.to_euler();
        worst_pitch = worst_pitch.max((e.pitch() - truth.pitch).abs().to_degrees());
        worst = worst.max(
            e.quaternion()
                .map_or(f64::INFINITY, |q| angle_between(&q, &s.truth).to_degrees()),
        );
    }
    (worst, worst_pitch)
}

/// The rotation angle of `a ⊗ b*` (rad), via atan2 so that tiny angles keep their precision.
fn angle_between(a: &Quaternion<f64>, b: &Quaternion<f64>) -> f64 {
    let e = *a * b.conjugate();
    2.0 * (e.x * e.x + e.y * e.y + e.z * e.z).sqrt().atan2(e.w.abs())
}

fn offset_deg(roll: f64, pitch: f64, yaw: f64) -> Option<Quaternion<f64>> {
    Some(Quaternion::from_euler(dlkf::EulerAngles::from_degrees(
        roll, pitch, yaw,
    )))
}

#[test]
fn exact_start_stays_exact() {
    for name in ["turntable-dynamic", "turntable-static"] {
        let (worst, _) = worst_errors(name, Settings::paper(), None, 0.0);
        assert!(worst < TOLERANCE_DEG, "{name}: orientation error {worst}°");
    }
}

#[test]
fn converges_on_the_dynamic_turntable_from_a_wrong_start() {
    let offset = offset_deg(10.0, -8.0, 25.0);
    let (early, _) = worst_errors("turntable-dynamic", Settings::paper(), offset, 0.0);
    assert!(early > 10.0, "the start is wrong by {early}°");
    let (worst, _) = worst_errors("turntable-dynamic", Settings::paper(), offset, 60.0);
    assert!(
        worst < TOLERANCE_DEG,
        "orientation error after 60 s: {worst}°"
    );
}

#[test]
fn converges_on_the_static_turntable_from_a_wrong_start() {
    let (worst, _) = worst_errors(
        "turntable-static",
        Settings::paper(),
        offset_deg(-5.0, 5.0, -20.0),
        60.0,
    );
    assert!(
        worst < TOLERANCE_DEG,
        "orientation error after 60 s: {worst}°"
    );
}

#[test]
fn pitch_follows_the_paper_sinusoid() {
    // Roll and heading are undefined at θ = ±90°, so only pitch is checked (as in the paper).
    let (_, pitch) = worst_errors(
        "paper-sinusoidal-pitch",
        Settings::paper(),
        offset_deg(0.0, 10.0, 0.0),
        60.0,
    );
    assert!(pitch < TOLERANCE_DEG, "pitch error after 60 s: {pitch}°");
}
