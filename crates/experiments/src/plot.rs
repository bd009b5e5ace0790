//! PNG plots with an embedded font (DejaVu Sans via `ab_glyph`), so no system fonts are needed.
//!
//! Four shapes cover the thesis's figures: [`line_plot`] (learning curves, efficiency against
//! cycles, P-V diagrams as coloured segments), [`scatter_plot`], [`heatmap`] (success rates over
//! two parameters, value functions over a chart, layer images over an episode) and
//! [`action_strips`] (action sequences as runs of repeated actions, figures 6.11 and 6.13).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};

/// A named sequence of points, drawn as one line or one set of markers.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label; empty for none.
    pub name: String,
    /// `(x, y)` points in drawing order; a point with a NaN coordinate breaks the line there
    /// (for paths that wrap around a periodic domain).
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette ([`palette`]).
    pub color: usize,
}

impl Series {
    /// A series with colour `color`.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Series { name: name.into(), points, color }
    }
}

/// Axes and title of a plot.
#[derive(Debug, Clone)]
pub struct Axes {
    /// Caption above the plot.
    pub title: String,
    /// x-axis description, with units.
    pub x_label: String,
    /// y-axis description, with units.
    pub y_label: String,
    /// Fixed x range; computed from the data when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; computed from the data when `None`.
    pub y_range: Option<(f64, f64)>,
}

impl Axes {
    /// Axes with ranges taken from the data.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Axes { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), x_range: None, y_range: None }
    }

    /// Fixes the x range.
    #[must_use]
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range.
    #[must_use]
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A value grid drawn as coloured cells: `values[row][col]`, row 0 at the bottom (`y_range.0`).
#[derive(Debug, Clone)]
pub struct Grid {
    /// Cell values; NaN cells are drawn grey (e.g. land, or "not run").
    pub values: Vec<Vec<f64>>,
    /// x extent of the grid.
    pub x_range: (f64, f64),
    /// y extent of the grid.
    pub y_range: (f64, f64),
    /// Colour scale limits; from the data when `None`.
    pub value_range: Option<(f64, f64)>,
    /// Write each cell's value in the cell (for small tables such as success rates).
    pub annotate: bool,
}

/// The palette used by [`Series::color`]: a colour-blind-friendly set (Okabe-Ito), cycling.
#[must_use]
pub fn palette(index: usize) -> RGBColor {
    const COLORS: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(240, 228, 66),
        RGBColor(0, 0, 0),
    ];
    COLORS[index % COLORS.len()]
}

/// A perceptually ordered colour map (viridis, piecewise linear through 5 anchors), `t` in [0, 1].
#[must_use]
pub fn viridis(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in; registration cannot fail for a valid embedded TTF.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// A tick label: integers without a decimal point ("200", not "200.0"), no negative zero, other
/// values rounded to a few significant digits with trailing zeros dropped.
#[must_use]
pub fn tick_label(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    if (v - v.round()).abs() <= 1e-9 * a.max(1.0) && a < 1e15 {
        return format!("{}", v.round()).replace("-0", "0");
    }
    if a < 1e-3 {
        return format!("{v:.1e}");
    }
    let decimals = if a >= 100.0 { 1 } else if a >= 1.0 { 2 } else { 3 };
    let text = format!("{v:.decimals$}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0".into() } else { text.to_owned() }
}

pub(crate) fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot { path: path.to_path_buf(), message: e.to_string() }
}

/// The runs of finite points between NaN breaks.
fn segments(points: &[(f64, f64)]) -> impl Iterator<Item = &[(f64, f64)]> {
    points.split(|p| !(p.0.is_finite() && p.1.is_finite())).filter(|seg| !seg.is_empty())
}

pub(crate) fn data_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let pad = if lo.abs() > 1e-12 { lo.abs() * 0.05 } else { 0.5 };
        return (lo - pad, hi + pad);
    }
    let pad = (hi - lo) * 0.04;
    (lo - pad, hi + pad)
}

