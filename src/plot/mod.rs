//! Paper-style figures with plotters: convergence curves (like the paper's Figs. 9-10),
//! GZ curves against heel, cross-sections of wall and void, and simulation traces.
//! Each figure is written as PNG (and SVG where asked), titled, with labelled axes and units.

/// Draws the same figure with `$draw(root, path, args…)` as a PNG at `$path` and an SVG
/// beside it.
macro_rules! png_and_svg {
    ($path:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        let path: &std::path::Path = $path;
        $draw(plotters::prelude::BitMapBackend::new(path, $size).into_drawing_area(), path, $($arg),*)?;
        let svg = path.with_extension("svg");
        $draw(plotters::prelude::SVGBackend::new(&svg, $size).into_drawing_area(), &svg, $($arg),*)
    }};
}

pub mod bench;
pub mod figures;
pub mod section;

use crate::carve::optimize::IterationRecord;
use crate::carve::StepSummary;
use crate::error::{KeelError, Result};
use plotters::prelude::*;
use std::path::Path;

/// Figure size in pixels.
pub const SIZE: (u32, u32) = (1200, 800);
const FONT: &str = "sans-serif";

fn plot_err<E: std::fmt::Display>(path: &Path) -> impl FnOnce(E) -> KeelError + '_ {
    move |e| KeelError::Output { path: path.to_path_buf(), reason: e.to_string() }
}

/// One named curve of (x, y) points.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dashed: bool,
}

/// Colours used throughout: solid model, carved model, a second engine, a reference.
pub const SOLID: RGBColor = RGBColor(200, 60, 40);
pub const CARVED: RGBColor = RGBColor(30, 90, 200);
pub const OTHER: RGBColor = RGBColor(20, 150, 70);
pub const REFERENCE: RGBColor = RGBColor(90, 90, 90);

fn bounds(series: &[Series], extra_y: &[f64]) -> (f64, f64, f64, f64) {
    let mut b = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
            }
        }
    }
    for &y in extra_y {
        b.2 = b.2.min(y);
        b.3 = b.3.max(y);
    }
    if !b.0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |lo: f64, hi: f64| {
        let d = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1e-9) };
        (lo - d, hi + d)
    };
    let (x0, x1) = if b.1 > b.0 { (b.0, b.1) } else { pad(b.0, b.1) };
    let (y0, y1) = pad(b.2, b.3);
    (x0, x1, y0, y1)
}

/// A line chart with a legend. `hlines` are horizontal reference lines (value, label).
/// Written as PNG at `path` and as SVG beside it.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    hlines: &[(f64, &str)],
) -> Result<()> {
    png_and_svg!(path, SIZE, line_chart_on([title, x_label, y_label], series, hlines, false))
}

/// [`line_chart`] with each point a marker and no line between them, for points that are
/// separate items (rows of a table) rather than samples of a curve: filled for a solid
/// series, hollow for a dashed one. The x range is widened by half a unit each side.
pub fn dot_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    hlines: &[(f64, &str)],
) -> Result<()> {
    png_and_svg!(path, SIZE, line_chart_on([title, x_label, y_label], series, hlines, true))
}

