//! §6.1, Table 1 and Figure 7: a simulated static gyro record from Table 1 Model 3, analysed as
//! `dlkf noise` does (mean removed, Haar wavelet variance, GMWM fits of Models 1–3).

use super::common::{table, thin};
use super::{Ctx, Report};
use crate::cmd::noise;
use crate::figure::{Axis, Colour, Figure, Legend, Panel, Series};
use anyhow::{Context, Result};
use dlkf_noise::gmwm::{self, GmwmFit, GmwmSettings};
use dlkf_noise::{wavelet_variance, ModelSpec, WaveletSettings, WaveletVariance};
use dlkf_sim::Scenario;
use serde_json::json;

/// The paper's record length.
const FULL_SAMPLES: u64 = 448_915;
/// The record length of `--quick`.
const QUICK_SAMPLES: u64 = 1 << 17;

/// One parameter of the paper's Table 1: name as printed, estimate, interval.
struct PaperParameter {
    name: &'static str,
    estimate: f64,
    ci: (f64, f64),
}

const fn p(name: &'static str, estimate: f64, lo: f64, hi: f64) -> PaperParameter {
    PaperParameter {
        name,
        estimate,
        ci: (lo, hi),
    }
}

/// Table 1 in the order of the GMWM output (`dlkf noise`): per term, AR1 `φ` then `σ²`, AR1
/// terms by increasing φ. The paper's "β" is the AR1 coefficient φ (method-notes §5.4).
const TABLE1: [(&str, &str, &[PaperParameter]); 3] = [
    (
        "Model 1",
        "wn",
        &[p("σ²", 4.654064e-06, 4.639158e-06, 4.668971e-06)],
    ),
    (
        "Model 2",
        "gm",
        &[
            p("β", 5.342647e-02, 5.106282e-02, 5.579013e-02),
            p("σ²", 4.653360e-06, 4.639986e-06, 4.666734e-06),
        ],
    ),
    (
        "Model 3",
        "gm+gm+gm",
        &[
            p("β₃", 3.307696e-02, 3.307696e-02, 3.307696e-02),
            p("σ₃²", 4.658634e-06, 4.640222e-06, 4.677046e-06),
            p("β₁", 9.990636e-01, 9.990636e-01, 9.990636e-01),
            p("σ₁²", 9.246705e-12, 5.989062e-12, 1.250435e-11),
            p("β₂", 9.999861e-01, 9.999861e-01, 9.999861e-01),
            p("σ₂²", 8.794771e-13, 4.427838e-13, 1.316170e-12),
        ],
    ),
];

/// Runs the experiment and writes its section.
pub fn section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let mut scenario = Scenario::builtin("static")?;
    let n = if ctx.quick {
        QUICK_SAMPLES
    } else {
        FULL_SAMPLES
    };
    if ctx.quick {
        scenario.name = "static-quick".into();
        scenario.samples = Some(n);
    }
    let file = ctx.files.scenario(&scenario)?;
    let mut x = scenario
        .simulate(ctx.seed)?
        .map(|s| s.map(|s| s.gyro[0]))
        .collect::<Result<Vec<f64>, _>>()?;
    let rate = scenario.sample_rate_hz;
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter_mut().for_each(|v| *v -= mean);
    let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {})
        .context("wavelet variance")?;
    let settings = GmwmSettings::default();
    let mut fits = Vec::new();
    for (label, model, _) in TABLE1 {
        let spec = ModelSpec::parse(model)?;
        let fit = gmwm::fit(&wv, &spec, &settings, &mut |_| {})
            .with_context(|| format!("GMWM fit of {label}"))?;
        fits.push(fit);
    }
    let (rows, json_fits) = table_rows(&fits);
    report.summary.insert(
        "noise_identification".into(),
        json!({"samples": n, "sample_rate_hz": rate, "fits": json_fits}),
    );
    report.push(&format!(
        "## 2. §6.1, Table 1 and Figure 7: noise identification of a static gyro record\n\n\
         A static record of {n} samples at 100 Hz (scenario `{file}`, seed {seed}; the paper's record \
         has 448,915) whose gyro noise is Table 1 Model 3, i.e. the paper's own fit. The x gyro is \
         analysed exactly as `dlkf noise` does: mean removed, Haar wavelet variance at τ = 2¹…2^{levels} \
         samples with 95 % intervals, GMWM fits (seed 0) of Model 1 (`wn`), Model 2 (`gm`) and \
         Model 3 (`gm+gm+gm`). Parameters are per sample at 100 Hz, σ² in (rad/s)²; the paper's \
         \"β\" is the AR(1) coefficient φ. dlkf's intervals are two-sided 95 % (± 1.96 SE), \
         printed as `dlkf noise` prints them: clipped to the parameter's range (a variance's at \
         0, a φ's at 0 and 1) and then marked `clipped at the edge`, or `(not identifiable)` \
         where the fit gives no standard error (docs/noise.md).\n\n{table}\n\
         {recovery}\n\nRerun:\n\n```sh\n\
         dlkf sim --scenario {file} --seed {seed} -o static.csv\n\
         dlkf noise --input static.csv --columns gx --plot wv.png\n```\n",
        seed = ctx.seed,
        levels = wv.len(),
        recovery = recovery(&fits[2], n),
        table = table(&["model", "parameter", "paper estimate", "paper 95 % interval", "dlkf estimate", "dlkf 95 % interval"], &rows),
    ));
    figure(ctx, report, &x, rate, &wv, &fits)
}

