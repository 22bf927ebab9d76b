//! Overlapping Allan deviation against the independent implementation `allantools` (Python).
//! The reference numbers were computed once by `fixtures/allantools_oadev.py` on the same series,
//! which this test rebuilds bit for bit; neither Python nor the network is needed here.

use dlkf_noise::{allan_deviation, AllanSettings};

/// The fixture's series (see the Python script's docstring).
fn series() -> Vec<f64> {
    const A: u64 = 6364136223846793005;
    const C: u64 = 1442695040888963407;
    let mut state: u64 = 12345;
    let mut next = || {
        state = state.wrapping_mul(A).wrapping_add(C);
        2.0 * ((state >> 11) as f64 / 9007199254740992.0) - 1.0
    };
    let mut r = 0.0;
    (0..100_000)
        .map(|_| {
            let w = next();
            r += next();
            w + 1e-3 * r
        })
        .collect()
}

#[test]
fn allan_matches_allantools() {
    let fixture = include_str!("fixtures/allantools_oadev.csv");
    let rows: Vec<(usize, f64)> = fixture
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('m'))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 19);
    let settings = AllanSettings {
        cluster_lengths: Some(rows.iter().map(|r| r.0).collect()),
        ..Default::default()
    };
    let ours = allan_deviation(&series(), 0.01, &settings, &mut |_| {}).unwrap();
    for (i, &(m, want)) in rows.iter().enumerate() {
        let rel = (ours.adev[i] / want - 1.0).abs();
        // Both sum the same squares; only summation order differs (≈1e-12 relative).
        assert!(
            rel < 1e-9,
            "m = {m}: ours {} allantools {want} (rel {rel:e})",
            ours.adev[i]
        );
        assert!((ours.tau_s[i] - m as f64 * 0.01).abs() < 1e-12);
    }
}
