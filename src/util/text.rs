//! Text from the bundled DejaVu Sans, for every picture mudra draws: the report's figures
//! (`report/text.rs` wraps it as a plotters element) and the robot's playback frames
//! (`robot/playback.rs`). The font is embedded here, once, so that drawing text needs no system
//! font library and no file at run time.
//!
//! Layout uses each glyph's advance, kerning and left side bearing (plotters' own `ab_glyph` text
//! path drops the bearing, so digits and punctuation sat unevenly).

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

use crate::{Error, Result};

/// DejaVu Sans, embedded so that drawing text needs no file at run time.
static FONT_BYTES: &[u8] =
    include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/fonts/DejaVuSans.ttf"));

/// The parsed bundled font (parsed once per process).
pub fn font() -> Result<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| Error::data("the bundled font assets/fonts/DejaVuSans.ttf could not be parsed"))
}

/// Width in pixels of `s` at `px` pixels per em line (advances and kerning); 0 if the font
/// cannot be parsed.
pub fn width(s: &str, px: f32) -> f32 {
    let Ok(font) = font() else { return 0.0 };
    let font = font.as_scaled(PxScale::from(px));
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
    w
}

/// Ascent and descent (negative) of the font at `px`, in pixels.
pub fn ascent_descent(font: &FontRef<'_>, px: f32) -> (f32, f32) {
    let scaled = font.as_scaled(PxScale::from(px));
    (scaled.ascent(), scaled.descent())
}

/// Rasterises one line of `text` at `px` with the pen starting at `x` and the baseline at `y`,
/// calling `plot(x, y, coverage)` for every pixel a glyph touches (coverage in 0..=1, possibly 0;
/// coordinates may fall outside any image: the caller clips).
pub fn rasterise(
    font: &FontRef<'_>,
    text: &str,
    px: f32,
    (x, y): (f32, f32),
    mut plot: impl FnMut(i32, i32, f32),
) {
    let scale = PxScale::from(px);
    let scaled = font.as_scaled(scale);
    let mut pen = x;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(scale, point(pen, y));
        pen += scaled.h_advance(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline
            .draw(|gx, gy, coverage| plot(b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32, coverage));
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
    fn glyphs_land_right_of_the_pen_and_around_the_baseline() {
        let font = font().unwrap();
        let (mut x_min, mut y_min, mut y_max, mut n) = (i32::MAX, i32::MAX, i32::MIN, 0);
        rasterise(font, "Hg", 20.0, (10.0, 30.0), |x, y, c| {
            if c > 0.0 {
                (x_min, y_min, y_max, n) = (x_min.min(x), y_min.min(y), y_max.max(y), n + 1);
            }
        });
        assert!(n > 0 && x_min >= 10 && y_min < 30 && y_max > 30, "{x_min} {y_min} {y_max}");
    }
}
