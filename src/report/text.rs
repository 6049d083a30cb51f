//! Text on the figures, drawn from the bundled DejaVu Sans with `ab_glyph`.
//!
//! plotters' own `ab_glyph` text path drops each glyph's left side bearing (digits and
//! punctuation then sit unevenly: "1 8", "11·8"), so figures draw their text with this element
//! instead; it lays glyphs out with advances, kerning and bearings, anchors the line on any
//! side or its centre, and can turn it to read upwards.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::backend::DrawingBackend;
use plotters::element::{Drawable, PointCollection};
use plotters::style::RGBColor;
pub(super) use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, DrawingErrorKind};

use crate::{Error, Result};

/// DejaVu Sans, bundled so that drawing text needs no system font library.
static FONT_BYTES: &[u8] =
    include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/fonts/DejaVuSans.ttf"));

/// The parsed bundled font.
pub(super) fn font() -> Result<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| Error::data("the bundled font assets/fonts/DejaVuSans.ttf could not be parsed"))
}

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
    let Ok(font) = font() else { return 0.0 };
    let font = font.as_scaled(PxScale::from(size as f32));
    let mut w = 0.0f32;
    let mut prev = None;
    for c in s.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            w += font.kern(p, id);
        }
        w += font.h_advance(id);
        prev = Some(id);
    }
    w as f64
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
        let scale = PxScale::from(self.size);
        let scaled = font.as_scaled(scale);
        let w = width(&self.text, self.size as f64) as f32;
        let x0 = match self.h {
            HPos::Left => 0.0,
            HPos::Center => -w / 2.0,
            HPos::Right => -w,
        };
        let (ascent, descent) = (scaled.ascent(), scaled.descent());
        let baseline = match self.v {
            VPos::Top => ascent,
            VPos::Center => (ascent + descent) / 2.0,
            VPos::Bottom => descent,
        };
        let rgb = (self.color.0, self.color.1, self.color.2);
        let mut first_error = None;
        let mut pen = x0;
        let mut prev = None;
        for c in self.text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(scale, point(pen, baseline));
            pen += scaled.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                if coverage <= 0.0 || first_error.is_some() {
                    return;
                }
                let (lx, ly) = (b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                let (x, y) = if self.upward { (at.0 + ly, at.1 - lx) } else { (at.0 + lx, at.1 + ly) };
                let color = BackendColor { alpha: coverage.min(1.0) as f64, rgb };
                if let Err(e) = backend.draw_pixel((x, y), color) {
                    first_error = Some(e);
                }
            });
        }
        first_error.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_grow_with_text_and_size() {
        assert_eq!(width("", 14.0), 0.0);
        assert!(width("ABOVE", 14.0) > width("ABO", 14.0));
        assert!((width("ABOVE", 28.0) / width("ABOVE", 14.0) - 2.0).abs() < 0.05);
    }

    #[test]
    fn fitting_keeps_both_ends() {
        let s = fit("gesture number 17", 14.0, width("gesture number 17", 14.0) * 0.6);
        assert!(s.starts_with("ges") && s.ends_with("17") && s.contains('\u{2026}'), "{s}");
        assert_eq!(fit("short", 14.0, 500.0), "short");
        assert!(size_to_fit("a long title indeed", 60.0, 20.0, 8.0) >= 8.0);
    }
}
