//! What every figure shares: colours, number formatting, axes with tick labels, and rendering a
//! plotters drawing into PNG bytes.

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::prelude::*;

use super::text::{self, HPos, Label, VPos};
use crate::{Error, Result};

/// The drawing area every figure draws on.
pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What a drawing closure returns; plotters' errors are boxed, then named by [`render_png`].
pub(super) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Dark text.
pub(super) const INK: RGBColor = RGBColor(33, 33, 33);
/// Secondary text and axes.
pub(super) const GREY: RGBColor = RGBColor(100, 100, 100);
/// Grid lines and faint marks.
pub(super) const LIGHT: RGBColor = RGBColor(220, 220, 220);
/// The main data colour (Okabe-Ito blue).
pub(super) const BLUE: RGBColor = RGBColor(0, 114, 178);
/// The highlight colour (Okabe-Ito vermillion).
pub(super) const ACCENT: RGBColor = RGBColor(213, 94, 0);

/// Text sizes (line height in pixels): figure titles, axis titles, tick and class labels.
pub(super) const TITLE: f64 = 24.0;
/// Axis titles.
pub(super) const AXIS: f64 = 19.0;
/// Tick values and class names.
pub(super) const TICK: f64 = 17.0;

/// Okabe-Ito colours, readable by colour-blind readers and on white, for one line per series.
pub(super) const SERIES: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Draws a `size` figure with `draw` on a white background and encodes it as PNG. `what` names the
/// figure in an error.
pub(super) fn render_png(
    size: (u32, u32),
    what: &str,
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<Vec<u8>> {
    text::font()?;
    let (w, h) = size;
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        let name = |e: &dyn std::fmt::Display| Error::data(format!("drawing the {what} figure: {e}"));
        root.fill(&WHITE).map_err(|e| name(&e))?;
        draw(&root).map_err(|e| name(&e))?;
        root.present().map_err(|e| name(&e))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::data(format!("encoding the {what} figure as PNG: {e}")))?;
    Ok(png)
}

/// The figure's title, centred at the top, shrunk (then shortened) to fit the width.
pub(super) fn title(root: &Area, s: &str, y: i32) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let room = w as f64 - 24.0;
    let size = text::size_to_fit(s, room, TITLE, 15.0);
    let s = text::fit(s, size, room);
    root.draw(&Label::new(s, (w as i32 / 2, y), size, INK).anchor(HPos::Center, VPos::Top))?;
    Ok(())
}

/// A message in the middle of an empty figure.
pub(super) fn empty_message(root: &Area, s: &str) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    root.draw(&Label::new(s, (w as i32 / 2, h as i32 / 2), AXIS, GREY).anchor(HPos::Center, VPos::Center))?;
    Ok(())
}

/// A chart's frame: horizontal grid lines and values at `y_ticks` (a linear or logarithmic y
/// axis), labels at `x_ticks`, the left and bottom axis lines and both axis titles, drawn in the
/// margins the chart was built with.
pub(super) fn axes<X: Ranged, Y: Ranged<ValueType = f64>>(
    root: &Area,
    chart: &ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>,
    x_ticks: &[(X::ValueType, String)],
    y_ticks: &[f64],
    x_desc: &str,
    y_desc: &str,
) -> DrawResult
where
    X::ValueType: Clone,
{
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (left, right, top, bottom) = (xr.start, xr.end - 1, yr.start, yr.end - 1);
    let spec = chart.as_coord_spec();
    let mut widest = 0.0f64;
    for &y in y_ticks {
        let py = spec.y_spec().map(&y, (bottom, top));
        if py < top || py > bottom {
            continue;
        }
        root.draw(&PathElement::new(vec![(left, py), (right, py)], LIGHT.stroke_width(1)))?;
        let s = fmt_num(y);
        widest = widest.max(text::width(&s, TICK));
        root.draw(&Label::new(s, (left - 8, py), TICK, INK).anchor(HPos::Right, VPos::Center))?;
    }
    for (x, s) in x_ticks {
        let px = spec.x_spec().map(x, (left, right));
        root.draw(&PathElement::new(vec![(px, bottom), (px, bottom + 5)], GREY.stroke_width(1)))?;
        root.draw(&Label::new(s.as_str(), (px, bottom + 8), TICK, INK).anchor(HPos::Center, VPos::Top))?;
    }
    root.draw(&PathElement::new(vec![(left, top), (left, bottom), (right, bottom)], GREY.stroke_width(1)))?;
    if !x_desc.is_empty() {
        let pos = ((left + right) / 2, bottom + 12 + TICK as i32);
        root.draw(&Label::new(x_desc, pos, AXIS, GREY).anchor(HPos::Center, VPos::Top))?;
    }
    let room = (bottom - top) as f64;
    let size = text::size_to_fit(y_desc, room, AXIS, 12.0);
    let y_desc = text::fit(y_desc, size, room);
    let pos = (left - 16 - widest.ceil() as i32 - size as i32 / 2, (top + bottom) / 2);
    root.draw(&Label::new(y_desc, pos, size, GREY).anchor(HPos::Center, VPos::Center).upward())?;
    Ok(())
}

