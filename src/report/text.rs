//! Text on the figures: the bundled font and glyph layout of [`crate::util::text`], as a plotters
//! element.
//!
//! plotters' own `ab_glyph` text path drops each glyph's left side bearing (digits and
//! punctuation then sit unevenly: "1 8", "11·8"), so figures draw their text with this element
//! instead; it anchors the line on any side or its centre, and can turn it to read upwards.

use plotters::backend::DrawingBackend;
use plotters::element::{Drawable, PointCollection};
use plotters::style::RGBColor;
pub(super) use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, DrawingErrorKind};

pub(super) use crate::util::text::font;
use crate::util::text::{self, ascent_descent, rasterise};

/// One line of text at a pixel position. `size` is the line height in pixels (ascent to descent).
#[derive(Clone)]
pub(super) struct Label {
    text: String,
    pos: (i32, i32),
    size: f32,
    color: RGBColor,
    h: HPos,
    v: VPos,
    upward: bool,
}

impl Label {
    /// `text` whose top-left corner is at `pos`.
    pub(super) fn new(text: impl Into<String>, pos: (i32, i32), size: f64, color: RGBColor) -> Label {
        Label { text: text.into(), pos, size: size as f32, color, h: HPos::Left, v: VPos::Top, upward: false }
    }

    /// Which point of the line's box sits at `pos`.
    pub(super) fn anchor(mut self, h: HPos, v: VPos) -> Label {
        self.h = h;
        self.v = v;
        self
    }

    /// Turns the line to read from bottom to top; the anchor is taken in the line's own frame
    /// (so `HPos::Right` puts the end of the text at `pos`, the rest below it).
    pub(super) fn upward(mut self) -> Label {
        self.upward = true;
        self
    }
}

/// Width in pixels of `s` at `size`.
pub(super) fn width(s: &str, size: f64) -> f64 {
    text::width(s, size as f32) as f64
}

/// `s`, shortened by an ellipsis in its middle until it is at most `max_px` wide at `size`; the
/// middle goes because labels such as "gesture 12" and "gesture 17" differ at their ends.
pub(super) fn fit(s: &str, size: f64, max_px: f64) -> String {
    if width(s, size) <= max_px {
        return s.to_string();
    }
    let chars: Vec<char> = s.chars().collect();
    for keep in (1..chars.len()).rev() {
        let tail = keep / 2;
        let head = keep - tail;
        let t: String = chars[..head]
            .iter()
            .chain(['\u{2026}'].iter())
            .chain(chars[chars.len() - tail..].iter())
            .collect();
        if width(&t, size) <= max_px {
            return t;
        }
    }
    "\u{2026}".to_string()
}

/// The largest size from `max` down to `min` (in steps of one pixel) at which `s` is at most
/// `max_px` wide.
pub(super) fn size_to_fit(s: &str, max_px: f64, max: f64, min: f64) -> f64 {
    let mut size = max;
    while size > min && width(s, size) > max_px {
        size -= 1.0;
    }
    size.max(min)
}

impl<'a> PointCollection<'a, (i32, i32)> for &'a Label {
    type Point = &'a (i32, i32);
    type IntoIter = std::iter::Once<&'a (i32, i32)>;

    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.pos)
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Label {
    fn draw<I: Iterator<Item = (i32, i32)>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> std::result::Result<(), DrawingErrorKind<DB::ErrorType>> {
        let (Some(at), Ok(font)) = (pos.next(), font()) else {
            return Ok(());
        };
        let w = width(&self.text, self.size as f64) as f32;
        let x0 = match self.h {
            HPos::Left => 0.0,
            HPos::Center => -w / 2.0,
            HPos::Right => -w,
        };
        let (ascent, descent) = ascent_descent(font, self.size);
        let baseline = match self.v {
            VPos::Top => ascent,
            VPos::Center => (ascent + descent) / 2.0,
            VPos::Bottom => descent,
        };
        let rgb = (self.color.0, self.color.1, self.color.2);
        let mut first_error = None;
        rasterise(font, &self.text, self.size, (x0, baseline), |lx, ly, coverage| {
            if coverage <= 0.0 || first_error.is_some() {
                return;
            }
            let (x, y) = if self.upward { (at.0 + ly, at.1 - lx) } else { (at.0 + lx, at.1 + ly) };
            let color = BackendColor { alpha: coverage.min(1.0) as f64, rgb };
            if let Err(e) = backend.draw_pixel((x, y), color) {
                first_error = Some(e);
            }
        });
        first_error.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitting_keeps_both_ends() {
        let s = fit("gesture number 17", 14.0, width("gesture number 17", 14.0) * 0.6);
        assert!(s.starts_with("ges") && s.ends_with("17") && s.contains('\u{2026}'), "{s}");
        assert_eq!(fit("short", 14.0, 500.0), "short");
        assert!(size_to_fit("a long title indeed", 60.0, 20.0, 8.0) >= 8.0);
    }
}
