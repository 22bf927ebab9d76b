//! Issue 8's acceptance test: `Settings::default()` on the BROAD recordings, scored exactly as
//! `dlkf filter --frame enu` + `dlkf eval --mask movement` score it; and the peers (crates/dlkf-peers)
//! on the same trials: VQF's published figures reproduced, Madgwick, Mahony and Fusion with their
//! crates' defaults beaten.
//!
//! Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A Benchmark for Robust Inertial
//! Orientation Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0. Three trials are
//! shipped in crates/dlkf-cli/data/broad; the 11-trial subset is read from ../shared/data/broad when
//! present (skipped, saying so, when absent).

mod common;

use common::{shipped, subset, trials};
use dlkf::{Dlkf, NavigationFrame, Quaternion, Settings};
use dlkf_io::{evaluate, step, ImuReader, ImuReaderOptions, ImuSample, Orientations, Rmse};
use std::path::{Path, PathBuf};

/// VQF 2.1 with its default parameters, per trial (total RMSE, degrees), from
/// `python3 scripts/vqf-broad.py` (the `vqf` package from PyPI); its mean, 2.38 / 2.20 / 0.72,
/// is the README figure of the BROAD subset. The Rust port `vqf-rs` gives the same figures
/// ([`vqf_rs_gives_the_vqf_figures`]).
const VQF_TOTAL: [(&str, f64); 11] = [
    ("01_undisturbed_slow_rotation_A", 1.99),
    ("04_undisturbed_slow_rotation_with_breaks_A", 1.07),
    ("07_undisturbed_fast_rotation_B", 1.75),
    ("12_undisturbed_slow_translation_C", 1.36),
    ("14_undisturbed_slow_translation_with_breaks_B", 0.73),
    ("16_undisturbed_fast_translation_B", 0.74),
    ("21_undisturbed_fast_combined", 4.08),
    ("24_disturbed_tapping_A", 1.55),
    ("27_disturbed_phone_vibration_B", 6.73),
    ("29_disturbed_stationary_magnet_B", 2.38),
    ("33_disturbed_attached_magnet_2cm", 3.75),
];

fn vqf_total(trial: &str) -> f64 {
    VQF_TOTAL
        .iter()
        .find(|(n, _)| *n == trial)
        .map(|(_, v)| *v)
        .expect("a BROAD subset trial")
}

/// Filters one trial with the default settings in ENU and scores it with the movement mask.
/// No stage ever starts again ([`dlkf::Outcome::Restarted`]): real motion never looks like a
/// turn the gyro missed.
fn score(path: &Path) -> Rmse {
    let settings = Settings {
        frame: NavigationFrame::Enu,
        ..Settings::default()
    };
    let mut filter = Dlkf::new(settings).expect("default settings are valid");
    let mut previous_t = None;
    score_with(path, |s| {
        let used = step(&mut filter, s, previous_t);
        assert!(
            !used.restarted,
            "{}: a stage restarted at t = {} s",
            path.display(),
            s.t
        );
        previous_t = Some(s.t);
        let e = dlkf::OrientationFilter::estimate(&filter).expect("initialised by the first row");
        e.best_quaternion()
    })
}

/// The trials' sampling interval, s (as `scripts/vqf-broad.py` gives it to VQF).
const BROAD_DT: f64 = 1.0 / 285.714285714;

/// VQF (`vqf-rs`, default parameters, 9D) on one trial, scored as [`score`] scores dlkf.
fn score_vqf(path: &Path) -> Rmse {
    let mut vqf = dlkf_peers::vqf(BROAD_DT, true);
    score_with(path, |s| quaternion(vqf(&peer_sample(s))))
}

/// The peers' form of a BROAD sample (whose rows all have every sensor).
fn peer_sample(s: &ImuSample) -> dlkf_peers::Sample<f64> {
    let missing = [f64::NAN; 3];
    (s.gyro, s.accel.unwrap_or(missing), s.mag.unwrap_or(missing))
}

fn quaternion(q: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(q[0], q[1], q[2], q[3])
}

/// Runs `filter` (one sample in, its orientation out) over a trial and scores it with the
/// movement mask.
fn score_with(path: &Path, mut filter: impl FnMut(&ImuSample) -> Quaternion<f64>) -> Rmse {
    let mut reader = ImuReader::open(path, &ImuReaderOptions::default()).expect("readable trial");
    let mut q = Vec::new();
    while let Some(s) = reader.next_sample().expect("well-formed trial") {
        q.push(filter(&s));
    }
    let estimate = Orientations {
        file: "estimate".into(),
        t: None,
        q,
        mask: None,
        lines: None,
        first_non_unit: None,
    };
    let truth = Orientations::read(path, Some("movement")).expect("truth columns");
    evaluate(&estimate, &truth).expect("rows pair up").0
}

/// The 11 trials when present, else (saying so) the shipped three.
fn subset_or_shipped() -> Vec<PathBuf> {
    let files = trials(&subset());
    if !files.is_empty() {
        return files;
    }
    eprintln!(
        "the BROAD subset ({}) is not present: the shipped trials only",
        subset().display()
    );
    trials(&shipped())
}

fn trial_name(p: &Path) -> String {
    p.file_name()
        .unwrap()
        .to_string_lossy()
        .trim_end_matches(".csv.gz")
        .to_string()
}

