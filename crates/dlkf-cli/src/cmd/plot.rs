//! `dlkf plot`: roll, pitch and yaw of an estimate over time against its reference, and the
//! errors over time (as in the paper's Figures 9, 10, 12 and 15), as PNG or SVG.

use crate::figure::{Axis, Colour, Figure, Legend, Panel, Series};
use dlkf_io::{pair_rows, sample_errors, Orientations};
use std::path::PathBuf;

/// At most this many points per drawn series (min/max per bucket keeps spikes visible).
const MAX_POINTS: usize = 4000;

/// Arguments of `dlkf plot`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "The estimate needs qw,qx,qy,qz (e.g. `dlkf filter` output) and, for a time \
axis, t; the truth file needs qw,qx,qy,qz in the same navigation frame. Angles are the ZYX Euler \
angles of the quaternions; errors are the BROAD total/heading/inclination errors."
)]
pub struct Args {
    /// Estimate CSV.
    #[arg(long)]
    pub estimate: PathBuf,
    /// Reference (ground-truth) CSV; without it only the estimate is drawn.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Output figure: `.png` or `.svg`.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Draw the errors only where this column of the truth file is 1 (e.g. `movement`).
    #[arg(long, value_name = "COLUMN", requires = "truth")]
    pub mask: Option<String>,
    /// Figure title (default: the estimate's file name).
    #[arg(long)]
    pub title: Option<String>,
}

/// Runs `dlkf plot`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::usage::file_only("--output", &args.output)?;
    crate::figure::FigureFormat::of(&args.output)?;
    for input in std::iter::once(&args.estimate).chain(&args.truth) {
        dlkf_io::check_not_input(&args.output, input)?;
    }
    let est = Orientations::read(&args.estimate, None)?;
    est.check_times()?; // the time axis
    let finite = |q: &dlkf::Quaternion<f64>| [q.w, q.x, q.y, q.z].iter().all(|v| v.is_finite());
    if !est.q.iter().any(finite) {
        anyhow::bail!(
            "{}: no estimate to plot, expected at least one row with finite qw,qx,qy,qz (every row's are empty or NaN)",
            args.estimate.display()
        );
    }
    let truth = args
        .truth
        .as_deref()
        .map(|p| Orientations::read(p, args.mask.as_deref()))
        .transpose()?;
    let (time, time_label) = match &est.t {
        Some(t) => (t.clone(), "time (s)"),
        None => ((0..est.q.len()).map(|i| i as f64).collect(), "sample"),
    };
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| format!("{} — orientation", args.estimate.display()));
    let est_angles = euler_deg(&est, (0..est.q.len()).collect());
    let mut figure = Figure::new(&title);
    let (truth_angles, errors) = match &truth {
        Some(g) => {
            let (pairs, _) = pair_rows(&est, g)?;
            let ti: Vec<usize> = pairs.iter().map(|p| p.1).collect();
            let ei: Vec<usize> = pairs.iter().map(|p| p.0).collect();
            let t_pairs: Vec<f64> = ei.iter().map(|&i| time[i]).collect();
            (
                Some((t_pairs.clone(), euler_deg(g, ti))),
                Some((t_pairs, errors_deg(&est, g, &pairs))),
            )
        }
        None => (None, None),
    };
    for (k, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let mut panel = Panel::new(Axis::new(time_label), Axis::new(&format!("{name} (°)")));
        if let Some((t, a)) = &truth_angles {
            panel = panel.series(angle_series("reference", t, &a[k]).colour(Colour::BLACK));
        }
        panel = panel
            .series(angle_series("estimate", &time, &est_angles[k]).colour(Colour::palette(0)));
        figure = figure.panel(panel);
    }
    if let Some((t, e)) = &errors {
        let mut panel =
            Panel::new(Axis::new(time_label), Axis::new("error (°)")).legend(Legend::UpperLeft);
        for (k, name) in ["total", "heading", "inclination"].iter().enumerate() {
            panel = panel
                .series(decimated(Series::line, name, t, &e[k]).colour(Colour::palette(k + 1)));
        }
        figure = figure.panel(panel);
    }
    figure.size(1400, 300).save(&args.output)
}