fn line_chart_on<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
    [title, x_label, y_label]: [&str; 3],
    series: &[Series],
    hlines: &[(f64, &str)],
    markers: bool,
) -> Result<()> {
    let e = plot_err(path);
    root.fill(&WHITE).map_err(plot_err(path))?;
    let hy: Vec<f64> = hlines.iter().map(|h| h.0).collect();
    let (x0, x1, y0, y1) = bounds(series, &hy);
    let (x0, x1) = if markers { (x0.floor() - 0.5, x1.ceil() + 0.5) } else { (x0, x1) };
    // Dots sit anywhere across the width: room above them for the legend, so it hides none.
    let y1 = if markers { y1 + 0.45 * (y1 - y0) } else { y1 };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 34))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err(path))?;
    // Separate items are numbered: only whole numbers on the x axis.
    let whole = |x: &f64| if (x - x.round()).abs() < 1e-6 { format!("{x:.0}") } else { String::new() };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 22))
        .axis_desc_style((FONT, 26))
        .light_line_style(RGBColor(235, 235, 235));
    if markers {
        mesh.x_label_formatter(&whole);
    }
    mesh.draw().map_err(plot_err(path))?;
    for &(y, label) in hlines {
        let anno = chart
            .draw_series(LineSeries::new(vec![(x0, y), (x1, y)], REFERENCE.stroke_width(1)))
            .map_err(plot_err(path))?;
        if !label.is_empty() {
            anno.label(label).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], REFERENCE.stroke_width(1)));
        }
    }
    for s in series {
        let style = s.color.stroke_width(3);
        if markers {
            let dot = if s.dashed { s.color.stroke_width(2) } else { s.color.filled() };
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 7, dot)))
                .map_err(plot_err(path))?
                .label(s.name)
                .legend(move |(x, y)| Circle::new((x + 15, y), 7, dot));
            continue;
        }
        let anno = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 12, 8, style)).map_err(plot_err(path))?
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style)).map_err(plot_err(path))?
        };
        let c = s.color;
        // The legend's sample shows the dash too (a gap in the middle).
        let gap = if s.dashed { 8 } else { 0 };
        anno.label(s.name).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (15 - gap / 2, 0)], c.stroke_width(3))
                + PathElement::new(vec![(15 + gap / 2, 0), (30, 0)], c.stroke_width(3))
        });
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 22))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(plot_err(path))?;
    root.present().map_err(e)?;
    Ok(())
}

/// Convergence of each optimization step: the objective of every accepted iteration
/// against wall time, one panel per step, the end of each step marked in red
/// (the paper's Figs. 9-10).
pub fn write_convergence(path: &Path, trace: &[IterationRecord], steps: &[StepSummary]) -> Result<()> {
    let size = (SIZE.0, 300 * steps.len().max(1) as u32 + 60);
    png_and_svg!(path, size, convergence_on(trace, steps))
}

fn convergence_on<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
    trace: &[IterationRecord],
    steps: &[StepSummary],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err(path))?;
    let (title, body) = root.split_vertically(60);
    title
        .draw_text("Convergence of each optimization step", &(FONT, 32).into_text_style(&title), (20, 12))
        .map_err(plot_err(path))?;
    let panels = body.split_evenly((steps.len().max(1), 1));
    let mut t = 0.0;
    for (panel, step) in panels.iter().zip(steps) {
        let mut pts = vec![(t, step.objective_start)];
        for r in trace.iter().filter(|r| r.step == step.name) {
            t += r.wall_seconds;
            if r.accepted {
                pts.push((t, r.objective));
            }
        }
        let (x0, x1, y0, y1) = bounds(&[Series { name: "", points: pts.clone(), color: CARVED, dashed: false }], &[]);
        let x1 = x1.max(x0 + 1e-3);
        let caption = format!("{} ({} iterations)", step.name, step.iterations);
        let (ymin, ymax) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
        // Objectives driven toward zero span decades: show them on a log axis.
        macro_rules! panel {
            ($y:expr, $fmt:expr) => {{
                let mut chart = ChartBuilder::on(panel)
                    .caption(caption, (FONT, 24))
                    .margin(12)
                    .x_label_area_size(45)
                    .y_label_area_size(110)
                    .build_cartesian_2d(x0..x1, $y)
                    .map_err(plot_err(path))?;
                chart
                    .configure_mesh()
                    .x_desc("time (s)")
                    .y_desc("objective J")
                    .label_style((FONT, 18))
                    .axis_desc_style((FONT, 20))
                    .y_label_formatter(&$fmt)
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(plot_err(path))?;
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), CARVED.stroke_width(3)))
                    .map_err(plot_err(path))?;
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, CARVED.filled()))).map_err(plot_err(path))?;
                if let Some(&last) = pts.last() {
                    chart.draw_series(std::iter::once(Circle::new(last, 8, RED.filled()))).map_err(plot_err(path))?;
                }
            }};
        }
        if ymin > 0.0 && ymax / ymin > 100.0 {
            panel!((ymin * 0.7..ymax * 1.4).log_scale(), |v: &f64| format!("{v:.0e}"));
        } else {
            panel!(y0..y1, |v: &f64| format!("{v:.4}"));
        }
    }
    root.present().map_err(plot_err(path))?;
    Ok(())
}
