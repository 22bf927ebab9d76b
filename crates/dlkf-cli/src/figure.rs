//! The shared plotting module: every figure the `dlkf` command writes goes through here.
//!
//! A [`Figure`] is a title and one or more [`Panel`]s stacked vertically; a panel has an x and a
//! y [`Axis`] (label with unit, linear or log10 scale, automatic or fixed range), and a list of
//! [`Series`]: lines (solid or dashed), points, and shaded confidence bands. [`Figure::save`]
//! writes PNG or SVG, chosen from the file extension, to a temporary file in the destination
//! directory and renames it into place, so a failed run never leaves a partial image.
//!
//! Text is drawn with the bundled DejaVu Sans font (`assets/`, Bitstream Vera licence), so figures
//! render identically on a machine without any system fonts.
//!
//! ```ignore
//! use crate::figure::{Axis, Figure, Panel, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
//! let roll: Vec<f64> = t.iter().map(|t| t.sin()).collect();
//! Figure::new("Roll")
//!     .panel(
//!         Panel::new(Axis::new("time (s)"), Axis::new("roll (°)"))
//!             .series(Series::line("estimate", &t, &roll)),
//!     )
//!     .save("roll.png".as_ref())?;
//! ```
//!
//! Non-finite values (and, on a log axis, values ≤ 0) are not drawn: a line is broken there.

// Not every helper is used by every subcommand yet; the API is shared across the CLI.
#![allow(dead_code)]

use anyhow::{anyhow, bail};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The font family name under which the bundled font is registered.
const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Default figure width, pixels (SVG: user units).
const DEFAULT_WIDTH: u32 = 1200;
/// Default height of one panel, pixels.
const DEFAULT_PANEL_HEIGHT: u32 = 380;
/// Extra height for the figure title, pixels.
const TITLE_HEIGHT: u32 = 50;

/// An RGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Colour(pub u8, pub u8, pub u8);

impl Colour {
    /// Black, for references and ground truth.
    pub const BLACK: Colour = Colour(0, 0, 0);
    /// Grey, for secondary references.
    pub const GREY: Colour = Colour(127, 127, 127);

    /// The `i`-th colour of the default ten-colour palette (cycling).
    pub fn palette(i: usize) -> Colour {
        const P: [Colour; 10] = [
            Colour(31, 119, 180),
            Colour(255, 127, 14),
            Colour(44, 160, 44),
            Colour(214, 39, 40),
            Colour(148, 103, 189),
            Colour(140, 86, 75),
            Colour(227, 119, 194),
            Colour(127, 127, 127),
            Colour(188, 189, 34),
            Colour(23, 190, 207),
        ];
        P[i % P.len()]
    }

    fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Linear or base-10 logarithmic axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear axis (default).
    #[default]
    Linear,
    /// Base-10 logarithmic axis; values ≤ 0 are not drawn.
    Log10,
}