/// Roll, pitch, yaw in degrees of the given rows.
fn euler_deg(o: &Orientations, rows: Vec<usize>) -> [Vec<f64>; 3] {
    let mut out: [Vec<f64>; 3] = Default::default();
    for i in rows {
        let q = o.q[i];
        let e = q.normalized().to_euler();
        for (v, a) in out.iter_mut().zip([e.roll, e.pitch, e.yaw]) {
            v.push(a.to_degrees());
        }
    }
    out
}

/// The angle `y` (degrees) at times `x` with a NaN point inserted between two samples more than
/// 180° apart (the angle wrapping around), so that no line is drawn across the plot and no
/// sample is lost (replacing the sample after a wrap lost every other one of a heading that
/// wraps at each sample).
fn break_wraps(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut out = (Vec::with_capacity(x.len()), Vec::with_capacity(y.len()));
    for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
        if i > 0 && (yi - y[i - 1]).abs() > 180.0 {
            out.0.push(0.5 * (x[i - 1] + xi));
            out.1.push(f64::NAN);
        }
        out.0.push(xi);
        out.1.push(yi);
    }
    out
}

/// An angle's series: [`break_wraps`], then [`decimated`].
fn angle_series(name: &str, x: &[f64], y: &[f64]) -> Series {
    let (x, y) = break_wraps(x, y);
    decimated(Series::line, name, &x, &y)
}

/// Total, heading and inclination errors in degrees for each pair (NaN where masked out).
fn errors_deg(est: &Orientations, truth: &Orientations, pairs: &[(usize, usize)]) -> [Vec<f64>; 3] {
    let mut out: [Vec<f64>; 3] = Default::default();
    for &(i, j) in pairs {
        let masked_in = truth.mask.as_ref().is_none_or(|m| m[j] == 1.0);
        let e = sample_errors(&est.q[i], &truth.q[j]);
        for (v, a) in out.iter_mut().zip([e.total, e.heading, e.inclination]) {
            v.push(if masked_in { a.to_degrees() } else { f64::NAN });
        }
    }
    out
}

/// A series built from at most about [`MAX_POINTS`] points ([`decimate`]).
fn decimated(make: fn(&str, &[f64], &[f64]) -> Series, name: &str, x: &[f64], y: &[f64]) -> Series {
    let (xs, ys) = decimate(x, y);
    make(name, &xs, &ys)
}

