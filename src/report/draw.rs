//! What every figure shares: the bundled font, the colours, number and label formatting, and
//! rendering a plotters drawing into PNG bytes.

use std::sync::OnceLock;

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{Error, Result};

/// DejaVu Sans, bundled so that drawing text needs no system font library.
static FONT: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/fonts/DejaVuSans.ttf"));

/// The family name every figure asks for; the bundled font is registered under it.
pub(super) const FAMILY: &str = "sans-serif";

/// The drawing area every figure draws on.
pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// What a drawing closure returns; plotters' errors are boxed, then named by [`render_png`].
pub(super) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Dark text.
pub(super) const INK: RGBColor = RGBColor(33, 33, 33);
/// Secondary text and axes.
pub(super) const GREY: RGBColor = RGBColor(110, 110, 110);
/// Grid lines and faint marks.
pub(super) const LIGHT: RGBColor = RGBColor(215, 215, 215);
/// The main data colour (Okabe-Ito blue).
pub(super) const BLUE: RGBColor = RGBColor(0, 114, 178);
/// The highlight colour (Okabe-Ito vermillion).
pub(super) const ACCENT: RGBColor = RGBColor(213, 94, 0);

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

/// Registers the bundled font with plotters once per process.
pub(super) fn register_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(Error::data("the bundled font assets/fonts/DejaVuSans.ttf could not be parsed")) }
}

/// Text style of the bundled font at `size` pixels.
pub(super) fn text(size: f64, color: RGBColor) -> TextStyle<'static> {
    TextStyle { color: color.to_backend_color(), ..TextStyle::from((FAMILY, size).into_font()) }
}

/// Draws a `size` figure with `draw` on a white background and encodes it as PNG. `what` names the
/// figure in an error.
pub(super) fn render_png(size: (u32, u32), what: &str, draw: impl FnOnce(&Area) -> DrawResult) -> Result<Vec<u8>> {
    register_font()?;
    let (w, h) = size;
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| Error::data(format!("drawing the {what} figure: {e}")))?;
        draw(&root).map_err(|e| Error::data(format!("drawing the {what} figure: {e}")))?;
        root.present().map_err(|e| Error::data(format!("drawing the {what} figure: {e}")))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::data(format!("encoding the {what} figure as PNG: {e}")))?;
    Ok(png)
}

/// Width in pixels of `s` in `style` (0 when it cannot be measured).
pub(super) fn text_width(area: &Area, s: &str, style: &TextStyle) -> u32 {
    area.estimate_text_size(s, style).map(|(w, _)| w).unwrap_or(0)
}

/// `s`, shortened with an ellipsis until it is at most `max_px` wide in `style`.
pub(super) fn fit(area: &Area, s: &str, style: &TextStyle, max_px: u32) -> String {
    if text_width(area, s, style) <= max_px {
        return s.to_string();
    }
    let chars: Vec<char> = s.chars().collect();
    for keep in (1..chars.len()).rev() {
        let t: String = chars[..keep].iter().collect::<String>() + "\u{2026}";
        if text_width(area, &t, style) <= max_px {
            return t;
        }
    }
    "\u{2026}".to_string()
}

/// The largest font size (from `max` down to `min`) at which `s` is at most `max_px` wide.
pub(super) fn size_to_fit(area: &Area, s: &str, max_px: u32, max: f64, min: f64) -> f64 {
    let mut size = max;
    while size > min && text_width(area, s, &text(size, INK)) > max_px {
        size -= 1.0;
    }
    size.max(min)
}

/// A number for a figure: a few significant digits, "n/a" when not finite.
pub(super) fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_string()
    } else if a >= 1e5 || a < 1e-3 {
        format!("{x:.2e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

/// Round tick values 0, step, 2 step, ... covering [0, max] with about `n` steps; `max` > 0.
pub(super) fn nice_ticks(max: f64, n: usize) -> Vec<f64> {
    let raw = max / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let count = (max / step).ceil() as usize;
    (0..=count).map(|i| i as f64 * step).collect()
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
        assert_eq!(fmt_num(12.345), "12.3");
        assert_eq!(fmt_num(-1234.0), "-1234");
        assert_eq!(fmt_num(2.5e-5), "2.50e-5");
    }

    #[test]
    fn ticks_are_round_and_cover_the_maximum() {
        assert_eq!(nice_ticks(0.18, 4), vec![0.0, 0.05, 0.1, 0.15000000000000002, 0.2]);
        let t = nice_ticks(7.0, 4);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0]);
    }
}