/// One axis of a panel: a label (include the unit, e.g. `"time (s)"`), a scale and an optional
/// fixed range.
#[derive(Clone, Debug)]
pub struct Axis {
    label: String,
    scale: Scale,
    range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with automatic range.
    pub fn new(label: &str) -> Self {
        Self {
            label: printable(label),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// Makes the axis base-10 logarithmic.
    pub fn log10(mut self) -> Self {
        self.scale = Scale::Log10;
        self
    }

    /// Fixes the range to `[lo, hi]` instead of fitting the data.
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// Accepts a value for drawing on this axis: on a linear one finite and within ±1e300, on a
    /// log one within 1e±100 (`plotters`' tick search does not end on an axis of infinite width,
    /// nor on a log axis of 300 decades). Others are left out like NaN (a gap in a line).
    fn accepts(&self, v: f64) -> bool {
        match self.scale {
            Scale::Linear => v.abs() <= 1e300,
            Scale::Log10 => (1e-100..=1e100).contains(&v),
        }
    }

    /// The axis range: the fixed one, or the data extent with a margin.
    fn resolve(&self, values: impl Iterator<Item = f64>) -> (f64, f64) {
        if let Some(r) = self.range {
            return r;
        }
        let (lo, hi) = values
            .filter(|&v| self.accepts(v))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        match self.scale {
            Scale::Linear => pad_linear(lo, hi),
            Scale::Log10 => pad_log(lo, hi),
        }
    }
}

/// `text` without control characters, which an SVG (XML) file may not hold.
fn printable(text: &str) -> String {
    text.chars().filter(|c| !c.is_control()).collect()
}

fn pad_linear(lo: f64, hi: f64) -> (f64, f64) {
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        let d = (lo.abs() * 0.1).max(0.5);
        return (lo - d, hi + d);
    }
    let m = 0.05 * (hi - lo);
    (lo - m, hi + m)
}

fn pad_log(lo: f64, hi: f64) -> (f64, f64) {
    if lo > hi {
        return (1.0, 10.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let m = if b - a < 1e-9 { 0.5 } else { 0.05 * (b - a) };
    // within the decades `Axis::accepts` draws
    (
        10f64.powf((a - m).max(-100.0)),
        10f64.powf((b + m).min(100.0)),
    )
}

/// How a series is drawn.
#[derive(Clone, Debug)]
enum Kind {
    Line { y: Vec<f64>, dashed: bool },
    Points { y: Vec<f64> },
    Band { lower: Vec<f64>, upper: Vec<f64> },
}

/// One data series of a panel. An empty name keeps it out of the legend.
#[derive(Clone, Debug)]
pub struct Series {
    name: String,
    x: Vec<f64>,
    kind: Kind,
    colour: Option<Colour>,
    width: u32,
}

impl Series {
    fn new(name: &str, x: &[f64], kind: Kind) -> Self {
        Self {
            name: printable(name),
            x: x.to_vec(),
            kind,
            colour: None,
            width: 1,
        }
    }

    /// A solid line through `(x[i], y[i])` (the shorter length wins).
    pub fn line(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(
            name,
            x,
            Kind::Line {
                y: y.to_vec(),
                dashed: false,
            },
        )
    }

    /// A dashed line, e.g. for a theoretical or reference curve.
    pub fn dashed(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(
            name,
            x,
            Kind::Line {
                y: y.to_vec(),
                dashed: true,
            },
        )
    }

    /// Unconnected markers.
    pub fn points(name: &str, x: &[f64], y: &[f64]) -> Self {
        Self::new(name, x, Kind::Points { y: y.to_vec() })
    }

    /// A shaded band between `lower[i]` and `upper[i]` (e.g. a confidence interval).
    pub fn band(name: &str, x: &[f64], lower: &[f64], upper: &[f64]) -> Self {
        Self::new(
            name,
            x,
            Kind::Band {
                lower: lower.to_vec(),
                upper: upper.to_vec(),
            },
        )
    }

    /// Sets the colour (default: the panel's next palette colour).
    pub fn colour(mut self, c: Colour) -> Self {
        self.colour = Some(c);
        self
    }

    /// Sets the line width, pixels (default 1; markers have radius width + 1). Widths above 1
    /// on dense, steep lines can make PNG output draw stray spikes (plotters issue #549);
    /// SVG is not affected.
    pub fn width(mut self, px: u32) -> Self {
        self.width = px.max(1);
        self
    }

    /// All y values of this series (for the automatic range).
    fn y_values(&self) -> impl Iterator<Item = f64> + '_ {
        let (a, b): (&[f64], &[f64]) = match &self.kind {
            Kind::Line { y, .. } | Kind::Points { y } => (y, &[]),
            Kind::Band { lower, upper } => (lower, upper),
        };
        a.iter().chain(b.iter()).copied()
    }
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper right corner (default).
    #[default]
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
    /// No legend.
    Hidden,
}

/// One plot area with its axes and series.
#[derive(Clone, Debug)]
pub struct Panel {
    title: Option<String>,
    x: Axis,
    y: Axis,
    series: Vec<Series>,
    legend: Legend,
}

impl Panel {
    /// An empty panel with the given axes.
    pub fn new(x: Axis, y: Axis) -> Self {
        Self {
            title: None,
            x,
            y,
            series: Vec::new(),
            legend: Legend::default(),
        }
    }

    /// Sets a caption above the panel.
    pub fn title(mut self, title: &str) -> Self {
        self.title = Some(printable(title));
        self
    }

    /// Adds a series (drawn in the order added).
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Moves or hides the legend.
    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = l;
        self
    }
}

/// The image format of a figure file, from its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureFormat {
    /// `.png`: a bitmap.
    Png,
    /// `.svg`: vector graphics.
    Svg,
}