const SIZE: (u32, u32) = (900, 600);

/// Draws `series` as lines (`markers = false`) or markers (`markers = true`) into a PNG at `path`.
fn xy_plot(path: &Path, axes: &Axes, series: &[Series], markers: bool) -> Result<()> {
    register_font();
    let x_range = axes.x_range.unwrap_or_else(|| data_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0))));
    let y_range = axes.y_range.unwrap_or_else(|| data_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&axes.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let mut any_label = false;
    for s in series {
        let color = palette(s.color);
        let finite = s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        let drawn = if markers {
            chart.draw_series(finite.map(|p| Circle::new(*p, 3, color.filled()))).map_err(|e| plot_err(path, e))?
        } else {
            chart
                .draw_series(segments(&s.points).map(|seg| PathElement::new(seg.to_vec(), color.stroke_width(2))))
                .map_err(|e| plot_err(path, e))?
        };
        if !s.name.is_empty() {
            any_label = true;
            drawn.label(&s.name).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_err(path, e))?;
    }
    root.present().map_err(|e| plot_err(path, e))
}

/// A line plot of `series` written as a PNG to `path`.
pub fn line_plot(path: &Path, axes: &Axes, series: &[Series]) -> Result<()> {
    xy_plot(path, axes, series, false)
}

/// A scatter plot of `series` written as a PNG to `path`.
pub fn scatter_plot(path: &Path, axes: &Axes, series: &[Series]) -> Result<()> {
    xy_plot(path, axes, series, true)
}

/// A heatmap of `grid` with optional line `overlays` (trajectories, contours), written to `path`.
pub fn heatmap(path: &Path, axes: &Axes, grid: &Grid, overlays: &[Series]) -> Result<()> {
    heatmap_with_ticks(path, axes, grid, overlays, None, None)
}

/// [`heatmap`] with one labelled tick per cell on both axes, at the cells' centres, for grids
/// whose columns and rows are categories (parameter values of a sweep) rather than a continuum.
pub fn heatmap_per_cell(path: &Path, axes: &Axes, grid: &Grid, overlays: &[Series]) -> Result<()> {
    let n_rows = grid.values.len();
    let n_cols = grid.values.first().map_or(0, Vec::len);
    let centres = |(lo, hi): (f64, f64), n: usize| -> Vec<f64> { (0..n).map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64).collect() };
    heatmap_with_ticks(path, axes, grid, overlays, Some(centres(grid.x_range, n_cols)), Some(centres(grid.y_range, n_rows)))
}

/// About `n` round tick positions (steps of 1, 2 or 5 times a power of ten) inside `[lo, hi]`.
#[must_use]
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !lo.is_finite() || !hi.is_finite() || hi <= lo || n == 0 {
        return vec![lo];
    }
    let raw = (hi - lo) / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil();
    let last = (hi / step).floor();
    // The count is at most about n + 1, so it fits usize.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let count = (last - first).max(0.0) as usize + 1;
    (0..count).map(|i| (first + i as f64) * step).collect()
}

