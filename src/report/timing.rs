//! Recognition time per test gesture, one line per features x classifier (System A's Fig. 5, where
//! the HMM's line lies above Bhattacharyya's).

use plotters::coord::ranged1d::{AsRangedCoord, Ranged};
use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, INK, LIGHT, SERIES};
use super::text::{self, HPos, Label, VPos};
use super::{FIGURE_SIZE, ResultEntry};
use crate::Result;
use crate::util::stats::median_p95;

/// Above this ratio between the slowest and the fastest median the y axis is logarithmic, so the
/// fast lines do not lie flat on the floor.
const LOG_RATIO: f64 = 20.0;
/// Markers are drawn on lines of at most this many test gestures.
const MARKERS_UP_TO: i32 = 60;
/// Legend text size.
const LEGEND: f64 = 16.0;

/// The figure, as PNG bytes, and whether its y axis is logarithmic.
pub(super) fn render(results: &[ResultEntry]) -> Result<(Vec<u8>, bool)> {
    let series: Vec<Series> = results.iter().enumerate().filter_map(|(i, r)| Series::new(i, r)).collect();
    let medians: Vec<f64> = series.iter().map(|s| s.median).collect();
    let lo = medians.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = medians.iter().copied().fold(0.0, f64::max);
    let log = lo > 0.0 && hi / lo > LOG_RATIO;
    let png = draw::render_png(FIGURE_SIZE, "recognition time", |root| draw_chart(root, &series, log))?;
    Ok((png, log))
}

/// The page caption of the figure.
pub(super) fn caption(log: bool) -> String {
    let scale =
        if log { " The time axis is logarithmic: the medians differ by more than 20 times." } else { "" };
    format!(
        "Recognition time of every test gesture (features and classification), in test order, one \
         line per features and classifier.{scale}"
    )
}

/// One line: its label, its points (1-based gesture index, ms), its median.
struct Series {
    index: usize,
    label: String,
    points: Vec<Option<(i32, f64)>>,
    median: f64,
}

impl Series {
    fn new(index: usize, r: &ResultEntry) -> Option<Series> {
        let (median, _) = median_p95(&r.test_times_ms)?;
        let points = r
            .test_times_ms
            .iter()
            .enumerate()
            .map(|(i, &t)| (t.is_finite() && t >= 0.0).then_some((i as i32 + 1, t)))
            .collect();
        let label = format!("{} + {} (median {} ms)", r.features, r.classifier, draw::fmt_num(median));
        Some(Series { index, label, points, median })
    }

    /// Runs of consecutive drawable points: a missing time breaks the line. On a log axis a zero
    /// time cannot be drawn and breaks it too.
    fn runs(&self, log: bool) -> Vec<Vec<(i32, f64)>> {
        let mut runs = vec![Vec::new()];
        for p in &self.points {
            match p {
                Some(p) if !log || p.1 > 0.0 => runs.last_mut().expect("runs is never empty").push(*p),
                _ if runs.last().is_some_and(|r| !r.is_empty()) => runs.push(Vec::new()),
                _ => {}
            }
        }
        runs.retain(|r| !r.is_empty());
        runs
    }
}

fn draw_chart(root: &Area, series: &[Series], log: bool) -> DrawResult {
    let n = series.iter().map(|s| s.points.len()).max().unwrap_or(0) as i32;
    let values = || series.iter().flat_map(|s| s.runs(log)).flatten().map(|p| p.1);
    let max = values().fold(0.0, f64::max);
    let min_pos = values().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
    // Leave the top of the plot to the legend, so that it does not cover the lines.
    let legend_share = ((series.len() as f64 * 24.0 + 28.0) / 480.0).min(0.5);
    if log {
        let lo = min_pos / 2.0;
        let hi = (max * 1.2).max(lo * 10.0);
        let top = lo * (hi / lo).powf(1.0 / (1.0 - legend_share));
        chart(root, series, n, (lo..top).log_scale(), log)
    } else {
        let hi = if max > 0.0 { max * 1.1 } else { 1.0 };
        chart(root, series, n, 0.0..hi / (1.0 - legend_share), log)
    }
}

fn chart<Y>(root: &Area, series: &[Series], n: i32, y: Y, log: bool) -> DrawResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64>,
{
    draw::title(root, "Recognition time per test gesture", 12)?;
    let mut chart = ChartBuilder::on(root)
        .margin_top(56)
        .margin_left(100)
        .margin_right(24)
        .margin_bottom(64)
        .build_cartesian_2d(0..n + 1, y)?;
    // Gesture numbers: every one up to 20, then a round step.
    let step =
        [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000].into_iter().find(|s| n / s <= 20).unwrap_or(n.max(1));
    let x_ticks: Vec<(i32, String)> =
        (1..=n).filter(|i| *i == 1 || i % step == 0).map(|i| (i, i.to_string())).collect();
    let range = chart.y_range();
    let y_ticks =
        if log { draw::log_ticks(range.start, range.end) } else { draw::nice_range_ticks(0.0, range.end, 6) };
    let y_desc = if log { "time per gesture (ms, log scale)" } else { "time per gesture (ms)" };
    draw::axes(root, &chart, &x_ticks, &y_ticks, "test gesture", y_desc)?;

    for s in series {
        let color = SERIES[s.index % SERIES.len()];
        for run in s.runs(log) {
            chart.draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(2)))?;
            // Past a few dozen gestures markers would only blot the line.
            if n <= MARKERS_UP_TO {
                for p in &run {
                    marker(root, s.index, chart.backend_coord(p), color)?;
                }
            }
        }
    }
    legend(root, &chart, series)
}

/// Draws a series' marker at pixel `c`: the shape differs too, for readers without colour.
fn marker(root: &Area, index: usize, c: (i32, i32), color: RGBColor) -> DrawResult {
    match index % 3 {
        0 => root.draw(&Circle::new(c, 4, color.filled()))?,
        1 => root.draw(&TriangleMarker::new(c, 6, color.filled()))?,
        _ => root.draw(&Cross::new(c, 5, color.stroke_width(2)))?,
    }
    Ok(())
}

/// The legend in the plot's top-left corner, in the room the y range left free above the lines.
fn legend<X: Ranged, Y: Ranged>(
    root: &Area,
    chart: &ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    series: &[Series],
) -> DrawResult {
    if series.is_empty() {
        return Ok(());
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (x, y) = (xr.start + 12, yr.start + 10);
    let line_h = 24;
    let room = (xr.end - x - 12 - 48) as f64;
    let labels: Vec<String> = series.iter().map(|s| text::fit(&s.label, LEGEND, room)).collect();
    let widest = labels.iter().map(|l| text::width(l, LEGEND)).fold(0.0, f64::max).ceil() as i32;
    let box_w = 48 + widest + 12;
    let box_h = series.len() as i32 * line_h + 8;
    root.draw(&Rectangle::new([(x, y), (x + box_w, y + box_h)], WHITE.mix(0.92).filled()))?;
    root.draw(&Rectangle::new([(x, y), (x + box_w, y + box_h)], LIGHT.stroke_width(1)))?;
    for (k, (s, label)) in series.iter().zip(labels).enumerate() {
        let color = SERIES[s.index % SERIES.len()];
        let cy = y + 4 + k as i32 * line_h + line_h / 2;
        root.draw(&PathElement::new(vec![(x + 8, cy), (x + 38, cy)], color.stroke_width(2)))?;
        marker(root, s.index, (x + 23, cy), color)?;
        root.draw(&Label::new(label, (x + 48, cy), LEGEND, INK).anchor(HPos::Left, VPos::Center))?;
    }
    Ok(())
}