impl FigureFormat {
    /// The format of `path` from its extension (case-insensitive), or an error naming the
    /// path: commands call it before any work, so a wrong name fails at once.
    pub fn of(path: &Path) -> anyhow::Result<Self> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => bail!(
                "{}: unsupported figure format, expected a .png or .svg file name",
                path.display()
            ),
        }
    }
}

/// A figure: a title and panels stacked top to bottom.
#[derive(Clone, Debug)]
pub struct Figure {
    title: String,
    panels: Vec<Panel>,
    width: u32,
    panel_height: u32,
}

impl Figure {
    /// An empty figure with a title.
    pub fn new(title: &str) -> Self {
        Self {
            title: printable(title),
            panels: Vec::new(),
            width: DEFAULT_WIDTH,
            panel_height: DEFAULT_PANEL_HEIGHT,
        }
    }

    /// Adds a panel below the previous ones.
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// Sets the width and the height of each panel, pixels (defaults 1200 × 380).
    pub fn size(mut self, width: u32, panel_height: u32) -> Self {
        self.width = width.max(200);
        self.panel_height = panel_height.max(120);
        self
    }

    /// Writes the figure as PNG or SVG according to the extension of `path` (case-insensitive),
    /// via a temporary file in the same directory renamed on success.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        Ok(self.render(path)?.persist()?)
    }

    /// The figure drawn into a temporary file for `path` (see [`Figure::save`]), to be persisted
    /// by the caller once every output of the command is ready.
    pub fn render(&self, path: &Path) -> anyhow::Result<dlkf_io::TempPath> {
        let format = FigureFormat::of(path)?;
        if self.panels.is_empty() {
            bail!("{}: figure has no panels", path.display());
        }
        register_font()?;
        let temp = dlkf_io::TempPath::new(path)?;
        let size = (
            self.width,
            TITLE_HEIGHT + self.panel_height * self.panels.len() as u32,
        );
        match format {
            FigureFormat::Png => {
                let root = BitMapBackend::new(temp.path(), size).into_drawing_area();
                self.draw(&root)?;
            }
            FigureFormat::Svg => {
                let root = SVGBackend::new(temp.path(), size).into_drawing_area();
                self.draw(&root)?;
            }
        }
        Ok(temp)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        root.fill(&WHITE).map_err(plot_err)?;
        let body = root
            .titled(&self.title, (FONT, 28).into_font())
            .map_err(plot_err)?;
        let areas = body.split_evenly((self.panels.len(), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(plot_err)?;
        Ok(())
    }
}

fn plot_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// Registers the bundled font once per process.
fn register_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the bundled font could not be loaded"))
    }
}

/// Draws one panel, dispatching on the axis scales.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> anyhow::Result<()> {
    let (x0, x1) = panel
        .x
        .resolve(panel.series.iter().flat_map(|s| s.x.iter().copied()));
    let (y0, y1) = panel
        .y
        .resolve(panel.series.iter().flat_map(|s| s.y_values()));
    match (panel.x.scale, panel.y.scale) {
        (Scale::Linear, Scale::Linear) => draw_chart(area, panel, x0..x1, y0..y1),
        (Scale::Linear, Scale::Log10) => draw_chart(area, panel, x0..x1, (y0..y1).log_scale()),
        (Scale::Log10, Scale::Linear) => draw_chart(area, panel, (x0..x1).log_scale(), y0..y1),
        (Scale::Log10, Scale::Log10) => {
            draw_chart(area, panel, (x0..x1).log_scale(), (y0..y1).log_scale())
        }
    }
}

/// A compact tick label: up to four significant digits, scientific (`1.2e300`) for very small
/// or large values, so that neighbouring ticks stay distinct. Magnitudes below 1e-15 are rounding
/// residue of a linear axis' zero tick (e.g. −6e-17) and are shown as 0; log axes in dlkf never
/// go that low.
fn tick(v: f64) -> String {
    let a = v.abs();
    let trimmed = |s: &str| s.trim_end_matches('0').trim_end_matches('.').to_string();
    if a < 1e-15 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((mantissa, exponent)) => format!("{}e{exponent}", trimmed(mantissa)),
            None => s, // inf, NaN
        }
    } else {
        trimmed(&format!("{v:.4}"))
    }
}

