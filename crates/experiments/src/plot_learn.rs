//! Plots of learning experiments: learning curves with the spread over runs shaded
//! ([`band_plot`], thesis figures 4.3 b, 6.6, 6.8, 6.10, 6.12), radar charts of returns relative
//! to a reference per target ([`radar_chart`], figures 6.5 and 6.7) and small multiples of line
//! plots ([`panel_lines`], the average action per step of figure 6.9).
//!
//! Every legend sits in its own strip beside the data, so no curve is hidden behind it.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::Result;
use crate::plot::{Axes, Series, data_range, palette, plot_err, register_font};

/// One learning curve: a mean line and a shaded band `[lo, hi]` at each x.
#[derive(Debug, Clone)]
pub struct Band {
    /// Legend label.
    pub name: String,
    /// x values (e.g. environment steps), increasing.
    pub x: Vec<f64>,
    /// The line (e.g. the mean over runs).
    pub mean: Vec<f64>,
    /// Lower edge of the band (e.g. mean - std, or the minimum).
    pub lo: Vec<f64>,
    /// Upper edge of the band.
    pub hi: Vec<f64>,
    /// Colour index into the palette.
    pub color: usize,
}

/// One polygon of a radar chart: a value per axis.
#[derive(Debug, Clone)]
pub struct RadarSeries {
    /// Legend label.
    pub name: String,
    /// One value per axis, in axis order; NaN draws at the centre and is marked "not run" by the caller.
    pub values: Vec<f64>,
    /// Colour index into the palette.
    pub color: usize,
}

const LEGEND_W: u32 = 260;

/// Draws a legend of `(name, colour)` entries into `area`, top-aligned.
fn draw_legend(area: &DrawingArea<BitMapBackend<'_>, Shift>, path: &Path, entries: &[(String, usize)]) -> Result<()> {
    let left = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (name, color)) in entries.iter().enumerate() {
        let y = 70 + 26 * i as i32;
        let c = palette(*color);
        area.draw(&PathElement::new(vec![(10, y), (40, y)], c.stroke_width(3))).map_err(|e| plot_err(path, e))?;
        area.draw(&Text::new(name.clone(), (48, y), left.clone())).map_err(|e| plot_err(path, e))?;
    }
    Ok(())
}

/// Learning curves with shaded bands, written as a PNG to `path`; the legend sits to the right
/// of the axes.
pub fn band_plot(path: &Path, axes: &Axes, bands: &[Band], extra: &[Series]) -> Result<()> {
    register_font();
    for b in bands {
        if b.mean.len() != b.x.len() || b.lo.len() != b.x.len() || b.hi.len() != b.x.len() {
            return Err(plot_err(path, format!("band `{}` has mismatched lengths", b.name)));
        }
    }
    let xs = bands.iter().flat_map(|b| b.x.iter().copied()).chain(extra.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let ys = bands
        .iter()
        .flat_map(|b| b.lo.iter().chain(&b.hi).copied())
        .chain(extra.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let x_range = axes.x_range.unwrap_or_else(|| data_range(xs));
    let y_range = axes.y_range.unwrap_or_else(|| data_range(ys));
    let root = BitMapBackend::new(path, (900 + LEGEND_W, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (main, legend) = root.split_horizontally(900);
    let mut chart = ChartBuilder::on(&main)
        .caption(&axes.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_label_formatter(&|x| format_tick(*x))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for b in bands {
        let color = palette(b.color);
        let finite = |i: &usize| b.x[*i].is_finite() && b.lo[*i].is_finite() && b.hi[*i].is_finite();
        let idx: Vec<usize> = (0..b.x.len()).filter(finite).collect();
        if idx.len() >= 2 {
            let mut poly: Vec<(f64, f64)> = idx.iter().map(|&i| (b.x[i], b.hi[i])).collect();
            poly.extend(idx.iter().rev().map(|&i| (b.x[i], b.lo[i])));
            chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(0.18).filled()))).map_err(|e| plot_err(path, e))?;
        }
        let line: Vec<(f64, f64)> = (0..b.x.len()).filter(|&i| b.x[i].is_finite() && b.mean[i].is_finite()).map(|i| (b.x[i], b.mean[i])).collect();
        if line.len() == 1 {
            chart.draw_series(std::iter::once(Circle::new(line[0], 4, color.filled()))).map_err(|e| plot_err(path, e))?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(line, color.stroke_width(2)))).map_err(|e| plot_err(path, e))?;
        }
    }
    for s in extra {
        let color = palette(s.color);
        if let [p] = s.points[..] {
            chart.draw_series(std::iter::once(Circle::new(p, 4, color.filled()))).map_err(|e| plot_err(path, e))?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(s.points.clone(), color.stroke_width(2)))).map_err(|e| plot_err(path, e))?;
        }
    }
    let entries: Vec<(String, usize)> =
        bands.iter().map(|b| (b.name.clone(), b.color)).chain(extra.iter().filter(|s| !s.name.is_empty()).map(|s| (s.name.clone(), s.color))).collect();
    draw_legend(&legend, path, &entries)?;
    root.present().map_err(|e| plot_err(path, e))
}

