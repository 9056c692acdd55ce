//! The scaling figure of `keel bench`: the time per optimizer iteration against the void's
//! vertex count on log-log axes, with a slope-1 reference line (time proportional to the
//! vertex count) through the smallest run, and the fitted log-log slope in the legend.

use super::{plot_err, CARVED, FONT, REFERENCE, SIZE};
use crate::error::Result;
use plotters::prelude::*;
use std::path::Path;

/// Writes the scaling figure as PNG at `path` and SVG beside it: `points` are (mean void
/// vertices, ms per iteration).
pub fn write_scaling(path: &Path, points: &[(f64, f64)], title: &str) -> Result<()> {
    png_and_svg!(path, SIZE, scaling_on(points, title))
}

/// The range of positive values `v`, widened by a factor on each side (a decade when empty).
fn log_range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        v.filter(|x| x.is_finite() && *x > 0.0).fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    if hi > 0.0 {
        (lo / 1.5, hi * 1.5)
    } else {
        (1.0, 10.0)
    }
}

/// The least-squares slope of log y against log x, with at least two distinct x.
fn fitted_slope(pts: &[(f64, f64)]) -> Option<f64> {
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|p| (p.0.ln(), p.1.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    (pts.len() >= 2 && sxx > 1e-12).then(|| sxy / sxx)
}

/// Tick marks at 1, 2 and 5 times the powers of ten within [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        out.extend([1.0, 2.0, 5.0].map(|m| m * decade).into_iter().filter(|v| (lo..=hi).contains(v)));
        decade *= 10.0;
    }
    out
}

fn scaling_on<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
    points: &[(f64, f64)],
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err(path))?;
    let pts: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
    // y = k·x through the smallest run, so that growth faster than linear shows above it.
    let k = pts.iter().min_by(|a, b| a.0.total_cmp(&b.0)).map_or(1e-3, |p| p.1 / p.0);
    let label = match fitted_slope(&pts) {
        Some(s) => format!("measured (fitted slope {s:.2})"),
        None => "measured".into(),
    };
    let (x0, x1) = log_range(pts.iter().map(|p| p.0));
    let (y0, y1) = log_range(pts.iter().map(|p| p.1).chain([k * x0 * 1.2, k * x1 / 1.2]));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 34))
        .margin(20)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(ticks(x0, x1)),
            (y0..y1).log_scale().with_key_points(ticks(y0, y1)),
        )
        .map_err(plot_err(path))?;
    chart
        .configure_mesh()
        .x_desc("void vertices (mean over iterations)")
        .y_desc("time per iteration (ms)")
        .label_style((FONT, 22))
        .axis_desc_style((FONT, 26))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_err(path))?;
    chart
        .draw_series(LineSeries::new([(x0, k * x0), (x1, k * x1)], REFERENCE.stroke_width(2)))
        .map_err(plot_err(path))?
        .label("slope 1 (time ∝ vertices) from the smallest run")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], REFERENCE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(pts.iter().copied(), CARVED.stroke_width(3)))
        .map_err(plot_err(path))?
        .label(label)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], CARVED.stroke_width(3)));
    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 7, CARVED.filled()))).map_err(plot_err(path))?;
    chart
        .configure_series_labels()
        .label_font((FONT, 22))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(plot_err(path))?;
    root.present().map_err(plot_err(path))?;
    Ok(())
}