fn draw_chart<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: X,
    y: Y,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80);
    if let Some(t) = &panel.title {
        builder.caption(t, (FONT, 20));
    }
    let mut chart = builder.build_cartesian_2d(x, y).map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .max_light_lines(4)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(plot_err)?;
    let mut labelled = false;
    for (i, s) in panel.series.iter().enumerate() {
        let colour = s.colour.unwrap_or_else(|| Colour::palette(i)).rgb();
        labelled |= draw_series(&mut chart, panel, s, colour)? && !s.name.is_empty();
    }
    if labelled {
        draw_legend(&mut chart, panel.legend)?;
    }
    Ok(())
}

type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

/// Runs of consecutive indices whose points are drawable on both axes.
fn runs(panel: &Panel, x: &[f64], ys: &[&[f64]]) -> Vec<std::ops::Range<usize>> {
    let n = ys.iter().fold(x.len(), |n, y| n.min(y.len()));
    let ok = |i: usize| panel.x.accepts(x[i]) && ys.iter().all(|y| panel.y.accepts(y[i]));
    let mut out = Vec::new();
    let mut start = None;
    for i in 0..n {
        match (ok(i), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(s..n);
    }
    out
}

/// Draws one series; returns whether anything was drawn (and labelled for the legend).
fn draw_series<DB, X, Y>(
    chart: &mut Chart<'_, DB, X, Y>,
    panel: &Panel,
    s: &Series,
    colour: RGBColor,
) -> anyhow::Result<bool>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let w = s.width;
    let mut drawn = false;
    match &s.kind {
        Kind::Line { y, dashed } => {
            let style = colour.stroke_width(w);
            for r in runs(panel, &s.x, &[y]) {
                let pts: Vec<(f64, f64)> = r.map(|i| (s.x[i], y[i])).collect();
                let ann = if *dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))
                } else {
                    chart.draw_series(LineSeries::new(pts, style))
                }
                .map_err(plot_err)?;
                if !drawn && !s.name.is_empty() {
                    ann.label(s.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                }
                drawn = true;
            }
        }
        Kind::Points { y } => {
            let style = colour.filled();
            for r in runs(panel, &s.x, &[y]) {
                let pts = r.map(|i| Circle::new((s.x[i], y[i]), w + 1, style));
                let ann = chart.draw_series(pts).map_err(plot_err)?;
                if !drawn && !s.name.is_empty() {
                    ann.label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), w + 1, style));
                }
                drawn = true;
            }
        }
        Kind::Band { lower, upper } => {
            let style = colour.mix(0.25).filled();
            for r in runs(panel, &s.x, &[lower, upper]) {
                let mut pts: Vec<(f64, f64)> = r.clone().map(|i| (s.x[i], lower[i])).collect();
                pts.extend(r.rev().map(|i| (s.x[i], upper[i])));
                let ann = chart
                    .draw_series(std::iter::once(Polygon::new(pts, style)))
                    .map_err(plot_err)?;
                if !drawn && !s.name.is_empty() {
                    ann.label(s.name.as_str())
                        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], style));
                }
                drawn = true;
            }
        }
    }
    Ok(drawn)
}

