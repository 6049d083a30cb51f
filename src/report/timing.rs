//! Recognition time per test gesture, one line per features x classifier (System A's Fig. 5, where
//! the HMM's line lies above Bhattacharyya's).

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, GREY, INK, LIGHT, SERIES};
use super::{FIGURE_SIZE, ResultEntry, median_p95};
use crate::Result;

/// Above this ratio between the slowest and the fastest median the y axis is logarithmic, so the
/// fast lines do not lie flat on the floor.
const LOG_RATIO: f64 = 20.0;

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
    let scale = if log { " The time axis is logarithmic: the medians differ by more than 20 times." } else { "" };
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
    let legend_share = ((series.len() as f64 * 22.0 + 16.0) / 430.0).min(0.5);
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
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption("Recognition time per test gesture", draw::text(20.0, INK))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(0..n + 1, y)?;
    let y_desc = if log { "time per gesture (ms, log scale)" } else { "time per gesture (ms)" };
    chart
        .configure_mesh()
        .x_desc("test gesture")
        .y_desc(y_desc)
        .x_labels((n as usize).min(15) + 2)
        .x_label_formatter(&|x| if (1..=n).contains(x) { x.to_string() } else { String::new() })
        .y_label_formatter(&|y| draw::fmt_num(*y))
        .label_style(draw::text(13.0, INK))
        .axis_desc_style(draw::text(15.0, GREY))
        .light_line_style(WHITE)
        .bold_line_style(LIGHT)
        .draw()?;

    for s in series {
        let color = SERIES[s.index % SERIES.len()];
        let style = color.stroke_width(2);
        for run in s.runs(log) {
            chart.draw_series(LineSeries::new(run.iter().copied(), style))?;
            // Marker shapes differ too, for readers without colour.
            match s.index % 3 {
                0 => chart.draw_series(run.iter().map(|p| Circle::new(*p, 4, color.filled())))?,
                1 => chart.draw_series(run.iter().map(|p| TriangleMarker::new(*p, 5, color.filled())))?,
                _ => chart.draw_series(run.iter().map(|p| Cross::new(*p, 4, color.stroke_width(2))))?,
            };
        }
        // The legend entry is attached to an empty series so that every line gets one, even one
        // whose runs are all empty.
        let marker = s.index % 3;
        chart
            .draw_series(std::iter::empty::<Circle<(i32, f64), i32>>())?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                let line = PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2));
                let m: DynElement<BitMapBackend, (i32, i32)> = match marker {
                    0 => Circle::new((x + 12, y), 4, color.filled()).into_dyn(),
                    1 => TriangleMarker::new((x + 12, y), 5, color.filled()).into_dyn(),
                    _ => Cross::new((x + 12, y), 4, color.stroke_width(2)).into_dyn(),
                };
                EmptyElement::at((0, 0)) + line + m
            });
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(draw::text(13.0, INK))
            .background_style(WHITE.mix(0.9))
            .border_style(LIGHT)
            .draw()?;
    }
    Ok(())
}