/// A linear f64 axis whose labelled ticks are given, labelled with [`tick_label`].
#[derive(Clone)]
struct TickedAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for TickedAxis {
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = if self.hi > self.lo { (value - self.lo) / (self.hi - self.lo) } else { 0.5 };
        // Pixel coordinates of a plot are small, so the rounded value fits i32.
        #[allow(clippy::cast_possible_truncation)]
        let px = (f64::from(limit.0) + t * f64::from(limit.1 - limit.0)).round() as i32;
        px
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold points get labels; light points (mesh lines) are not drawn on heatmaps.
        if hint.weight().allow_light_points() { Vec::new() } else { self.ticks.clone() }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for TickedAxis {
    fn format_ext(&self, value: &f64) -> String {
        tick_label(*value)
    }
}

fn heatmap_with_ticks(path: &Path, axes: &Axes, grid: &Grid, overlays: &[Series], x_ticks: Option<Vec<f64>>, y_ticks: Option<Vec<f64>>) -> Result<()> {
    register_font();
    let n_rows = grid.values.len();
    let n_cols = grid.values.first().map_or(0, Vec::len);
    if n_rows == 0 || n_cols == 0 || grid.values.iter().any(|r| r.len() != n_cols) {
        return Err(plot_err(path, "heatmap grid must be a non-empty rectangle"));
    }
    let (vmin, vmax) = grid.value_range.unwrap_or_else(|| {
        let (lo, hi) = data_range(grid.values.iter().flatten().copied());
        (lo, hi)
    });
    let root = BitMapBackend::new(path, (SIZE.0 + 150, SIZE.1)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (main, bar) = root.split_horizontally(SIZE.0);
    let (x0, x1) = grid.x_range;
    let (y0, y1) = grid.y_range;
    let x_ticks = x_ticks.unwrap_or_else(|| nice_ticks(x0, x1, 8));
    let y_ticks = y_ticks.unwrap_or_else(|| nice_ticks(y0, y1, 8));
    let mut chart = ChartBuilder::on(&main)
        .caption(&axes.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(TickedAxis { lo: x0, hi: x1, ticks: x_ticks }, TickedAxis { lo: y0, hi: y1, ticks: y_ticks })
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let dx = (x1 - x0) / n_cols as f64;
    let dy = (y1 - y0) / n_rows as f64;
    let scale = |v: f64| if vmax > vmin { (v - vmin) / (vmax - vmin) } else { 0.5 };
    chart
        .draw_series(grid.values.iter().enumerate().flat_map(|(r, row)| {
            row.iter().enumerate().map(move |(c, v)| {
                let color = if v.is_finite() { viridis(scale(*v)) } else { RGBColor(170, 170, 170) };
                let (cx, cy) = (x0 + c as f64 * dx, y0 + r as f64 * dy);
                Rectangle::new([(cx, cy), (cx + dx, cy + dy)], color.filled())
            })
        }))
        .map_err(|e| plot_err(path, e))?;
    if grid.annotate {
        chart
            .draw_series(grid.values.iter().enumerate().flat_map(|(r, row)| {
                row.iter().enumerate().map(move |(c, v)| {
                    let (cx, cy) = (x0 + (c as f64 + 0.35) * dx, y0 + (r as f64 + 0.45) * dy);
                    let txt = if v.is_finite() { format!("{v:.2}") } else { "-".into() };
                    let color = if scale(*v) > 0.6 { BLACK } else { WHITE };
                    Text::new(txt, (cx, cy), ("sans-serif", 14).into_font().color(&color))
                })
            }))
            .map_err(|e| plot_err(path, e))?;
    }
    for s in overlays {
        let color = palette(s.color);
        chart
            .draw_series(segments(&s.points).map(|seg| PathElement::new(seg.to_vec(), color.stroke_width(2))))
            .map_err(|e| plot_err(path, e))?;
    }
    // Colour bar.
    // The bar's labels go on its right, in an area wide enough for them, so none is cut at the
    // image's edge.
    let mut cbar = ChartBuilder::on(&bar)
        .margin_top(55)
        .margin_bottom(60)
        .margin_left(10)
        .margin_right(10)
        .right_y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, vmin..vmax.max(vmin + 1e-12))
        .map_err(|e| plot_err(path, e))?;
    cbar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let steps = 100;
    cbar.draw_series((0..steps).map(|i| {
        let a = vmin + (vmax - vmin) * i as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], viridis(i as f64 / (steps - 1) as f64).filled())
    }))
    .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))
}

/// A run of one repeated action in an [`ActionStrip`].
#[derive(Debug, Clone, PartialEq)]
pub struct ActionRun {
    /// What the action does ("pour B1→EV").
    pub event: String,
    /// Its amount ("0.6 L"); empty for none.
    pub amount: String,
    /// How many times in a row it was taken.
    pub count: usize,
    /// Colour index into the palette ([`palette`]).
    pub color: usize,
}