/// A number for a figure: a few significant digits, "n/a" when not finite.
pub(super) fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:.1e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        trim(format!("{x:.1}"))
    } else if a >= 1.0 {
        trim(format!("{x:.2}"))
    } else {
        trim(format!("{x:.3}"))
    }
}

/// "0.150" -> "0.15", "2.0" -> "2": tick values read better without trailing zeros.
fn trim(s: String) -> String {
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Round tick values 0, step, 2 step, ... covering [0, max] with about `n` steps; `max` > 0.
pub(super) fn nice_ticks(max: f64, n: usize) -> Vec<f64> {
    let step = nice_step(max / n.max(1) as f64);
    let count = (max / step - 1e-9).ceil().max(1.0) as usize;
    (0..=count).map(|i| (i as f64 * step * 1e9).round() / 1e9).collect()
}

/// Round tick values covering [lo, hi] (lo < hi) with about `n` steps, through 0 if it is inside.
pub(super) fn nice_range_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let step = nice_step((hi - lo) / n.max(1) as f64);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| (i as f64 * step * 1e9).round() / 1e9).collect()
}

/// Ticks for a logarithmic axis over [lo, hi] (0 < lo < hi): 1, 2 and 5 times each power of ten
/// when the range spans at most four decades, the powers of ten alone beyond.
pub(super) fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let steps: &[f64] = if d1 - d0 <= 4 { &[1.0, 2.0, 5.0] } else { &[1.0] };
    (d0..=d1)
        .flat_map(|d| steps.iter().map(move |m| m * 10f64.powi(d)))
        .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
        .collect()
}

/// The one of 1, 2, 2.5, 5 times a power of ten nearest to `raw` (by ratio).
fn nice_step(raw: f64) -> f64 {
    let raw = if raw.is_finite() && raw > 0.0 { raw } else { 1.0 };
    let mag = 10f64.powf(raw.log10().floor());
    let off = |s: &f64| (s / raw).ln().abs();
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).min_by(|a, b| off(a).total_cmp(&off(b))).unwrap_or(mag)
}

/// `a` mixed towards `b` by `t` in [0, 1].
pub(super) fn mix(a: RGBColor, b: RGBColor, t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_never_nan() {
        assert_eq!(fmt_num(f64::NAN), "n/a");
        assert_eq!(fmt_num(f64::NEG_INFINITY), "n/a");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(0.1234), "0.123");
        assert_eq!(fmt_num(0.15), "0.15");
        assert_eq!(fmt_num(12.345), "12.3");
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(-1234.0), "-1234");
        assert_eq!(fmt_num(2.5e-5), "2.5e-5");
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(nice_ticks(0.18, 4), vec![0.0, 0.05, 0.1, 0.15, 0.2]);
        assert_eq!(nice_ticks(8.0, 4), vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(nice_range_ticks(-130.0, 0.0, 5), vec![-125.0, -100.0, -75.0, -50.0, -25.0, 0.0]);
        assert_eq!(nice_range_ticks(0.0, 1.0, 4), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(log_ticks(1.5, 60.0), vec![2.0, 5.0, 10.0, 20.0, 50.0]);
        assert_eq!(log_ticks(0.5, 5000.0), vec![1.0, 10.0, 100.0, 1000.0]);
        assert!(log_ticks(0.0, 1.0).is_empty());
    }
}