/// Tick labels for step counts: 250000 as "250k", 2000000 as "2M".
fn format_tick(x: f64) -> String {
    let a = x.abs();
    if a >= 1e6 {
        format!("{}M", trim(x / 1e6))
    } else if a >= 1e3 {
        format!("{}k", trim(x / 1e3))
    } else {
        trim(x)
    }
}

fn trim(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// The point of a radar chart at `value` (0 at the centre, `max` on the outer ring) on axis `k`
/// of `n`, axis 0 pointing up and the others clockwise.
#[must_use]
pub fn radar_point(center: (f64, f64), radius: f64, max: f64, k: usize, n: usize, value: f64) -> (f64, f64) {
    let angle = std::f64::consts::FRAC_PI_2 - std::f64::consts::TAU * k as f64 / n as f64;
    let r = if value.is_finite() { radius * value.clamp(0.0, max) / max } else { 0.0 };
    (center.0 + r * angle.cos(), center.1 - r * angle.sin())
}

/// A radar chart: one axis per label, each series a closed polygon; values are clipped into
/// [0, `max`] (thesis figures 6.5 and 6.7 clip relative returns below at 0). Rings are drawn at
/// quarters of `max` and the ring at 1 (the reference) is drawn bold.
pub fn radar_chart(path: &Path, title: &str, labels: &[String], series: &[RadarSeries], max: f64) -> Result<()> {
    register_font();
    let n = labels.len();
    if n < 3 {
        return Err(plot_err(path, format!("a radar chart needs at least 3 axes, got {n}")));
    }
    if let Some(s) = series.iter().find(|s| s.values.len() != n) {
        return Err(plot_err(path, format!("radar series `{}` has {} values for {n} axes", s.name, s.values.len())));
    }
    if !(max.is_finite() && max > 0.0) {
        return Err(plot_err(path, format!("radar maximum must be positive, got {max}")));
    }
    let (w, h) = (760u32, 700u32);
    let root = BitMapBackend::new(path, (w + LEGEND_W, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (main, legend) = root.split_horizontally(w);
    let centred = |size: u32| TextStyle::from(("sans-serif", size).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    main.draw(&Text::new(title.to_owned(), (w as i32 / 2, 25), centred(20))).map_err(|e| plot_err(path, e))?;
    let center = (f64::from(w) / 2.0, f64::from(h) / 2.0 + 20.0);
    let radius = 230.0;
    let px = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let grey = RGBColor(190, 190, 190);
    let n_rings = (max / 0.25).round().max(1.0) as usize;
    for ring in 1..=n_rings {
        let v = max * ring as f64 / n_rings as f64;
        let mut pts: Vec<(i32, i32)> = (0..n).map(|k| px(radar_point(center, radius, max, k, n, v))).collect();
        pts.push(pts[0]);
        let style = if (v - 1.0).abs() < 1e-9 { BLACK.stroke_width(2) } else { grey.stroke_width(1) };
        main.draw(&PathElement::new(pts, style)).map_err(|e| plot_err(path, e))?;
        let at = px(radar_point(center, radius, max, 0, n, v));
        main.draw(&Text::new(trim(v), (at.0 + 14, at.1), centred(12))).map_err(|e| plot_err(path, e))?;
    }
    for (k, label) in labels.iter().enumerate() {
        let end = px(radar_point(center, radius, max, k, n, max));
        main.draw(&PathElement::new(vec![px(center), end], grey.stroke_width(1))).map_err(|e| plot_err(path, e))?;
        let angle = std::f64::consts::FRAC_PI_2 - std::f64::consts::TAU * k as f64 / n as f64;
        let (c, s) = (angle.cos(), angle.sin());
        let hpos = if c > 0.3 { HPos::Left } else if c < -0.3 { HPos::Right } else { HPos::Center };
        let vpos = if s > 0.3 { VPos::Bottom } else if s < -0.3 { VPos::Top } else { VPos::Center };
        let at = (center.0 + (radius + 12.0) * c, center.1 - (radius + 12.0) * s);
        let style = TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(hpos, vpos));
        main.draw(&Text::new(label.clone(), px(at), style)).map_err(|e| plot_err(path, e))?;
    }
    for s in series {
        let color = palette(s.color);
        let pts: Vec<(i32, i32)> = (0..n).map(|k| px(radar_point(center, radius, max, k, n, s.values[k]))).collect();
        main.draw(&Polygon::new(pts.clone(), color.mix(0.12).filled())).map_err(|e| plot_err(path, e))?;
        let mut closed = pts.clone();
        closed.push(pts[0]);
        main.draw(&PathElement::new(closed, color.stroke_width(2))).map_err(|e| plot_err(path, e))?;
        for p in pts {
            main.draw(&Circle::new(p, 3, color.filled())).map_err(|e| plot_err(path, e))?;
        }
    }
    let entries: Vec<(String, usize)> = series.iter().map(|s| (s.name.clone(), s.color)).collect();
    draw_legend(&legend, path, &entries)?;
    root.present().map_err(|e| plot_err(path, e))
}

/// Small multiples: `panels[row][col]` is a set of series drawn in one small chart, rows labelled
/// by `row_labels`, columns by `col_labels`, all sharing `y_range` and one legend on the right
/// (figure 6.9: rows are algorithms, columns action components, one curve per target).
pub fn panel_lines(
    path: &Path,
    title: &str,
    x_label: &str,
    row_labels: &[String],
    col_labels: &[String],
    panels: &[Vec<Vec<Series>>],
    y_range: (f64, f64),
) -> Result<()> {
    register_font();
    let (n_rows, n_cols) = (row_labels.len(), col_labels.len());
    if n_rows == 0 || n_cols == 0 || panels.len() != n_rows || panels.iter().any(|r| r.len() != n_cols) {
        return Err(plot_err(path, format!("panel grid must be {n_rows} x {n_cols} and non-empty")));
    }
    let (cell_w, cell_h) = (200u32, 170u32);
    let (left, top) = (110u32, 60u32);
    let width = left + cell_w * n_cols as u32 + LEGEND_W;
    let height = top + cell_h * n_rows as u32 + 40;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let centred = |size: u32| TextStyle::from(("sans-serif", size).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(title.to_owned(), (width as i32 / 2, 22), centred(20))).map_err(|e| plot_err(path, e))?;
    root.draw(&Text::new(x_label.to_owned(), ((left + cell_w * n_cols as u32 / 2) as i32, height as i32 - 15), centred(15)))
        .map_err(|e| plot_err(path, e))?;
    let x_max = panels.iter().flatten().flatten().flat_map(|s| s.points.iter().map(|p| p.0)).fold(1.0f64, f64::max);
    for (r, row) in panels.iter().enumerate() {
        let y0 = (top + cell_h * r as u32) as i32;
        let label = TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(row_labels[r].clone(), (8, y0 + cell_h as i32 / 2), label)).map_err(|e| plot_err(path, e))?;
        for (c, series) in row.iter().enumerate() {
            let x0 = (left + cell_w * c as u32) as i32;
            let area = root.clone().shrink((x0, y0), (cell_w, cell_h));
            let mut builder = ChartBuilder::on(&area);
            builder.margin(6).margin_right(14).x_label_area_size(20).y_label_area_size(30);
            if r == 0 {
                builder.caption(&col_labels[c], ("sans-serif", 14));
            }
            let mut chart = builder.build_cartesian_2d(0.0..x_max, y_range.0..y_range.1).map_err(|e| plot_err(path, e))?;
            chart
                .configure_mesh()
                .x_labels(3)
                .y_labels(3)
                .x_label_formatter(&|x| format_tick(*x))
                .y_label_formatter(&|y| trim(*y))
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| plot_err(path, e))?;
            for s in series {
                let color = palette(s.color);
                chart.draw_series(std::iter::once(PathElement::new(s.points.clone(), color.stroke_width(2)))).map_err(|e| plot_err(path, e))?;
            }
        }
    }
    let mut entries: Vec<(String, usize)> = Vec::new();
    for s in panels.iter().flatten().flatten() {
        if !s.name.is_empty() && !entries.iter().any(|(n, _)| *n == s.name) {
            entries.push((s.name.clone(), s.color));
        }
    }
    let legend = root.clone().shrink(((left + cell_w * n_cols as u32) as i32, top as i32 - 50), (LEGEND_W, height - top));
    draw_legend(&legend, path, &entries)?;
    root.present().map_err(|e| plot_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radar_points_lie_on_their_axes() {
        let c = (100.0, 100.0);
        // Axis 0 points up, axis 1 of 4 to the right; the value scales the radius.
        let up = radar_point(c, 50.0, 2.0, 0, 4, 1.0);
        assert!((up.0 - 100.0).abs() < 1e-9 && (up.1 - 75.0).abs() < 1e-9);
        let right = radar_point(c, 50.0, 2.0, 1, 4, 2.0);
        assert!((right.0 - 150.0).abs() < 1e-9 && (right.1 - 100.0).abs() < 1e-9);
        // Clipped below at 0 and above at the maximum; NaN at the centre.
        assert_eq!(radar_point(c, 50.0, 2.0, 2, 4, -3.0), c);
        let clipped = radar_point(c, 50.0, 2.0, 3, 4, 9.0);
        assert!((clipped.0 - 50.0).abs() < 1e-9);
        assert_eq!(radar_point(c, 50.0, 2.0, 1, 4, f64::NAN), c);
    }

    #[test]
    fn learning_plots_are_written_and_bad_shapes_rejected() {
        let dir = std::env::temp_dir().join(format!("gomdp-plot-learn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let x: Vec<f64> = (0..20).map(|i| f64::from(i) * 1e4).collect();
        let mean: Vec<f64> = x.iter().map(|v| (v / 1e5).tanh()).collect();
        let band = Band { name: "PPO".into(), lo: mean.iter().map(|m| m - 0.1).collect(), hi: mean.iter().map(|m| m + 0.1).collect(), x, mean, color: 0 };
        let p = dir.join("band.png");
        band_plot(&p, &Axes::new("curve", "steps", "return"), std::slice::from_ref(&band), &[Series::new("heuristic", vec![(0.0, 0.9), (2e5, 0.9)], 7)]).unwrap();
        let mut bad = band;
        bad.lo.pop();
        assert!(band_plot(&p, &Axes::new("c", "x", "y"), &[bad], &[]).is_err());
        let labels: Vec<String> = ["E", "F", "G", "H", "I"].map(String::from).to_vec();
        let r = dir.join("radar.png");
        radar_chart(&r, "radar", &labels, &[RadarSeries { name: "PPO".into(), values: vec![1.0, 0.9, 1.1, 0.2, f64::NAN], color: 0 }], 1.25).unwrap();
        assert!(radar_chart(&r, "radar", &labels[..2], &[], 1.0).is_err());
        assert!(radar_chart(&r, "radar", &labels, &[RadarSeries { name: "x".into(), values: vec![1.0], color: 0 }], 1.0).is_err());
        let q = dir.join("panels.png");
        let s = |name: &str, c: usize| Series::new(name, (0..20).map(|t| (f64::from(t), f64::from(t) / 20.0)).collect(), c);
        let panels = vec![vec![vec![s("E", 0), s("F", 1)], vec![s("E", 0)]]];
        panel_lines(&q, "actions", "step", &["PPO".into()], &["A".into(), "B".into()], &panels, (0.0, 1.0)).unwrap();
        assert!(panel_lines(&q, "actions", "step", &["PPO".into(), "A2C".into()], &["A".into(), "B".into()], &panels, (0.0, 1.0)).is_err());
        for f in [p, r, q] {
            let bytes = std::fs::read(&f).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
        }
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(format_tick(250_000.0), "250k");
        assert_eq!(format_tick(2e6), "2M");
    }
}
