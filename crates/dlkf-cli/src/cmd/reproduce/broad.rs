//! Real data: every available BROAD trial (Laidig et al., Data 6(7):72, 2021, CC BY 4.0) with
//! the paper preset, the default settings and Method B, beside the peers' figures; and the
//! ablation of the extensions (issue 8): the paper preset plus each extension alone, and all
//! together.

use super::common::{deg, in_frame, rmse, run, table, Record, Run};
use super::{Ctx, Report};
use crate::figure::{Axis, Colour, Figure, Panel, Series};
use anyhow::{bail, Context, Result};
use dlkf::{NavigationFrame, OrientationFilter, Quaternion, Settings, ZhuSettings};
use dlkf_io::{CsvReader, Rmse, ZhuOptions};
use serde_json::json;
use std::path::{Path, PathBuf};

/// The shipped trials, relative to the repository root.
const SHIPPED: &str = "crates/dlkf-cli/data/broad";
/// The full 11-trial subset, relative to the repository root.
const SHARED: &str = "../shared/data/broad";

/// The attribution the data's licence requires.
const ATTRIBUTION: &str = "BROAD — A Benchmark for Robust Inertial Orientation Estimation, D. Laidig, \
M. Caruso, A. Cereatti, T. Seel, *Data* 6(7):72, 2021, doi:10.3390/data6070072, licensed CC BY 4.0; \
converted to gzipped CSV without changing any value";

/// Peers' means over the 11-trial subset, degrees (total, heading, inclination), from the
/// subset's README.
const PEERS: [(&str, [f64; 3]); 5] = [
    (
        "VQF 2.1, defaults (causal; gyro bias estimation, magnetic disturbance rejection)",
        [2.38, 2.20, 0.72],
    ),
    (
        "VQF 2.1 offline (acausal, forward-backward)",
        [2.27, 2.16, 0.51],
    ),
    (
        "BasicVQF (no bias estimation, no disturbance rejection)",
        [3.56, 3.29, 1.22],
    ),
    ("Madgwick 9D, β = 0.12", [5.08, 4.17, 2.58]),
    ("Mahony 9D, Kp = 0.74, Ki = 0.0012", [7.90, 6.82, 3.75]),
];

/// Where the trials come from.
pub struct Data {
    /// The directory.
    pub dir: PathBuf,
    /// How it was chosen, for the report.
    pub origin: String,
}

/// The repository root: the nearest ancestor of the current directory holding the shipped
/// trials, else the one this binary was built from.
fn repository_root() -> PathBuf {
    let here = std::env::current_dir().unwrap_or_default();
    let root = here
        .ancestors()
        .find(|d| d.join(SHIPPED).is_dir())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
    std::fs::canonicalize(&root).unwrap_or(root)
}

/// Chooses the trial directory: `--data`, else (not in quick mode) the shared subset next to the
/// repository, else the shipped trials; `None` when there is none.
pub fn locate(given: Option<&Path>, quick: bool) -> Result<Option<Data>> {
    if let Some(d) = given {
        if !d.is_dir() {
            bail!(
                "--data {}: not a directory (expected a folder of BROAD NN_<name>.csv.gz trials)",
                d.display()
            );
        }
        return Ok(Some(Data {
            dir: d.to_path_buf(),
            origin: format!("`--data {}`", d.display()),
        }));
    }
    let root = repository_root();
    let shared = root.join(SHARED);
    if !quick && shared.is_dir() {
        let shared = std::fs::canonicalize(&shared).unwrap_or(shared);
        return Ok(Some(Data {
            dir: shared,
            origin: format!("the BROAD subset in `{SHARED}` (relative to the repository root)"),
        }));
    }
    let shipped = root.join(SHIPPED);
    Ok(shipped.is_dir().then(|| Data {
        dir: shipped,
        origin: format!("the trials shipped in `{SHIPPED}`"),
    }))
}

/// The trial files of `dir`: `NN_<name>.csv.gz`, sorted.
fn trials(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            n.ends_with(".csv.gz")
                && n.len() > 3
                && n.as_bytes()[..2].iter().all(u8::is_ascii_digit)
                && n.as_bytes()[2] == b'_'
        })
        .collect();
    out.sort();
    Ok(out)
}