/// One policy's action sequence, as runs of repeated actions.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionStrip {
    /// Row label (the policy and its return).
    pub name: String,
    /// The runs in order.
    pub runs: Vec<ActionRun>,
}

impl ActionStrip {
    /// The runs of `actions`, labelled by `label` (event, amount); actions of the same event share
    /// a colour: an event's index in `colors`, which collects events in order of first appearance
    /// (share it between strips to colour them alike).
    pub fn from_actions(name: impl Into<String>, actions: &[usize], label: impl Fn(usize) -> (String, String), colors: &mut Vec<String>) -> ActionStrip {
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for &a in actions {
            match runs.last_mut() {
                Some((last, count)) if *last == a => *count += 1,
                _ => runs.push((a, 1)),
            }
        }
        let runs = runs
            .into_iter()
            .map(|(a, count)| {
                let (event, amount) = label(a);
                let color = colors.iter().position(|e| *e == event).unwrap_or_else(|| {
                    colors.push(event.clone());
                    colors.len() - 1
                });
                ActionRun { event, amount, count, color }
            })
            .collect();
        ActionStrip { name: name.into(), runs }
    }
}

/// Action sequences drawn as strips of boxes, one per run of a repeated action, with the
/// action's event and amount in the box and the repeat count beneath it (the form of thesis
/// figures 6.11 and 6.13, with text in place of icons); long sequences wrap onto more lines.
pub fn action_strips(path: &Path, title: &str, strips: &[ActionStrip]) -> Result<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    register_font();
    const WIDTH: i32 = 1200;
    const LABEL_W: i32 = 230;
    const PER_LINE: usize = 9;
    const BOX_W: i32 = 104;
    const GAP: i32 = 8;
    const BOX_H: i32 = 56;
    const LINE_H: i32 = 96;
    const TOP: i32 = 60;
    if strips.is_empty() {
        return Err(plot_err(path, "no action sequence to draw"));
    }
    let lines: Vec<usize> = strips.iter().map(|s| s.runs.len().div_ceil(PER_LINE).max(1)).collect();
    let height = TOP + LINE_H * lines.iter().sum::<usize>() as i32 + 20;
    let root = BitMapBackend::new(path, (WIDTH as u32, height as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let centred = |size: u32| TextStyle::from(("sans-serif", size).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(title.to_owned(), (WIDTH / 2, TOP / 2), centred(22))).map_err(|e| plot_err(path, e))?;
    let mut y = TOP;
    for (strip, &n_lines) in strips.iter().zip(&lines) {
        let left = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(strip.name.clone(), (12, y + BOX_H / 2), left)).map_err(|e| plot_err(path, e))?;
        for (i, run) in strip.runs.iter().enumerate() {
            let (line, col) = ((i / PER_LINE) as i32, (i % PER_LINE) as i32);
            let x0 = LABEL_W + col * (BOX_W + GAP);
            let y0 = y + line * LINE_H;
            let color = palette(run.color);
            root.draw(&Rectangle::new([(x0, y0), (x0 + BOX_W, y0 + BOX_H)], color.mix(0.25).filled())).map_err(|e| plot_err(path, e))?;
            root.draw(&Rectangle::new([(x0, y0), (x0 + BOX_W, y0 + BOX_H)], color.stroke_width(2))).map_err(|e| plot_err(path, e))?;
            let cx = x0 + BOX_W / 2;
            let first = if run.amount.is_empty() { y0 + BOX_H / 2 } else { y0 + BOX_H / 3 };
            root.draw(&Text::new(run.event.clone(), (cx, first), centred(13))).map_err(|e| plot_err(path, e))?;
            if !run.amount.is_empty() {
                root.draw(&Text::new(run.amount.clone(), (cx, y0 + 2 * BOX_H / 3), centred(13))).map_err(|e| plot_err(path, e))?;
            }
            root.draw(&Text::new(format!("×{}", run.count), (cx, y0 + BOX_H + 14), centred(14))).map_err(|e| plot_err(path, e))?;
        }
        y += LINE_H * n_lines as i32;
    }
    root.present().map_err(|e| plot_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_are_written_as_png() {
        let dir = std::env::temp_dir().join(format!("gomdp-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let line = dir.join("line.png");
        let s = Series::new("sin", (0..50).map(|i| (i as f64 / 10.0, (i as f64 / 10.0).sin())).collect(), 0);
        line_plot(&line, &Axes::new("t", "x (m)", "y (m)"), std::slice::from_ref(&s)).unwrap();
        let heat = dir.join("heat.png");
        let grid = Grid {
            values: vec![vec![0.0, 0.5], vec![f64::NAN, 1.0]],
            x_range: (0.0, 2.0),
            y_range: (0.0, 2.0),
            value_range: None,
            annotate: true,
        };
        heatmap(&heat, &Axes::new("h", "x", "y"), &grid, &[s]).unwrap();
        for p in [line, heat] {
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", p.display());
            assert!(bytes.len() > 2000);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn action_strips_are_runs_of_repeated_actions() {
        let mut colors = Vec::new();
        let label = |a: usize| (if a < 5 { "drain" } else { "pour" }.to_owned(), format!("{a}"));
        let strip = ActionStrip::from_actions("level 2", &[25, 9, 9, 2, 4, 4, 4, 40], label, &mut colors);
        let runs: Vec<(String, usize, usize)> = strip.runs.iter().map(|r| (r.amount.clone(), r.count, r.color)).collect();
        assert_eq!(runs, vec![("25".into(), 1, 0), ("9".into(), 2, 0), ("2".into(), 1, 1), ("4".into(), 3, 1), ("40".into(), 1, 0)]);
        assert_eq!(colors, vec!["pour".to_owned(), "drain".to_owned()]);
        let dir = std::env::temp_dir().join(format!("gomdp-strip-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("strip.png");
        // Twenty distinct runs wrap onto three lines.
        let long = ActionStrip::from_actions("random", &(0..20).collect::<Vec<_>>(), label, &mut colors);
        action_strips(&path, "actions", &[strip, long]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        // Height: title, one line for the first strip, three for the second.
        let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        assert_eq!(height, 60 + 96 * 4 + 20);
        assert!(action_strips(&path, "none", &[]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn nan_points_break_lines() {
        let pts = [(0.0, 0.0), (1.0, 1.0), (f64::NAN, f64::NAN), (2.0, 2.0), (f64::NAN, 0.0)];
        let segs: Vec<_> = segments(&pts).collect();
        assert_eq!(segs, vec![&pts[0..2], &pts[3..4]]);
    }

    #[test]
    fn nice_ticks_are_round_and_inside_the_range() {
        assert_eq!(nice_ticks(0.0, 1.0, 5), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(nice_ticks(-0.1, 0.7, 4), vec![-0.0, 0.2, 0.4, 0.6000000000000001]);
        let t = nice_ticks(3.0, 997.0, 8);
        assert_eq!(t.iter().map(|v| tick_label(*v)).collect::<Vec<_>>(), vec!["200", "400", "600", "800"]);
    }

    #[test]
    fn tick_labels_drop_needless_decimals_and_negative_zero() {
        assert_eq!(tick_label(200.0), "200");
        assert_eq!(tick_label(-0.0), "0");
        assert_eq!(tick_label(-1e-15), "0");
        assert_eq!(tick_label(-3.0), "-3");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(-0.0004), "-4.0e-4");
        assert_eq!(tick_label(1234.56), "1234.6");
        assert_eq!(tick_label(2.5e-7), "2.5e-7");
        assert_eq!(tick_label(-0.0001 * 0.1), "-1.0e-5");
    }

    #[test]
    fn viridis_runs_dark_to_bright() {
        let dark = viridis(0.0);
        let bright = viridis(1.0);
        assert_eq!((dark.0, dark.1, dark.2), (68, 1, 84));
        assert_eq!((bright.0, bright.1, bright.2), (253, 231, 37));
    }
}