/// The points drawn for `(x, y)`: all of them up to [`MAX_POINTS`]; beyond, for each bucket of
/// consecutive samples and each run of finite values in it, the run's minimum and maximum in
/// time order, and a NaN for each break (a gap, a masked row, an angle's ±180° wrap), so that no
/// line joins the two sides of a break (a bucket with a wrap joined −179° to 179°: a line across
/// the whole panel). A bucket broken into more than [`MAX_RUNS`] runs (a heading near ±180°
/// that wraps every few samples) is drawn as the extent of its values below their midrange and
/// of those above it, each a segment of its own: at most about `3·MAX_RUNS` points a bucket.
fn decimate(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= MAX_POINTS {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let bucket = n.div_ceil(MAX_POINTS / 2);
    let (mut xs, mut ys) = (
        Vec::with_capacity(MAX_POINTS),
        Vec::with_capacity(MAX_POINTS),
    );
    let mut point = |k: usize, v: f64| {
        // one NaN for consecutive breaks
        if v.is_finite() || ys.last().is_none_or(|l: &f64| l.is_finite()) {
            xs.push(x[k]);
            ys.push(v);
        }
    };
    for start in (0..n).step_by(bucket) {
        let end = (start + bucket).min(n);
        let runs = finite_runs(&y[start..end]);
        if runs.len() > MAX_RUNS {
            // the values below and above their midrange, each a segment of its own
            let finite: Vec<usize> = (start..end).filter(|&k| y[k].is_finite()).collect();
            let Some((lo, hi)) = extremes(y, finite.iter().copied()) else {
                continue;
            };
            let mid = 0.5 * (y[lo] + y[hi]);
            let below = extremes(y, finite.iter().copied().filter(|&k| y[k] < mid));
            let above = extremes(y, finite.iter().copied().filter(|&k| y[k] >= mid));
            for (first, last) in below.into_iter().chain(above) {
                point(start, f64::NAN);
                point(first, y[first]);
                point(last, y[last]);
            }
            point(start, f64::NAN);
            continue;
        }
        let mut next = start;
        for (a, b) in runs.into_iter().map(|(a, b)| (start + a, start + b)) {
            if a > next {
                point(next, f64::NAN); // the break before this run
            }
            let (first, last) = extremes(y, a..b).unwrap_or((a, a));
            point(first, y[first]);
            if last != first {
                point(last, y[last]);
            }
            next = b;
        }
        if next < end {
            point(next, f64::NAN); // a break at the bucket's end
        }
    }
    (xs, ys)
}

/// The indices of the smallest and the largest of `y` over `indices`, in time order.
fn extremes(y: &[f64], indices: impl Iterator<Item = usize> + Clone) -> Option<(usize, usize)> {
    let by_value = |p: &usize, q: &usize| y[*p].total_cmp(&y[*q]);
    let lo = indices.clone().min_by(by_value)?;
    let hi = indices.max_by(by_value)?;
    Some((lo.min(hi), lo.max(hi)))
}

/// The most runs of finite values a bucket of [`decimate`] is drawn with.
const MAX_RUNS: usize = 3;

/// The `[start, end)` index ranges of the runs of finite values of `y`.
fn finite_runs(y: &[f64]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = None;
    for (k, v) in y.iter().enumerate() {
        match (v.is_finite(), start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                runs.push((a, k));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        runs.push((a, y.len()));
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlkf::Quaternion;

    #[test]
    fn wraps_are_broken() {
        let (x, y) = break_wraps(&[0.0, 1.0, 2.0, 3.0], &[170.0, 179.0, -179.0, -170.0]);
        assert_eq!(x, [0.0, 1.0, 1.5, 2.0, 3.0]);
        assert!(y[2].is_nan() && y[3] == -179.0 && y[4] == -170.0);
    }

    /// A yaw turning through ±180° many times, decimated: no two points drawn joined by a line
    /// lie more than 180° apart (a bucket holding a wrap drew one across the panel).
    #[test]
    fn decimation_keeps_the_breaks_of_wraps() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|t| (t * 37.0 + 180.0) % 360.0 - 180.0)
            .collect();
        let (xb, yb) = break_wraps(&x, &y);
        let (xs, ys) = decimate(&xb, &yb);
        assert!(
            xs.len() == ys.len() && ys.len() < 2 * MAX_POINTS,
            "{}",
            ys.len()
        );
        // a heading that wraps at every sample stays bounded (it gave a point per sample)
        let alternating: Vec<f64> = (0..n)
            .map(|k| if k % 2 == 0 { 179.95 } else { -179.95 })
            .collect();
        let (xb, yb) = break_wraps(&x, &alternating);
        let (xa, ya) = decimate(&xb, &yb);
        // MAX_POINTS / 2 buckets of at most 3 · MAX_RUNS points and a break
        let bound = (3 * MAX_RUNS + 1) * MAX_POINTS / 2;
        assert!(xa.len() <= bound, "{}", xa.len());
        // drawn on both sides, not as a gap: about half the points at each
        let sides = |v: f64| ya.iter().filter(|y| (*y - v).abs() < 1e-9).count();
        assert!(
            sides(179.95) > 1000 && sides(-179.95) > 1000,
            "{}",
            sides(179.95)
        );
        assert!(ys.iter().filter(|v| v.is_nan()).count() > 50);
        for w in ys.windows(2) {
            // a NaN on either side is a break: nothing drawn
            let jump = (w[1] - w[0]).abs();
            assert!(jump.is_nan() || jump <= 180.0, "{w:?}");
        }
        assert!(xs.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn rows_without_an_estimate_or_a_truth_have_no_error_drawn() {
        let nan = Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        let q = Quaternion::from_euler(dlkf::EulerAngles::from_degrees(10.0, 0.0, 0.0));
        let file = |q: Vec<Quaternion<f64>>| Orientations {
            file: String::new(),
            t: None,
            q,
            mask: None,
            lines: None,
            first_non_unit: None,
        };
        let (est, truth) = (
            file(vec![nan, q, q]),
            file(vec![q, nan, Quaternion::identity()]),
        );
        let [total, heading, inclination] = errors_deg(&est, &truth, &[(0, 0), (1, 1), (2, 2)]);
        for e in [&total, &heading, &inclination] {
            assert!(e[0].is_nan() && e[1].is_nan(), "{e:?}");
        }
        assert!((total[2] - 10.0).abs() < 1e-9 && (inclination[2] - 10.0).abs() < 1e-9);
    }
}