fn draw_legend<'a, DB, X, Y>(chart: &mut Chart<'a, DB, X, Y>, legend: Legend) -> anyhow::Result<()>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let pos = match legend {
        Legend::UpperRight => SeriesLabelPosition::UpperRight,
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        Legend::Hidden => return Ok(()),
    };
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Figure {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let a: Vec<f64> = t.iter().map(|t| 30.0 * t.sin()).collect();
        let mut b = a.clone();
        b[50] = f64::NAN;
        let lo: Vec<f64> = a.iter().map(|v| v - 3.0).collect();
        let hi: Vec<f64> = a.iter().map(|v| v + 3.0).collect();
        let tau: Vec<f64> = (0..20).map(|i| 10f64.powf(i as f64 * 0.2 - 2.0)).collect();
        let ad: Vec<f64> = tau.iter().map(|t| 0.01 / t.sqrt()).collect();
        Figure::new("Test figure: roll (°) and Allan deviation")
            .panel(
                Panel::new(Axis::new("time (s)"), Axis::new("roll (°)"))
                    .title("linear")
                    .series(Series::band("±3° band", &t, &lo, &hi))
                    .series(Series::line("reference", &t, &a).colour(Colour::BLACK))
                    .series(Series::dashed("estimate (gap at NaN)", &t, &b)),
            )
            .panel(
                Panel::new(Axis::new("τ (s)").log10(), Axis::new("σ (rad/s)").log10())
                    .series(Series::points("Allan deviation", &tau, &ad))
                    .legend(Legend::LowerLeft),
            )
    }

    #[test]
    fn png_and_svg_are_written_atomically() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["f.png", "f.SVG"] {
            let p = dir.path().join(name);
            sample().save(&p).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            if name.ends_with("png") {
                assert_eq!(&bytes[..4], b"\x89PNG");
            } else {
                assert!(String::from_utf8_lossy(&bytes).contains("<svg"));
            }
        }
        let n = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(n, 2, "no temporary files may remain");
    }

    #[test]
    fn unsupported_extension_and_empty_figure_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        assert!(sample().save(&dir.path().join("f.jpg")).is_err());
        assert_eq!(
            FigureFormat::of(Path::new("a.SVG")).unwrap(),
            FigureFormat::Svg
        );
        assert!(FigureFormat::of(Path::new("png")).is_err());
        assert!(Figure::new("x").save(&dir.path().join("f.png")).is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn huge_values_and_control_characters_still_make_a_figure() {
        // an axis of width 1.7e308, or of 1e±300 on a log scale, made plotters loop for ever
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("huge.svg");
        let x = [0.0, 1.7e308, -1e308, 1.0];
        Figure::new("title with \u{1} a control character")
            .panel(
                Panel::new(Axis::new("t\u{7} (s)"), Axis::new("y"))
                    .title("\u{0}")
                    .series(Series::line("a\u{1b}", &x, &[1.0, 2.0, 3.0, 4.0]))
                    .series(Series::line("b", &[1.0, 2.0], &[1e308, -1e308]))
                    .series(Series::line("c", &[1.0, 2.0], &[1e300, -1e300])),
            )
            .panel(
                Panel::new(Axis::new("x").log10(), Axis::new("y").log10())
                    .series(Series::points("p", &[1e-100, 1e100], &[1e-100, 1e100]))
                    .series(Series::points("q", &[1e-300, 1e300], &[1e-300, 1e300])),
            )
            .save(&p)
            .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("<svg"));
        assert!(!svg.chars().any(|c| c.is_control() && !"\t\n\r".contains(c)));
    }

    #[test]
    fn panel_without_drawable_data_still_renders() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("empty.png");
        Figure::new("empty")
            .panel(
                Panel::new(Axis::new("x"), Axis::new("y").log10()).series(Series::line(
                    "neg",
                    &[1.0, 2.0],
                    &[-1.0, f64::NAN],
                )),
            )
            .save(&p)
            .unwrap();
        assert!(p.exists());
    }

    #[test]
    fn ranges_pad_and_handle_degenerate_data() {
        assert_eq!(pad_linear(f64::INFINITY, f64::NEG_INFINITY), (0.0, 1.0));
        let (a, b) = pad_linear(2.0, 2.0);
        assert!(a < 2.0 && b > 2.0);
        let (a, b) = pad_linear(0.0, 10.0);
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
        let (a, b) = pad_log(1e-3, 1e1);
        assert!(a < 1e-3 && a > 5e-4 && b > 10.0 && b < 20.0);
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-6e-17), "0");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(1e-4), "1e-4");
        // neighbouring ticks of an axis far from 1 stay distinct
        assert_eq!(tick(1.2e300), "1.2e300");
        assert_eq!(tick(1.2e300 + 2e299), "1.4e300");
        assert_eq!(tick(-2.5e-5), "-2.5e-5");
        assert_eq!(tick(123_456.0), "1.235e5");
        assert_eq!(tick(f64::INFINITY), "inf");
    }
}
