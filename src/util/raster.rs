//! The one rasteriser: every picture mudra draws goes through tiny-skia. [`Canvas`] draws
//! anti-aliased shapes on an RGBA pixmap (the synthetic performer, the robot's playback);
//! [`stamp`] paints a shape hard-edged into a byte image of any layout, the pixels whose centres
//! it covers (the tracker's overlay on palette indices).

use ab_glyph::FontRef;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Mask, Paint, Path, PathBuilder, Pixmap, Rect, Stroke, Transform,
};

use super::text;

/// An opaque colour.
pub(crate) type Rgb = [u8; 3];

/// A pixmap with the transform every shape is drawn through and one reusable anti-aliased paint.
pub(crate) struct Canvas<'a> {
    pm: &'a mut Pixmap,
    ts: Transform,
    paint: Paint<'static>,
}

impl<'a> Canvas<'a> {
    /// Draws on `pm` through `ts` (text excepted: it is placed in pixmap pixels).
    pub(crate) fn new(pm: &'a mut Pixmap, ts: Transform) -> Canvas<'a> {
        Canvas { pm, ts, paint: Paint { anti_alias: true, ..Paint::default() } }
    }

    /// Paints every pixel `c`.
    pub(crate) fn clear(&mut self, c: Rgb) {
        self.pm.fill(Color::from_rgba8(c[0], c[1], c[2], 255));
    }

    fn color(&mut self, c: Rgb) {
        self.paint.set_color_rgba8(c[0], c[1], c[2], 255);
    }

    /// Fills `path` (nothing when there is none).
    pub(crate) fn fill(&mut self, path: Option<Path>, c: Rgb) {
        if let Some(p) = path {
            self.color(c);
            self.pm.fill_path(&p, &self.paint, FillRule::Winding, self.ts, None);
        }
    }

    /// Strokes `path` `width` wide with round caps and joins.
    pub(crate) fn stroke(&mut self, path: &Path, width: f32, c: Rgb) {
        self.color(c);
        let s = Stroke { width, line_cap: LineCap::Round, line_join: LineJoin::Round, ..Stroke::default() };
        self.pm.stroke_path(path, &self.paint, &s, self.ts, None);
    }

    /// Strokes `path` `width` wide with square-cut ends and mitred corners: a shape's edge.
    pub(crate) fn outline(&mut self, path: &Path, width: f32, c: Rgb) {
        self.color(c);
        let s = Stroke { width, ..Stroke::default() };
        self.pm.stroke_path(path, &self.paint, &s, self.ts, None);
    }

    /// A round-capped segment from `a` to `b`; a dot when they coincide.
    pub(crate) fn line(&mut self, a: (f32, f32), b: (f32, f32), width: f32, c: Rgb) {
        let pts = [a, b];
        if let Some(path) = polyline(if a == b { &pts[..1] } else { &pts }, false) {
            self.stroke(&path, width, c);
        }
    }

    /// A filled ellipse of radii `rx`, `ry` about `(cx, cy)`.
    pub(crate) fn oval(&mut self, cx: f32, cy: f32, rx: f32, ry: f32, c: Rgb) {
        let path = Rect::from_ltrb(cx - rx, cy - ry, cx + rx, cy + ry).and_then(PathBuilder::from_oval);
        self.fill(path, c);
    }

    /// A filled disc; radii under half a pixel are drawn half a pixel wide.
    pub(crate) fn disc(&mut self, x: f32, y: f32, r: f32, c: Rgb) {
        self.fill(PathBuilder::from_circle(x, y, r.max(0.5)), c);
    }

    /// An axis-aligned rectangle snapped to whole pixels (at least one each way), without
    /// anti-aliasing (tiny-skia 0.11's anti-aliased rectangle filler trips a debug assertion on
    /// one-pixel-wide rectangles at half-pixel offsets).
    pub(crate) fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, c: Rgb) {
        let (x0, y0) = (x.round(), y.round());
        let (x1, y1) = ((x + w).round().max(x0 + 1.0), (y + h).round().max(y0 + 1.0));
        if let Some(r) = Rect::from_ltrb(x0, y0, x1, y1) {
            self.color(c);
            self.paint.anti_alias = false;
            self.pm.fill_rect(r, &self.paint, self.ts, None);
            self.paint.anti_alias = true;
        }
    }

