//! Conventions, each checked on a case whose answer is known by hand.

mod common;
use common::*;
use dlkf::{Dlkf, EulerAngles, NavigationFrame, OrientationFilter, Quaternion, Settings};

const EPS: f64 = 1e-12;

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
}

#[test]
fn yaw_90_is_a_quarter_turn_about_down() {
    let q = q_deg(0.0, 0.0, 90.0);
    let h = core::f64::consts::FRAC_1_SQRT_2;
    assert!((q.w - h).abs() < EPS && q.x.abs() < EPS && q.y.abs() < EPS && (q.z - h).abs() < EPS);
    // body x (forward) points east in NED after a 90° heading
    assert!(close(q.rotate([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], EPS));
}

#[test]
fn pitch_up_raises_the_nose() {
    // pitch +30°: the forward axis points 30° above the horizon, i.e. negative down component
    let q = q_deg(0.0, 30.0, 0.0);
    let fwd = q.rotate([1.0, 0.0, 0.0]);
    assert!(close(fwd, [30f64.to_radians().cos(), 0.0, -0.5], EPS));
}

#[test]
fn roll_right_lowers_the_right_wing() {
    let q = q_deg(30.0, 0.0, 0.0);
    let right = q.rotate([0.0, 1.0, 0.0]);
    assert!(close(right, [0.0, 30f64.to_radians().cos(), 0.5], EPS));
}

#[test]
fn euler_round_trip_over_a_grid() {
    for r in (-170..=170).step_by(20) {
        for p in (-80..=80).step_by(20) {
            for y in (-170..=170).step_by(20) {
                let e = EulerAngles::from_degrees(r as f64, p as f64, y as f64);
                let back = Quaternion::from_euler(e).to_euler();
                assert!(close(
                    [back.roll, back.pitch, back.yaw],
                    [e.roll, e.pitch, e.yaw],
                    1e-9
                ));
            }
        }
    }
}

#[test]
fn hamilton_product_composes_rotations() {
    // yaw 90° then (in the body) roll 90°: q = q_yaw ⊗ q_roll; body y ends up pointing down
    let q = q_deg(0.0, 0.0, 90.0) * q_deg(90.0, 0.0, 0.0);
    assert!(close(q.rotate([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0], EPS));
    assert!(close(q.rotate([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], EPS));
}

#[test]
fn accelerometer_sign_level_sensor_reads_minus_g_on_down_axis() {
    // FRD body level at rest: the z axis points down, the specific force is −g on z
    assert!(close(
        accel_at_rest(&Quaternion::identity()),
        [0.0, 0.0, -G],
        EPS
    ));
}

fn estimate_at(
    q: &Quaternion<f64>,
    frame: NavigationFrame,
    declination: f64,
) -> dlkf::Estimate<f64> {
    let mut f = Dlkf::new(Settings {
        frame,
        declination,
        ..Settings::default()
    })
    .unwrap();
    f.update([0.0; 3], accel_at_rest(q), Some(mag_reading(q)), 0.01);
    f.update([0.0; 3], accel_at_rest(q), Some(mag_reading(q)), 0.01);
    f.estimate().unwrap()
}

/// The estimate of a filter that has seen the accelerometer only (no heading).
fn tilt_only_estimate(q: &Quaternion<f64>, frame: NavigationFrame) -> dlkf::Estimate<f64> {
    let mut f = Dlkf::new(Settings {
        frame,
        ..Settings::default()
    })
    .unwrap();
    f.update([0.0; 3], accel_at_rest(q), None, 0.01);
    f.estimate().unwrap()
}

#[test]
fn ned_estimate_matches_the_paper_eq12_with_atan2() {
    let q = q_deg(17.19, 11.46, -63.0);
    let e = estimate_at(&q, NavigationFrame::Ned, 0.0);
    // Eq 12 written out (method-notes §1.7)
    let g = e.gravity();
    let m = mag_reading(&q);
    let theta = (-g[0] / (g[1] * g[1] + g[2] * g[2]).sqrt()).atan();
    let phi = g[1].atan2(g[2]);
    let psi = (-m[1] * phi.cos() + m[2] * phi.sin()).atan2(
        m[0] * theta.cos() + m[1] * phi.sin() * theta.sin() + m[2] * phi.cos() * theta.sin(),
    );
    assert!((e.roll() - phi).abs() < 1e-12 && (e.pitch() - theta).abs() < 1e-12);
    assert!((e.heading().unwrap() - psi).abs() < 1e-9);
    assert!((e.roll().to_degrees() - 17.19).abs() < 1e-9 && (psi.to_degrees() + 63.0).abs() < 1e-9);
}

#[test]
fn enu_and_ned_describe_the_same_physical_orientation() {
    let q = q_deg(-25.0, 40.0, 123.0);
    let ned = estimate_at(&q, NavigationFrame::Ned, 0.0)
        .quaternion()
        .unwrap();
    let enu = estimate_at(&q, NavigationFrame::Enu, 0.0)
        .quaternion()
        .unwrap();
    // body forward: NED components (n, e, d) must appear in ENU as (e, n, −d)
    let f_ned = ned.rotate([1.0, 0.0, 0.0]);
    let f_enu = enu.rotate([1.0, 0.0, 0.0]);
    assert!(close(f_enu, [f_ned[1], f_ned[0], -f_ned[2]], 1e-9));
    // and the NED estimate is the truth
    assert!(ned.angle_to(&q) < 1e-9);
    // in ENU a heading of 123° (clockwise from north) is a yaw of 90° − 123° = −33°; the
    // heading is the same in both frames
    for (roll, pitch) in [(0.0, 0.0), (-25.0, 40.0), (150.0, -70.0)] {
        let q = q_deg(roll, pitch, 123.0);
        let enu = estimate_at(&q, NavigationFrame::Enu, 0.0);
        let ned = estimate_at(&q, NavigationFrame::Ned, 0.0);
        assert!((enu.yaw().unwrap().to_degrees() + 33.0).abs() < 1e-9);
        assert!((ned.yaw().unwrap().to_degrees() - 123.0).abs() < 1e-9);
        for e in [enu, ned] {
            assert!((e.heading().unwrap().to_degrees() - 123.0).abs() < 1e-9);
        }
    }
}

#[test]
fn euler_angles_are_those_of_the_best_quaternion() {
    for frame in [NavigationFrame::Ned, NavigationFrame::Enu] {
        let e = estimate_at(&q_deg(150.0, -20.0, 60.0), frame, 0.0);
        let tilt = tilt_only_estimate(&q_deg(150.0, -20.0, 60.0), frame);
        for e in [e, tilt] {
            let want = e.best_quaternion().to_euler();
            let got = e.euler();
            let d = [
                got.roll - want.roll,
                got.pitch - want.pitch,
                got.yaw - want.yaw,
            ];
            assert!(
                d.iter().all(|x| x.sin().abs() < 1e-9),
                "{frame:?}: {got:?} {want:?}"
            );
        }
        // without heading, the tilt-only attitude's yaw: 0 in NED, 90° in ENU
        let yaw = tilt_only_estimate(&q_deg(150.0, -20.0, 60.0), frame)
            .euler()
            .yaw;
        let want = if frame == NavigationFrame::Ned {
            0.0
        } else {
            90.0
        };
        assert!((yaw.to_degrees() - want).abs() < 1e-9, "{frame:?}: {yaw}");
    }
}

#[test]
fn declination_turns_magnetic_into_true_heading() {
    let q = q_deg(0.0, 0.0, 30.0);
    let e = estimate_at(&q, NavigationFrame::Ned, 10f64.to_radians());
    assert!((e.heading().unwrap().to_degrees() - 40.0).abs() < 1e-9);
}

#[test]
fn tilt_quaternion_has_zero_yaw_and_the_estimated_tilt() {
    let q = q_deg(12.0, -34.0, 77.0);
    let e = estimate_at(&q, NavigationFrame::Ned, 0.0);
    let t = e.tilt_quaternion().to_euler();
    assert!(t.yaw.abs() < 1e-12);
    assert!(
        (t.roll.to_degrees() - 12.0).abs() < 1e-9 && (t.pitch.to_degrees() + 34.0).abs() < 1e-9
    );
}