fn trial_name(p: &Path) -> String {
    p.file_name().map_or(String::new(), |n| {
        n.to_string_lossy().trim_end_matches(".csv.gz").to_string()
    })
}

/// Reads a trial: IMU columns, ground truth (NaN where tracking was lost) and the movement mask.
/// Rows with a non-finite IMU value are skipped, as `dlkf filter` skips them.
fn read_trial(path: &Path) -> Result<Record> {
    let mut csv = CsvReader::open(path)?;
    let names = [
        "t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz", "qw", "qx", "qy", "qz",
        "movement",
    ];
    let idx: Vec<usize> = names
        .iter()
        .map(|n| csv.require(n, None))
        .collect::<Result<_, _>>()?;
    let mut r = Record::with_capacity(65_536);
    let mut mask = Vec::with_capacity(65_536);
    csv.for_each_row(|row| {
        let mut v = [0.0; 15];
        for (slot, &i) in v.iter_mut().zip(&idx) {
            *slot = row.number(i)?.unwrap_or(f64::NAN);
        }
        if v[..10].iter().all(|x| x.is_finite()) {
            r.t.push(v[0]);
            r.gyro.push([v[1], v[2], v[3]]);
            r.accel.push(Some([v[4], v[5], v[6]]));
            r.mag.push(Some([v[7], v[8], v[9]]));
            r.truth.push(Quaternion::new(v[10], v[11], v[12], v[13]));
            mask.push(v[14]);
        }
        Ok(())
    })?;
    r.mask = Some(mask);
    Ok(r)
}

/// A filter configuration of this section.
struct Config {
    key: &'static str,
    label: String,
    file: String,
    /// `Some` for Method A.
    dual: Option<Settings<f64>>,
}

impl Config {
    fn filter(&self) -> Result<Box<dyn OrientationFilter<f64>>> {
        Ok(match self.dual {
            Some(s) => Box::new(super::common::dual(in_frame(s, NavigationFrame::Enu))?),
            None => {
                let base = in_frame(Settings::paper(), NavigationFrame::Enu);
                Box::new(super::common::zhu(ZhuSettings {
                    base,
                    ..ZhuSettings::default()
                })?)
            }
        })
    }

    fn method(&self) -> &'static str {
        if self.dual.is_some() {
            "dual"
        } else {
            "zhu"
        }
    }
}

