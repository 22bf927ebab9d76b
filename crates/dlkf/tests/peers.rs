//! The peer filters that the `update` bench times (crates/dlkf-peers) track the bench's
//! record, so that the README's speed ratios compare working filters fed in their conventions.
//! After the first 10 s, each one's tilt stays within 3° of the truth, and in 9D its whole
//! orientation keeps within 10° of one fixed rotation from the truth (their navigation frames are
//! not NED, and none of them is told the field's direction, so that rotation is not known
//! beforehand but must not move); in 9D that rotation turns with the field (a record whose field
//! is turned 45° about the vertical turns it by 45° ± 5°), so a 9D figure is not a 6D update in
//! disguise. A sensor axis fed with the wrong sign breaks a bound by tens of degrees (tested);
//! working filters stay well inside them (the worst, Madgwick's 9D orientation, 5.1°; VQF 0.38°
//! and 1.7°, dlkf 0.48° and 2.1°). dlkf is held to the same bounds. And the Rust VQF gives the
//! quaternions of VQF's own C++ on this record.

// the bench's record (its `run` is for dlkf's `OrientationFilter` loop, which this file
// writes out)
#[allow(dead_code)]
#[path = "../benches/common/mod.rs"]
mod common;

use common::{Sample, DT, FIELD};
use dlkf::{Dlkf, OrientationFilter, Quaternion, Real, Settings};
use dlkf_peers as peers;

/// Samples of the first 10 s that the bounds leave to convergence.
const SETTLE: usize = 1_000;

/// The turn of the field about the vertical for the test that 9D estimates follow it, °.
const FIELD_TURN: f64 = 45.0;

/// FLU → FRD: half a turn about x.
fn flu_to_frd() -> Quaternion<f64> {
    Quaternion::new(0.0, 1.0, 0.0, 0.0)
}

/// How a run of estimates (FLU body axes in a z-up frame) compares with the truth after
/// [`SETTLE`]: the worst tilt error, the worst change of the rotation from the truth to the
/// estimates (NED → the estimates' frame), both °, and that rotation at the end.
struct Errors {
    tilt: f64,
    drift: f64,
    offset: Quaternion<f64>,
}

fn errors(truth: &[Quaternion<f64>], est: &[Quaternion<f64>]) -> Errors {
    // est_k = offset ⊗ truth_k ⊗ (FLU → FRD) for a fixed offset
    let offsets: Vec<_> = truth
        .iter()
        .zip(est)
        .map(|(t, e)| (*e * flu_to_frd().conjugate() * t.conjugate()).normalized())
        .collect();
    let offset = offsets[offsets.len() - 1];
    let (mut tilt, mut drift): (f64, f64) = (0.0, 0.0);
    for k in SETTLE..truth.len() {
        // the up axis in FLU body axes: estimated, and true (NED's −z, turned into FLU)
        let up = est[k].conjugate().rotate([0.0, 0.0, 1.0]);
        let t = flu_to_frd().rotate(truth[k].conjugate().rotate([0.0, 0.0, -1.0]));
        let cos = (up[0] * t[0] + up[1] * t[1] + up[2] * t[2]).clamp(-1.0, 1.0);
        tilt = tilt.max(cos.acos().to_degrees());
        drift = drift.max(offsets[k].angle_to(&offset).to_degrees());
    }
    Errors {
        tilt,
        drift,
        offset,
    }
}

fn quaternion<T: Real>(q: [T; 4]) -> Quaternion<f64> {
    Quaternion::new(q[0].to_f64(), q[1].to_f64(), q[2].to_f64(), q[3].to_f64())
}

/// The true orientations of the record in the field `field` (NED, µT).
fn truth(field: [f64; 3]) -> Vec<Quaternion<f64>> {
    common::tumble::<f64>(field)
        .into_iter()
        .map(|(q, _)| q)
        .collect()
}

/// [`errors`] of `step` run over `data` (the record in the field `field`).
fn run<T: Real, S>(data: &[S], field: [f64; 3], mut step: impl FnMut(&S) -> [T; 4]) -> Errors {
    let est: Vec<_> = data.iter().map(|s| quaternion(step(s))).collect();
    errors(&truth(field), &est)
}

/// The field turned by [`FIELD_TURN`] about the vertical.
fn turned_field() -> [f64; 3] {
    Quaternion::from_axis_angle([0.0, 0.0, 1.0], FIELD_TURN.to_radians()).rotate(FIELD)
}

/// The record (in `field`) in the peers' FLU body axes.
fn flu<T: Real>(field: [f64; 3]) -> Vec<Sample<T>> {
    let data: Vec<_> = common::tumble::<T>(field)
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    peers::to_flu(&data)
}

