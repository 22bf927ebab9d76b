//! `dlkf reproduce --quick`: the real binary writes the report, its figures and the summary, and
//! the summary's key numbers meet the bounds the issue states.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

/// One quick run shared by the checks (it takes a few seconds).
fn quick_run(out: &Path) -> Value {
    Command::cargo_bin("dlkf")
        .expect("binary built")
        .args(["reproduce", "--quick", "--out"])
        .arg(out)
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("summary.json: {} is not a number: {x}", path.join(".")))
}

#[test]
fn quick_reproduction_meets_the_stated_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let s = quick_run(dir.path());
    assert_eq!(s["quick"], Value::Bool(true));

    // §6.2: Method A's attitude RMSE under magnetic disturbance at most 0.7× Method B's.
    let a = num(
        &s,
        &["magnetic_disturbance", "method_a_paper", "attitude_deg"],
    );
    let b = num(&s, &["magnetic_disturbance", "method_b", "attitude_deg"]);
    assert!(a > 0.0 && a <= 0.7 * b, "Method A {a}° vs Method B {b}°");
    assert_eq!(num(&s, &["magnetic_disturbance", "samples"]), 31_120.0);
    assert_eq!(
        num(&s, &["magnetic_disturbance", "forgetting_factor"]),
        0.999
    );

    // The switchable stage: roll and pitch bitwise equal with the magnetic stage off.
    let sw = &s["magnetic_stage_switch"];
    assert_eq!(sw["paper"]["bitwise_equal"], Value::Bool(true));
    assert_eq!(sw["default"]["bitwise_equal"], Value::Bool(true));
    assert_eq!(
        sw["method_b"]["bitwise_equal"],
        Value::Bool(false),
        "Method B couples the vectors"
    );

    // §6.3.1: static turntable RMSE below 0.1° in pitch and roll (paper preset, as in the paper).
    for axis in ["pitch_deg", "roll_deg"] {
        let v = num(&s, &["turntable", "static", "paper", axis]);
        assert!(v > 0.0 && v < 0.1, "static turntable {axis} = {v}");
    }

    // §4: white noise gives the best pitch estimate with the paper's filter.
    let mae = |m: &str| num(&s, &["sinusoidal_pitch", m, "paper", "pitch_mae_deg"]);
    assert!(mae("model1") <= mae("model2") && mae("model1") <= mae("model3"));

    // §6.1: the white part of the simulated Model-3 record is recovered within 2 %.
    let m1 = num(
        &s["noise_identification"]["fits"][0]["parameters"][0],
        &["estimate"],
    );
    assert!((m1 / 4.658634e-6 - 1.0).abs() < 0.02, "Model 1 σ² = {m1}");

    // BROAD: the shipped trials are found and the default preset beats the paper preset.
    let broad = &s["broad"];
    assert_eq!(broad["available"], Value::Bool(true));
    assert_eq!(broad["trials"].as_array().map(Vec::len), Some(3));
    // each per-trial entry names its trial, in the order of `trials`
    for (k, trial) in broad["trials"].as_array().unwrap().iter().enumerate() {
        assert_eq!(&broad["default"]["per_trial"][k]["trial"], trial);
    }
    let total = |k: &str| num(broad, &[k, "mean", "total_deg"]);
    assert!(
        total("default") < total("paper"),
        "default {} vs paper {}",
        total("default"),
        total("paper")
    );

    // The report and every figure it references exist.
    let report = std::fs::read_to_string(dir.path().join("report.md")).expect("report.md written");
    assert!(report.contains("quick version"));
    for n in 1..=7 {
        assert!(
            report.contains(&format!("\n## {n}. ")),
            "section {n} missing"
        );
    }
    let figures: Vec<&str> = report
        .split("](")
        .skip(1)
        .filter_map(|r| r.split(')').next())
        .filter(|f| f.ends_with(".png"))
        .collect();
    assert!(
        figures.len() >= 10,
        "only {} figures referenced",
        figures.len()
    );
    for f in figures {
        let bytes =
            std::fs::read(dir.path().join(f)).unwrap_or_else(|_| panic!("figure {f} missing"));
        assert_eq!(&bytes[..4], b"\x89PNG", "{f} is not a PNG");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn written_settings_and_scenarios_rerun_a_table_line() {
    // The settings file of the paper preset and the scenario file read back through the CLI.
    let dir = tempfile::tempdir().unwrap();
    quick_run(dir.path());
    for f in [
        "settings/paper.toml",
        "settings/default.toml",
        "settings/paper-all-extensions.toml",
    ] {
        Command::cargo_bin("dlkf")
            .unwrap()
            .args(["settings", "--check"])
            .arg(dir.path().join(f))
            .assert()
            .success();
    }
    let csv = dir.path().join("dist.csv");
    Command::cargo_bin("dlkf")
        .unwrap()
        .args(["sim", "--seed", "0", "--scenario"])
        .arg(dir.path().join("scenarios/magnetic-disturbance.toml"))
        .arg("-o")
        .arg(&csv)
        .assert()
        .success();
    let est = dir.path().join("a.csv");
    Command::cargo_bin("dlkf")
        .unwrap()
        .args(["filter", "--settings"])
        .arg(dir.path().join("settings/paper.toml"))
        .arg("-i")
        .arg(&csv)
        .arg("-o")
        .arg(&est)
        .assert()
        .success();
    let out = Command::cargo_bin("dlkf")
        .unwrap()
        .args(["eval", "--json", "--estimate"])
        .arg(&est)
        .arg("--truth")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
    let eval: Value = serde_json::from_slice(&out.stdout).expect("eval --json");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for (axis, key) in [("roll", "roll_deg"), ("pitch", "pitch_deg")] {
        let rerun = num(&eval, &["rmse_deg", axis]);
        let reported = num(&summary, &["magnetic_disturbance", "method_a_paper", key]);
        // The filter output rounds quaternions to 9 decimals; nothing else differs.
        assert!(
            (rerun - reported).abs() < 1e-4,
            "{axis}: rerun {rerun} vs report {reported}"
        );
    }
}