    /// `s` in `font` at `px` pixels per em, its baseline starting at `(x, y)` (pixmap pixels),
    /// each glyph's coverage blended over the opaque pixmap.
    pub(crate) fn text(&mut self, font: &FontRef<'_>, s: &str, (x, y): (f32, f32), px: f32, c: Rgb) {
        let (w, h) = (self.pm.width() as i32, self.pm.height() as i32);
        let data = self.pm.data_mut();
        text::rasterise(font, s, px, (x, y), |px_, py_, cov| {
            if px_ < 0 || py_ < 0 || px_ >= w || py_ >= h {
                return;
            }
            let k = (py_ * w + px_) as usize * 4;
            let a = cov.clamp(0.0, 1.0);
            for ch in 0..3 {
                let d = data[k + ch] as f32;
                data[k + ch] = (c[ch] as f32 * a + d * (1.0 - a)).round() as u8;
            }
        });
    }
}

/// The path through `pts` (closed when `close`); one point makes a zero-length segment nudged a
/// hundredth of a pixel, so that a round-capped stroke still draws it as a dot. `None` for no
/// points.
pub(crate) fn polyline(pts: &[(f32, f32)], close: bool) -> Option<Path> {
    let mut pb = PathBuilder::new();
    let (x0, y0) = *pts.first()?;
    pb.move_to(x0, y0);
    for &(x, y) in &pts[1..] {
        pb.line_to(x, y);
    }
    if pts.len() == 1 {
        pb.line_to(x0 + 0.01, y0);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

/// The stroke of `path`, `width` wide with square-cut ends, as a path to fill ([`stamp`] fills;
/// it does not stroke).
pub(crate) fn stroked(path: &Path, width: f32) -> Option<Path> {
    path.stroke(&Stroke { width, line_cap: LineCap::Square, ..Stroke::default() }, 1.0)
}

/// Paints `value` (one pixel's bytes: `value.len()` bytes a pixel, row-major, `w` pixels a row)
/// into every pixel of `img` whose centre one of `paths` covers, hard-edged. Pixel `(x, y)`
/// spans `x..x + 1`, `y..y + 1` in the paths' coordinates.
pub(crate) fn stamp<'p>(img: &mut [u8], w: usize, paths: impl IntoIterator<Item = &'p Path>, value: &[u8]) {
    let n = value.len();
    let h = img.len().checked_div(w * n).unwrap_or(0);
    let Some(mut mask) = Mask::new(w as u32, h as u32) else {
        return;
    };
    // Each path filled on its own, into one mask: overlapping shapes never cancel.
    for path in paths {
        mask.fill_path(path, FillRule::Winding, false, Transform::identity());
    }
    for (px, &m) in img.chunks_exact_mut(n).zip(mask.data()) {
        if m != 0 {
            px.copy_from_slice(value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamp_paints_the_covered_pixel_centres() {
        // A 2-pixel-wide horizontal line at y = 2.3 from x = 1.2 to 5.8, its square ends a pixel
        // further: it covers y 1.3..3.3 and x 0.2..6.8, the centres of rows 1, 2 and columns 0..=6.
        let (w, h) = (8, 5);
        let mut img = vec![0u8; w * h * 3];
        let line = polyline(&[(1.2, 2.3), (5.8, 2.3)], false).unwrap();
        stamp(&mut img, w, [&stroked(&line, 2.0).unwrap()], &[9, 8, 7]);
        let lit: Vec<(usize, usize)> =
            (0..w * h).filter(|&i| img[3 * i..3 * i + 3] == [9, 8, 7]).map(|i| (i % w, i / w)).collect();
        let rows: Vec<usize> = lit.iter().map(|p| p.1).collect();
        assert!(rows.iter().all(|&y| y == 1 || y == 2), "{lit:?}");
        assert_eq!(lit.len(), 2 * 7, "{lit:?}");
        assert!(img.chunks_exact(3).all(|p| p == [0, 0, 0] || p == [9, 8, 7]), "hard-edged");
    }

    #[test]
    fn canvas_draws_antialiased_shapes_and_dots() {
        let mut pm = Pixmap::new(20, 20).unwrap();
        let mut c = Canvas::new(&mut pm, Transform::identity());
        c.clear([255, 255, 255]);
        c.disc(5.0, 5.0, 3.0, [0, 0, 0]);
        c.line((15.0, 15.0), (15.0, 15.0), 4.0, [0, 0, 0]);
        c.rect(0.0, 19.0, 20.0, 1.0, [255, 0, 0]);
        let px = |x: usize, y: usize| pm.data()[4 * (y * 20 + x)];
        assert_eq!((px(5, 5), px(15, 15), px(10, 10)), (0, 0, 255), "disc, dot, background");
        assert!(pm.data().chunks_exact(4).any(|p| p[0] > 0 && p[0] < 255), "anti-aliased edges");
        assert_eq!(&pm.data()[4 * 19 * 20..4 * 19 * 20 + 4], &[255, 0, 0, 255]);
    }
}