#[test]
fn shipped_trials_score_within_a_quarter_degree_of_vqf_or_better() {
    let dir = shipped();
    let files = trials(&dir);
    assert_eq!(
        files.len(),
        3,
        "the three shipped trials in {}",
        dir.display()
    );
    for f in files {
        let (name, r) = (trial_name(&f), score(&f));
        let vqf = vqf_total(&name);
        eprintln!(
            "{name}: total {:.2} heading {:.2} inclination {:.2} (VQF total {vqf:.2})",
            r.total, r.heading, r.inclination
        );
        assert!(
            r.total <= vqf + 0.25,
            "{name}: total {:.2}° vs VQF {vqf:.2}°",
            r.total
        );
    }
}

#[test]
fn the_broad_subset_meets_issue_8() {
    let dir = subset();
    let files = trials(&dir);
    if files.is_empty() {
        eprintln!(
            "skipping: the BROAD subset ({}) is not present",
            dir.display()
        );
        return;
    }
    assert_eq!(files.len(), 11, "the 11-trial subset");
    let per_trial: Vec<(String, Rmse)> = files.iter().map(|f| (trial_name(f), score(f))).collect();
    for (name, r) in &per_trial {
        let vqf = vqf_total(name);
        eprintln!(
            "{name}: {:.2} / {:.2} / {:.2} (VQF total {vqf:.2})",
            r.total, r.heading, r.inclination
        );
        assert!(
            r.total <= vqf + 2.0,
            "{name}: {:.2}° is more than 2° worse than VQF's {vqf:.2}°",
            r.total
        );
    }
    let rmse: Vec<Rmse> = per_trial.into_iter().map(|(_, r)| r).collect();
    let mean = Rmse::mean(&rmse).expect("11 trials");
    eprintln!(
        "mean: {:.2} / {:.2} / {:.2}",
        mean.total, mean.heading, mean.inclination
    );
    // issue 8: ≤ 2.5 / 2.3 / 0.80; and better than VQF's 2.38 total and 2.20 heading
    assert!(
        mean.total <= 2.38 && mean.heading <= 2.20 && mean.inclination <= 0.80,
        "{mean:?}"
    );
}

#[test]
fn vqf_rs_gives_the_vqf_figures() {
    // VQF_TOTAL is rounded to 0.01°
    for f in subset_or_shipped() {
        let (name, r) = (trial_name(&f), score_vqf(&f));
        let expected = vqf_total(&name);
        eprintln!(
            "{name}: VQF (vqf-rs) total {:.3}, VQF (C++) {expected:.2}",
            r.total
        );
        assert!(
            (r.total - expected).abs() <= 0.005 + 1e-9,
            "{name}: {} against {expected}",
            r.total
        );
    }
}

/// Madgwick, Mahony (f64) and Fusion (f32) with their crates' defaults, 9D, on one trial; their
/// frame (NWU) turned into BROAD's ENU (a quarter turn about the vertical).
fn score_peers(path: &Path) -> [(&'static str, Rmse); 3] {
    let nwu_to_enu = Quaternion::from_axis_angle([0.0, 0.0, 1.0], core::f64::consts::FRAC_PI_2);
    let to_enu = |q: [f64; 4]| nwu_to_enu * quaternion(q);
    let mut madgwick = dlkf_peers::madgwick::<f64>(BROAD_DT, true);
    let mut mahony = dlkf_peers::mahony::<f64>(BROAD_DT, true);
    let mut fusion = dlkf_peers::fusion(BROAD_DT, true);
    let as_f32 = |v: [f64; 3]| v.map(|x| x as f32);
    [
        (
            "Madgwick",
            score_with(path, |s| to_enu(madgwick(&peer_sample(s)))),
        ),
        (
            "Mahony",
            score_with(path, |s| to_enu(mahony(&peer_sample(s)))),
        ),
        (
            "Fusion",
            score_with(path, |s| {
                let (g, a, m) = peer_sample(s);
                let f = dlkf_peers::fusion_sample(&(as_f32(g), as_f32(a), as_f32(m)));
                to_enu(fusion(&f).map(f64::from))
            }),
        ),
    ]
}

#[test]
fn the_default_beats_the_peers_crates_on_broad() {
    // the peers with their crates' defaults
    let files = subset_or_shipped();
    let per_trial: Vec<[(&str, Rmse); 4]> = files
        .iter()
        .map(|f| {
            let [m, h, x] = score_peers(f);
            let scores = [("dlkf default", score(f)), m, h, x];
            for (peer, r) in &scores {
                eprintln!(
                    "{}: {peer} {:.2} / {:.2} / {:.2}",
                    trial_name(f),
                    r.total,
                    r.heading,
                    r.inclination
                );
            }
            scores
        })
        .collect();
    let means: Vec<(&str, Rmse)> = (0..4)
        .map(|i| {
            let r: Vec<Rmse> = per_trial.iter().map(|t| t[i].1).collect();
            (per_trial[0][i].0, Rmse::mean(&r).expect("trials"))
        })
        .collect();
    for (peer, m) in &means {
        eprintln!(
            "mean of {}: {peer} {:.2} / {:.2} / {:.2}",
            files.len(),
            m.total,
            m.heading,
            m.inclination
        );
    }
    let dlkf = means[0].1.total;
    for (peer, m) in &means[1..] {
        assert!(
            dlkf < m.total,
            "dlkf {dlkf:.2}° against {peer} {:.2}°",
            m.total
        );
    }
}