/// One row of the ablation: summary key, settings file name, label, settings.
type Ablation = (&'static str, &'static str, &'static str, Settings<f64>);

/// The ablation: each extension alone on top of the paper preset, then all of them.
fn ablation() -> [Ablation; 6] {
    let (p, d) = (Settings::<f64>::paper(), Settings::<f64>::default());
    let lowpass = Settings {
        accel_max_g: d.accel_max_g,
        accel_lowpass_time: d.accel_lowpass_time,
        accel_consistency: d.accel_consistency,
        accel_lowpass_norm_gate: d.accel_lowpass_norm_gate,
        accel_adaptation: None,
        accel_noise_std: d.accel_noise_std,
        ..p
    };
    // the same low-pass error, so that the row shows the bypass alone
    let lowpass_only = Settings {
        accel_consistency: None,
        accel_noise_std: d
            .accel_consistency
            .map_or(d.accel_noise_std, |c| c.lowpass_std),
        ..lowpass
    };
    let bias = Settings {
        rest_bias: d.rest_bias,
        motion_bias: d.motion_bias,
        ..p
    };
    let heading = Settings {
        magnetic_model: d.magnetic_model,
        mag_gate: d.mag_gate,
        skip_repeated_mag: d.skip_repeated_mag,
        ..p
    };
    let startup = Settings {
        startup: d.startup,
        ..p
    };
    let all = Settings {
        gyro_max_rate: d.gyro_max_rate,
        max_time_step: d.max_time_step,
        accel_max_g: lowpass.accel_max_g,
        accel_lowpass_time: lowpass.accel_lowpass_time,
        accel_consistency: lowpass.accel_consistency,
        accel_lowpass_norm_gate: lowpass.accel_lowpass_norm_gate,
        accel_adaptation: None,
        accel_noise_std: lowpass.accel_noise_std,
        rest_bias: bias.rest_bias,
        motion_bias: bias.motion_bias,
        steady_turn: d.steady_turn,
        magnetic_model: heading.magnetic_model,
        mag_gate: heading.mag_gate,
        skip_repeated_mag: heading.skip_repeated_mag,
        startup: startup.startup,
        ..p
    };
    [
        (
            "paper_lowpass",
            "paper-lowpass",
            "paper + accelerometer low-pass with its consistency bypass and norm gate (`accel_lowpass_time`, `accel_consistency`, `accel_lowpass_norm_gate`, `accel_max_g`, adaptation off)",
            lowpass,
        ),
        (
            "paper_lowpass_only",
            "paper-lowpass-only",
            "paper + accelerometer low-pass and its norm gate without the consistency bypass (`accel_lowpass_time`, `accel_lowpass_norm_gate`, adaptation off, `accel_noise_std` = the bypass's `lowpass_std`)",
            lowpass_only,
        ),
        (
            "paper_gyro_bias",
            "paper-gyro-bias",
            "paper + gyro-bias estimation at rest and in motion (`rest_bias`, `motion_bias`)",
            bias,
        ),
        (
            "paper_heading",
            "paper-heading",
            "paper + heading-only magnetic stage, default `mag_gate`, `skip_repeated_mag`",
            heading,
        ),
        (
            "paper_startup",
            "paper-startup",
            "paper + fast start-up (`startup`)",
            startup,
        ),
        (
            "paper_all",
            "paper-all-extensions",
            "paper + all four extensions (with the glitch limits `gyro_max_rate`, `accel_max_g` and `max_time_step`, and with `steady_turn`, which reads the gyro-bias row's rest detector)",
            all,
        ),
    ]
}

/// The configurations: the three of the main table, then the ablation.
fn configs(ctx: &Ctx) -> Result<Vec<Config>> {
    let (p, d) = (Settings::<f64>::paper(), Settings::<f64>::default());
    let mut out = vec![
        Config {
            key: "paper",
            label: "`Settings::paper()`".into(),
            file: "settings/paper.toml".into(),
            dual: Some(p),
        },
        Config {
            key: "default",
            label: "`Settings::default()`".into(),
            file: "settings/default.toml".into(),
            dual: Some(d),
        },
        Config {
            key: "method_b",
            label: "Method B (`ZhuSettings::default()`, λ = 0.999)".into(),
            file: "settings/paper.toml".into(),
            dual: None,
        },
    ];
    for (key, name, label, s) in ablation() {
        let file = ctx.files.settings(name, s, ZhuOptions::default())?;
        out.push(Config {
            key,
            label: label.into(),
            file,
            dual: Some(s),
        });
    }
    Ok(out)
}

/// Runs the section (or says why it was skipped).
pub fn section(ctx: &Ctx, report: &mut Report, data: &Option<Data>) -> Result<()> {
    let Some(data) = data else {
        report
            .summary
            .insert("broad".into(), json!({"available": false}));
        report.push(
            "## 7. Real data: BROAD\n\n**Skipped:** no BROAD trials were found (neither \
             `crates/dlkf-cli/data/broad` in the repository nor `../shared/data/broad`; give \
             `--data DIR`).\n",
        );
        return Ok(());
    };
    let files = trials(&data.dir)?;
    if files.is_empty() {
        bail!(
            "{}: no BROAD trials (NN_<name>.csv.gz) in this directory",
            data.dir.display()
        );
    }
    let configs = configs(ctx)?;
    let names: Vec<String> = files.iter().map(|p| trial_name(p)).collect();
    // results[config][trial]
    let mut results: Vec<Vec<Rmse>> = vec![Vec::new(); configs.len()];
    for (i, path) in files.iter().enumerate() {
        ctx.status(&format!("BROAD {}/{} {}", i + 1, files.len(), names[i]));
        let record = read_trial(path)?;
        for (c, out) in configs.iter().zip(results.iter_mut()) {
            let r: Run = run(c.filter()?.as_mut(), &record);
            out.push(rmse(&r, &record).with_context(|| format!("{}: {}", path.display(), c.key))?);
        }
    }
    let means: Vec<Rmse> = results
        .iter()
        .map(|r| {
            Rmse::mean(r)
                .ok_or_else(|| anyhow::anyhow!("{}: no trial evaluated", data.dir.display()))
        })
        .collect::<Result<_>>()?;
    write_section(ctx, report, data, &names, &configs, &results, &means)
}

fn tih(r: &Rmse) -> [String; 3] {
    [deg(r.total, 2), deg(r.heading, 2), deg(r.inclination, 2)]
}

#[allow(clippy::too_many_arguments)]
fn write_section(
    ctx: &Ctx,
    report: &mut Report,
    data: &Data,
    names: &[String],
    configs: &[Config],
    results: &[Vec<Rmse>],
    means: &[Rmse],
) -> Result<()> {
    let main = &configs[..3];
    let mut rows: Vec<Vec<String>> = names
        .iter()
        .enumerate()
        .map(|(t, n)| {
            std::iter::once(n.clone())
                .chain((0..3).flat_map(|c| tih(&results[c][t])))
                .collect()
        })
        .collect();
    rows.push(
        std::iter::once(format!("**mean of {}**", names.len()))
            .chain((0..3).flat_map(|c| tih(&means[c])))
            .collect(),
    );
    let mut header = vec!["trial".to_string()];
    for c in main {
        for m in ["total", "heading", "incl."] {
            header.push(format!("{} {m}", short(c.key)));
        }
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut peers: Vec<Vec<String>> = PEERS
        .iter()
        .map(|(n, v)| {
            vec![
                n.to_string(),
                format!("{}", v[0]),
                format!("{}", v[1]),
                format!("{}", v[2]),
            ]
        })
        .collect();
    for (c, m) in main.iter().zip(means) {
        let [a, b, i] = tih(m);
        peers.push(vec![
            format!("**dlkf, {}** (this run, {} trials)", c.label, names.len()),
            a,
            b,
            i,
        ]);
    }
    let abl_rows: Vec<Vec<String>> = configs
        .iter()
        .enumerate()
        .filter(|(i, c)| *i != 2 && c.dual.is_some())
        .map(|(i, c)| {
            let mut r = vec![c.label.clone()];
            r.extend(results[i].iter().map(|e| deg(e.total, 2)));
            r.extend(tih(&means[i]));
            r.push(format!("`{}`", c.file));
            r
        })
        .collect();
    let mut abl_header: Vec<String> = vec!["settings".into()];
    abl_header.extend(names.iter().map(|n| n[..2].to_string()));
    abl_header.extend([
        "mean total".into(),
        "mean heading".into(),
        "mean incl.".into(),
        "file".into(),
    ]);
    let abl_header: Vec<&str> = abl_header.iter().map(String::as_str).collect();
    let subset_note = if names.len() == 11 {
        "The peers' figures are means over the same 11 trials, so the rows are comparable."
            .to_string()
    } else {
        format!(
            "**The peers' figures are means over all 11 trials of the subset; this run used {}**, \
             so its means are not directly comparable with them.",
            names.len()
        )
    };
    let d = |k: &str| {
        configs
            .iter()
            .position(|c| c.key == k)
            .map_or(f64::NAN, |i| means[i].total)
    };
    let singles: Vec<String> = [
        "paper_lowpass",
        "paper_lowpass_only",
        "paper_gyro_bias",
        "paper_heading",
        "paper_startup",
    ]
    .iter()
    .filter_map(|k| configs.iter().find(|c| c.key == *k).map(|c| (c, d(k))))
    .map(|(c, v)| format!("{} {}° ({:+.2}°)", c.label, deg(v, 2), v - d("paper")))
    .collect();
    let verdict = format!(
        "The paper preset's mean total error is {}°, the default's {}° (VQF 2.1: 2.38° on its 11 \
         trials). Each extension alone, mean total and change against the paper preset: {}. \
         The paper's filter has no answer to linear accelerations whose norm stays near g, to the \
         raw gyro bias, or to magnetic disturbances that pass its norm gate (method-notes §3); the \
         extensions address exactly these, and they work together: paper + all four extensions \
         gives {}°. The start-up extension only acts in the first 5 s, before the evaluated \
         movement phase. The default differs from \"paper + all four\" only by a magnetometer σ \
         of 0.7 instead of 0.5 µT.",
        deg(d("paper"), 2),
        deg(d("default"), 2),
        singles.join("; "),
        deg(d("paper_all"), 2)
    );
    let first = names.first().cloned().unwrap_or_default();
    let data_dir = data.dir.display();
    report.push(&format!(
        "## 7. Real data: BROAD\n\n{} trials from {}: {ATTRIBUTION}. 285.7 Hz, the IMU's own \
         right-handed sensor frame, ground truth from optical tracking in an **ENU** frame whose \
         north is magnetic north (so the filter runs with `frame = ENU`). The official metric: \
         per sample `q_err = q_est ⊗ q_gt⁻¹`, total `2·acos|w|`, heading `2·atan|z/w|`, \
         inclination `2·acos√(w²+z²)`; RMSE over the samples with `movement = 1` and finite truth; \
         the mean is the plain mean of the per-trial RMSEs. The filter runs over the whole trial \
         with one parameter set for all trials; the raw gyro bias (up to 0.5 °/s) is left in.\n\n{}\n\
         Peers (from the subset's README: their released code run on these files):\n\n{}\n{subset_note}\n\n\
         ### Ablation of the extensions (issue 8): total RMSE per trial and means\n\n\
         Each extension alone on top of `Settings::paper()`, all four together, and \
         `Settings::default()`. The extension values are those of `Settings::default()`.\n\n{}\n{verdict}\n\n\
         Rerun one line (trial {first}, default preset):\n\n```sh\n\
         dlkf filter -i {data_dir}/{first}.csv.gz -o est.csv --settings settings/default.toml --frame enu\n\
         dlkf eval --estimate est.csv --truth {data_dir}/{first}.csv.gz --mask movement\n```\n\
         For Method B add `--method zhu` (with `settings/paper.toml`).\n",
        names.len(),
        data.origin,
        table(&header, &rows),
        table(&["filter", "total", "heading", "inclination"], &peers),
        table(&abl_header, &abl_rows),
    ));
    summary(report, names, configs, results, means);
    figure(ctx, report, names, main, results)
}

fn short(key: &str) -> &'static str {
    match key {
        "paper" => "paper",
        "default" => "default",
        _ => "B",
    }
}

fn summary(
    report: &mut Report,
    names: &[String],
    configs: &[Config],
    results: &[Vec<Rmse>],
    means: &[Rmse],
) {
    let mut json = serde_json::Map::new();
    json.insert("available".into(), true.into());
    json.insert("trials".into(), names.to_vec().into());
    for ((c, r), m) in configs.iter().zip(results).zip(means) {
        let per: Vec<_> = r.iter().zip(names).map(|(e, name)| json!({"trial": name, "total_deg": e.total, "heading_deg": e.heading, "inclination_deg": e.inclination})).collect();
        json.insert(
            c.key.into(),
            json!({"method": c.method(), "mean": {"total_deg": m.total, "heading_deg": m.heading, "inclination_deg": m.inclination}, "per_trial": per}),
        );
    }
    report.summary.insert("broad".into(), json.into());
}

fn figure(
    ctx: &Ctx,
    report: &mut Report,
    names: &[String],
    main: &[Config],
    results: &[Vec<Rmse>],
) -> Result<()> {
    let x: Vec<f64> = names
        .iter()
        .map(|n| n[..2].parse::<f64>().unwrap_or(f64::NAN))
        .collect();
    let mut panel = Panel::new(Axis::new("BROAD trial number"), Axis::new("total RMSE (°)"));
    for (i, c) in main.iter().enumerate() {
        let y: Vec<f64> = results[i].iter().map(|e| e.total).collect();
        panel = panel.series(
            Series::points(c.label.trim_matches('`'), &x, &y)
                .colour(Colour::palette(i))
                .width(4),
        );
    }
    let fig = Figure::new("BROAD: total orientation error per trial").panel(panel);
    report.figure(
        ctx,
        fig,
        "broad-total-rmse.png",
        "BROAD: total RMSE per trial for the paper preset, the default settings and Method B",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report says that the default differs from "paper + all four extensions" only by its
    /// magnetometer σ.
    #[test]
    fn all_extensions_are_the_default_but_for_the_magnetometer_noise() {
        let d = Settings::<f64>::default();
        let [.., (key, _, _, all)] = ablation();
        assert_eq!(key, "paper_all");
        assert_ne!(all.mag_noise_std, d.mag_noise_std);
        assert_eq!(
            Settings {
                mag_noise_std: d.mag_noise_std,
                ..all
            },
            d
        );
    }
}