/// Checks a filter made by `make`, fed by `convert` from FLU samples: the bounds on the record,
/// and in 9D that its estimates follow a turned field.
fn check<T: Real, S, F: FnMut(&S) -> [T; 4]>(
    name: &str,
    mag: bool,
    convert: impl Fn(Vec<Sample<T>>) -> Vec<S>,
    make: impl Fn() -> F,
) {
    let e = run(&convert(flu(FIELD)), FIELD, make());
    let label = if mag { "9D" } else { "6D" };
    println!(
        "{name} {label}: tilt ≤ {:.3}°, drift ≤ {:.3}°",
        e.tilt, e.drift
    );
    assert!(e.tilt < 3.0, "{name} {label}: tilt error {}°", e.tilt);
    if !mag {
        return;
    }
    assert!(e.drift < 10.0, "{name} {label}: drift {}°", e.drift);
    let turned = run(&convert(flu(turned_field())), turned_field(), make());
    let turn = e.offset.angle_to(&turned.offset).to_degrees();
    assert!(
        (turn - FIELD_TURN).abs() < 5.0,
        "{name} {label}: a field turned by {FIELD_TURN}° turned the estimates by {turn}°"
    );
}

fn same<T>(data: Vec<Sample<T>>) -> Vec<Sample<T>> {
    data
}

#[test]
fn vqf_tracks_the_record() {
    for mag in [true, false] {
        check("VQF", mag, same, || peers::vqf(DT, mag));
    }
}

#[test]
fn vqf_rs_gives_vqf_cpp_quaternions() {
    // the last quaternions of VQF 2.1's own C++ (`updateBatch`) on this record, as printed by
    // `python3 scripts/vqf-speed.py` (pip install vqf numpy): the Rust port is the same filter,
    // so the bench's VQF figures are VQF's (the two agree to 1e-14 on x86-64 Linux)
    let cpp = [
        (
            true,
            [
                -0.894725677939703,
                0.24522049050177075,
                -0.010141914978010258,
                0.37313538271515956,
            ],
        ),
        (
            false,
            [
                -0.36530135166444017,
                0.16551624292725356,
                -0.18121898556331403,
                0.8979526574774324,
            ],
        ),
    ];
    for (mag, expected) in cpp {
        let mut step = peers::vqf(DT, mag);
        let last = flu::<f64>(FIELD).iter().fold([0.0; 4], |_, s| step(s));
        let error = (0..4)
            .map(|i| (last[i] - expected[i]).abs())
            .fold(0.0, f64::max);
        let label = if mag { "9D" } else { "6D" };
        assert!(error < 1e-12, "{label}: {last:?} against {expected:?}");
    }
}

#[test]
fn madgwick_and_mahony_track_the_record() {
    for mag in [true, false] {
        check("Madgwick f64", mag, same::<f64>, || {
            peers::madgwick(DT, mag)
        });
        check("Madgwick f32", mag, same::<f32>, || {
            peers::madgwick(DT, mag)
        });
        check("Mahony f64", mag, same::<f64>, || peers::mahony(DT, mag));
        check("Mahony f32", mag, same::<f32>, || peers::mahony(DT, mag));
    }
}

#[test]
fn fusion_tracks_the_record() {
    for mag in [true, false] {
        let convert = |data: Vec<Sample<f32>>| peers::fusion_samples(&data);
        check("Fusion", mag, convert, || peers::fusion(DT, mag));
    }
}

#[test]
fn dlkf_tracks_the_record_within_the_same_bounds() {
    for (preset, mag) in [
        (Settings::default(), true),
        (Settings::paper(), true),
        (Settings::default(), false),
    ] {
        let settings = Settings {
            magnetic_stage: mag,
            ..preset
        };
        // dlkf takes the FRD record: the FLU samples turned back
        let convert = |data: Vec<Sample<f64>>| peers::to_flu(&data);
        check("dlkf", mag, convert, || {
            let mut f = Dlkf::<f64>::new(settings).unwrap();
            move |(g, a, m): &Sample<f64>| {
                f.update(*g, *a, mag.then_some(*m), DT);
                let q = f
                    .estimate()
                    .map_or(Quaternion::identity(), |e| e.best_quaternion());
                // FLU → FRD, body FRD → NED, then NED → NWU: half a turn about x, twice
                let q = flu_to_frd() * q * flu_to_frd();
                [q.w, q.x, q.y, q.z]
            }
        });
    }
}

#[test]
fn the_bounds_catch_an_axis_fed_with_the_wrong_sign() {
    // all three sensors left in FRD: upside down for a z-up filter
    let frd: Vec<Sample<f64>> = common::record();
    let e = run(&frd, FIELD, peers::vqf(DT, true));
    assert!(e.tilt > 20.0, "tilt {}°", e.tilt);
    // the magnetometer alone left in FRD: the heading reference moves with the tilt
    let wrong_mag: Vec<_> = flu::<f64>(FIELD)
        .into_iter()
        .zip(&frd)
        .map(|((g, a, _), (_, _, m))| (g, a, *m))
        .collect();
    let e = run(&wrong_mag, FIELD, peers::vqf(DT, true));
    assert!(
        e.tilt < 3.0 && e.drift > 20.0,
        "tilt {}°, drift {}°",
        e.tilt,
        e.drift
    );
}