/// How many of the true Model 3 parameters (the paper's values, from which the record was
/// simulated) lie inside dlkf's intervals, and why the others do not.
fn recovery(fit: &GmwmFit, samples: u64) -> String {
    let truth = TABLE1[2].2;
    let missed: Vec<&str> = truth
        .iter()
        .zip(&fit.parameters)
        .filter(|(t, e)| !matches!(e.clipped_interval(), Some([lo, hi]) if lo <= t.estimate && t.estimate <= hi))
        .map(|(t, _)| t.name)
        .collect();
    let head = format!(
        "The record was simulated from Model 3, so the paper's Model 3 values are its true \
         parameters: {} of 6 lie inside dlkf's 95 % intervals.",
        6 - missed.len()
    );
    if missed.is_empty() {
        return head;
    }
    format!(
        "{head} Not recovered: {}. The reason is identifiability, not the fit: the slow \
         components (φ = 0.99906 and 0.99999, correlation times 10.7 s and 719 s) show only at \
         scales near the record length, where the wavelet variance has few degrees of freedom, so \
         a record of {} samples cannot separate them from each other or from a random walk (an \
         interval is \"not identifiable\" where φ reaches its bound). The paper's zero-width β intervals show \
         the same degeneracy. The paper's Model 1 and 2 values are fits of its real record, not \
         truths; on this record the fitted white part should be close to Model 3's third \
         component (σ² = 4.66e-6, β = 0.033).",
        missed.join(", "),
        samples
    )
}

/// Table rows and JSON of the fits beside the paper's values.
fn table_rows(fits: &[GmwmFit]) -> (Vec<Vec<String>>, Vec<serde_json::Value>) {
    let mut rows = Vec::new();
    let mut json_fits = Vec::new();
    for ((label, model, paper), fit) in TABLE1.iter().zip(fits) {
        let mut params = Vec::new();
        for (pp, est) in paper.iter().zip(&fit.parameters) {
            rows.push(vec![
                label.to_string(),
                format!("{} ({})", pp.name, est.name),
                format!("{:.4e}", pp.estimate),
                format!("({:.4e}; {:.4e})", pp.ci.0, pp.ci.1),
                format!("{:.4e}", est.estimate),
                noise::fmt_ci(est, 4),
            ]);
            let [ci_low, ci_high] = noise::ci95(est);
            params.push(json!({
                "name": est.name, "paper_name": pp.name, "paper_estimate": pp.estimate,
                "estimate": est.estimate, "ci_low": ci_low, "ci_high": ci_high,
            }));
        }
        json_fits.push(json!({"model": model, "parameters": params, "chi_square": fit.chi_square, "dof": fit.dof}));
    }
    (rows, json_fits)
}

fn figure(
    ctx: &Ctx,
    report: &mut Report,
    x: &[f64],
    rate: f64,
    wv: &WaveletVariance,
    fits: &[GmwmFit],
) -> Result<()> {
    let t: Vec<f64> = (0..x.len()).map(|i| i as f64 / rate).collect();
    let tau: Vec<f64> = wv.tau.iter().map(|&k| k as f64 / rate).collect();
    let mut lower = Panel::new(
        Axis::new("scale τ (s)").log10(),
        Axis::new("wavelet variance ((rad/s)²)").log10(),
    )
    .series(Series::band("95 % interval", &tau, &wv.ci_low, &wv.ci_high).colour(Colour::GREY))
    .series(Series::points("Haar wavelet variance", &tau, &wv.variance).colour(Colour::BLACK))
    .legend(Legend::LowerLeft);
    for (i, ((label, _, _), fit)) in TABLE1.iter().zip(fits).enumerate() {
        lower = lower.series(
            Series::line(&format!("GMWM {label}"), &tau, &fit.fitted).colour(Colour::palette(i)),
        );
    }
    let fig = Figure::new(
        "§6.1 Figure 7: static gyro record and its Haar wavelet variance with GMWM fits",
    )
    .panel(
        Panel::new(
            Axis::new("time (s)"),
            Axis::new("gyro x, mean removed (rad/s)"),
        )
        .title("record (every k-th sample drawn)")
        .series(Series::line("", &thin(&t, 20_000), &thin(x, 20_000)).width(1)),
    )
    .panel(lower);
    report.figure(ctx, fig, "fig7-wavelet-variance.png", "Figure 7: the static gyro record and its wavelet variance with the GMWM fits of Models 1–3")
}
