//! The peer filters that the `update` bench times (benches/common/peers.rs) track the bench's
//! record, so that the README's speed ratios compare working filters fed in their conventions:
//! after the first 10 s, each one's tilt stays within 3° of the truth, and in 9D its whole
//! orientation keeps within 10° of one fixed rotation from the truth (their navigation frames are
//! not NED, and none of them is told the field's direction, so that rotation is not known
//! beforehand but must not move). A sensor axis fed with the wrong sign breaks one bound or the
//! other by tens of degrees; working filters stay well inside them (the worst, Madgwick's 9D
//! orientation, 5.1°; VQF 0.38° and 1.7°, dlkf 0.48° and 2.1°). dlkf is held to the same bounds.
//! And the Rust VQF gives the quaternions of VQF's own C++ on this record.

// the bench's record (its `run` is for dlkf's `OrientationFilter` loop, which this file
// writes out)
#[allow(dead_code)]
#[path = "../benches/common/mod.rs"]
mod common;
#[path = "../benches/common/peers.rs"]
mod peers;

use dlkf::{Dlkf, OrientationFilter, Quaternion, Real, Settings};

/// Samples of the first 10 s that the bounds leave to convergence.
const SETTLE: usize = 1_000;

/// FLU → FRD: half a turn about x.
fn flu_to_frd() -> Quaternion<f64> {
    Quaternion::new(0.0, 1.0, 0.0, 0.0)
}

/// The worst tilt error (°) and the worst change (°) of the rotation from the truth to the
/// estimates (`None` for 6D) after [`SETTLE`], for estimates of the FLU body axes in a z-up frame.
fn errors_flu(truth: &[Quaternion<f64>], est: &[Quaternion<f64>], mag: bool) -> (f64, Option<f64>) {
    // est_k = offset ⊗ truth_k ⊗ (FLU → FRD) for a fixed offset (NED → the peer's frame)
    let offsets: Vec<_> = truth
        .iter()
        .zip(est)
        .map(|(t, e)| (*e * flu_to_frd().conjugate() * t.conjugate()).normalized())
        .collect();
    let last = offsets[offsets.len() - 1];
    let mut tilt: f64 = 0.0;
    let mut drift: f64 = 0.0;
    for k in SETTLE..truth.len() {
        // the up axis in FLU body axes: estimated, and true (NED's −z, turned into FLU)
        let up = est[k].conjugate().rotate([0.0, 0.0, 1.0]);
        let t = flu_to_frd().rotate(truth[k].conjugate().rotate([0.0, 0.0, -1.0]));
        let cos = (up[0] * t[0] + up[1] * t[1] + up[2] * t[2]).clamp(-1.0, 1.0);
        tilt = tilt.max(cos.acos().to_degrees());
        drift = drift.max(offsets[k].angle_to(&last).to_degrees());
    }
    (tilt, mag.then_some(drift))
}

fn quaternion<T: Real>(q: [T; 4]) -> Quaternion<f64> {
    let f = |x: T| x.to_subset().unwrap_or(f64::NAN);
    Quaternion::new(f(q[0]), f(q[1]), f(q[2]), f(q[3]))
}

/// Runs `step` over the FLU record and checks the bounds.
fn check_peer<T: Real, S>(name: &str, data: &[S], mag: bool, mut step: impl FnMut(&S) -> [T; 4]) {
    let truth: Vec<_> = common::tumble::<f64>()
        .into_iter()
        .map(|(q, _)| q)
        .collect();
    let est: Vec<_> = data.iter().map(|s| quaternion(step(s))).collect();
    let (tilt, drift) = errors_flu(&truth, &est, mag);
    println!("{name}: tilt error ≤ {tilt:.3}°, orientation drift ≤ {drift:?}°");
    assert!(tilt < 3.0, "{name}: tilt error {tilt}°");
    assert!(drift.is_none_or(|d| d < 10.0), "{name}: drift {drift:?}°");
}

fn flu<T: Real>() -> Vec<common::Sample<T>> {
    peers::to_flu(&common::record::<T>())
}

#[test]
fn vqf_tracks_the_record() {
    for mag in [true, false] {
        check_peer("VQF", &flu::<f64>(), mag, peers::vqf(mag));
    }
}

#[test]
fn vqf_rs_gives_vqf_cpp_quaternions() {
    // the last quaternions of VQF 2.1's own C++ (`updateBatch`) on this record, as printed by
    // `python3 scripts/vqf-speed.py` (pip install vqf numpy): the Rust port is the same filter,
    // so the bench's VQF figures are VQF's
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
        let mut step = peers::vqf(mag);
        let last = flu::<f64>().iter().fold([0.0; 4], |_, s| step(s));
        let error = (0..4)
            .map(|i| (last[i] - expected[i]).abs())
            .fold(0.0, f64::max);
        assert!(error < 1e-9, "9D {mag}: {last:?} against {expected:?}");
    }
}

#[test]
fn madgwick_and_mahony_track_the_record() {
    for mag in [true, false] {
        check_peer(
            "Madgwick f64",
            &flu::<f64>(),
            mag,
            peers::madgwick::<f64>(mag),
        );
        check_peer(
            "Madgwick f32",
            &flu::<f32>(),
            mag,
            peers::madgwick::<f32>(mag),
        );
        check_peer("Mahony f64", &flu::<f64>(), mag, peers::mahony::<f64>(mag));
        check_peer("Mahony f32", &flu::<f32>(), mag, peers::mahony::<f32>(mag));
    }
}

#[test]
fn fusion_tracks_the_record() {
    let data = peers::fusion_record(&flu::<f32>());
    for mag in [true, false] {
        check_peer("Fusion", &data, mag, peers::fusion(mag));
    }
}

#[test]
fn dlkf_tracks_the_record_within_the_same_bounds() {
    // dlkf's estimates (FRD → NED) turned into FLU body axes in NWU, like the peers'
    for (preset, mag) in [
        (Settings::default(), true),
        (Settings::paper(), true),
        (Settings::default(), false),
    ] {
        let mut f = Dlkf::<f64>::new(Settings {
            magnetic_stage: mag,
            ..preset
        })
        .unwrap();
        let data = common::record::<f64>();
        check_peer("dlkf", &data, mag, |(g, a, m)| {
            f.update(*g, *a, mag.then_some(*m), peers::DT);
            let q = f
                .estimate()
                .map_or(Quaternion::identity(), |e| e.best_quaternion());
            // FLU → FRD, body FRD → NED, then NED → NWU: half a turn about x, twice
            let q = flu_to_frd() * q * flu_to_frd();
            [q.w, q.x, q.y, q.z]
        });
    }
}
