//! Drawing a [`Clip`]'s frame: the performer's upper body, anti-aliased with tiny-skia, then the
//! sample's lighting and sensor noise, into an RGB or gray frame of any size.
//!
//! The scene is laid out in the clip's native pixels and drawn through a scale transform to the
//! output size, so every length (limbs, outlines, fingers) scales with the frame: a 150x140 frame
//! is the 640x480 scene squeezed, as a resize of a recorded video would be.

use rand::Rng;
use tiny_skia::{PathBuilder, Pixmap, Transform};

use super::performer::Rgb;
use super::skeleton::{ArmPoints, Camera, Vec3};
use super::{Body, Clip, check_size, seeded_rng};
use crate::lexicon::HandShape;
use crate::util::raster::{Canvas, polyline};
use crate::{Error, GrayFrame, Result, RgbFrame};

/// Draws frames of one output size; holds its canvas so that rendering many frames allocates
/// no pixel buffers.
pub struct FrameRenderer {
    width: usize,
    height: usize,
    pixmap: Pixmap,
}

impl FrameRenderer {
    /// A renderer for `width x height` output frames (16..=8192 a side).
    pub fn new(width: usize, height: usize) -> Result<FrameRenderer> {
        check_size(width, height)?;
        let pixmap = Pixmap::new(width as u32, height as u32)
            .ok_or_else(|| Error::config(format!("cannot allocate a {width}x{height} canvas")))?;
        Ok(FrameRenderer { width, height, pixmap })
    }

    /// Output width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Output height.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Draws frame `i` of `clip` into `out` (which must be this renderer's size) as RGB.
    pub fn render_rgb(&mut self, clip: &Clip, i: usize, out: &mut RgbFrame) -> Result<()> {
        self.check_out(out.width, out.height, out.data.len(), 3)?;
        let light = self.draw(clip, i)?;
        light.apply(self.pixmap.data(), &mut out.data, self.width, 3);
        Ok(())
    }

    /// Draws frame `i` of `clip` into `out` (which must be this renderer's size) as 8-bit gray
    /// (BT.601 luma of the lit scene, then the same noise as the RGB frame).
    pub fn render_gray(&mut self, clip: &Clip, i: usize, out: &mut GrayFrame) -> Result<()> {
        self.check_out(out.width, out.height, out.data.len(), 1)?;
        let light = self.draw(clip, i)?;
        light.apply(self.pixmap.data(), &mut out.data, self.width, 1);
        Ok(())
    }

    fn check_out(&self, w: usize, h: usize, len: usize, ch: usize) -> Result<()> {
        if w != self.width || h != self.height || len != w * h * ch {
            return Err(Error::config(format!(
                "output frame is {w}x{h} but this renderer draws {}x{}",
                self.width, self.height
            )));
        }
        Ok(())
    }

    /// Draws the scene of frame `i` on the canvas; returns the lighting and noise to apply.
    fn draw(&mut self, clip: &Clip, i: usize) -> Result<Lighting> {
        clip.check_index(i)?;
        let cfg = clip.config();
        let body = clip.body_at_frame(i);
        let perf = clip.performer();
        let sx = self.width as f32 / cfg.width as f32;
        let sy = self.height as f32 / cfg.height as f32;
        let mut pen = Canvas::new(&mut self.pixmap, Transform::from_scale(sx, sy));
        pen.clear(perf.background);
        let style = Style::new(perf, body.camera.px_per_m);

        // Painter's algorithm over the torso group and the six arm parts, far to near. The
        // torso sits just behind the shoulder plane so that a hanging arm is drawn over it.
        #[derive(Clone, Copy)]
        enum Part {
            Torso,
            Upper(usize),
            Fore(usize),
            Hand(usize),
        }
        let arms = [&body.left, &body.right];
        let mid = |a: Vec3, b: Vec3| 0.5 * (a[2] + b[2]);
        let mut parts: [(f64, Part); 7] = [
            (-0.02, Part::Torso),
            (mid(arms[0].shoulder, arms[0].elbow), Part::Upper(0)),
            (mid(arms[0].elbow, arms[0].wrist) + 0.001, Part::Fore(0)),
            (arms[0].wrist[2] + 0.002, Part::Hand(0)),
            (mid(arms[1].shoulder, arms[1].elbow), Part::Upper(1)),
            (mid(arms[1].elbow, arms[1].wrist) + 0.001, Part::Fore(1)),
            (arms[1].wrist[2] + 0.002, Part::Hand(1)),
        ];
        parts.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, part) in parts {
            match part {
                Part::Torso => draw_torso(&mut pen, &body, perf, &style),
                Part::Upper(k) => {
                    let (a, b) = (cam(&body.camera, arms[k].shoulder), cam(&body.camera, arms[k].elbow));
                    limb(
                        &mut pen,
                        &[a, b],
                        style.upper_w,
                        style.outline_w,
                        perf.clothing,
                        style.clothing_dark,
                    );
                }
                Part::Fore(k) => {
                    let (a, b) = (cam(&body.camera, arms[k].elbow), cam(&body.camera, arms[k].wrist));
                    limb(&mut pen, &[a, b], style.fore_w, style.outline_w, perf.skin, style.skin_dark);
                }
                Part::Hand(k) => draw_hand(&mut pen, &body.camera, arms[k], body.hands[k], perf, &style),
            }
        }
        Ok(Lighting::new(clip, i, self.width, self.height))
    }
}

fn cam(c: &Camera, p: Vec3) -> (f32, f32) {
    let (x, y) = c.project(p);
    (x as f32, y as f32)
}

/// Stroke widths (native pixels) and derived colours of one performer.
struct Style {
    upper_w: f32,
    fore_w: f32,
    outline_w: f32,
    finger_w: f32,
    skin_dark: Rgb,
    clothing_dark: Rgb,
    px_per_m: f64,
}

impl Style {
    fn new(p: &super::Performer, px_per_m: f64) -> Style {
        let m = px_per_m as f32;
        Style {
            upper_w: p.limb_width.0 as f32 * m,
            fore_w: p.limb_width.1 as f32 * m,
            outline_w: 0.007 * m,
            finger_w: 0.018 * m,
            skin_dark: shade(p.skin, 0.55),
            clothing_dark: shade(p.clothing, 0.5),
            px_per_m,
        }
    }
}

fn shade(c: Rgb, k: f32) -> Rgb {
    [(c[0] as f32 * k) as u8, (c[1] as f32 * k) as u8, (c[2] as f32 * k) as u8]
}

/// A round-capped polyline with a darker outline: one limb or finger.
fn limb(pen: &mut Canvas<'_>, pts: &[(f32, f32)], width: f32, outline: f32, c: Rgb, dark: Rgb) {
    if let Some(path) = polyline(pts, false) {
        pen.stroke(&path, width + 2.0 * outline, dark);
        pen.stroke(&path, width, c);
    }
}

fn draw_torso(pen: &mut Canvas<'_>, body: &Body, p: &super::Performer, st: &Style) {
    let c = &body.camera;
    let sw = p.shoulder_half_width;
    let pt = |x: f64, y: f64| cam(c, [x, y, 0.0]);
    // Neck first, so that the shirt's round collar leaves a patch of it showing.
    let neck_w = 0.055;
    let neck = [pt(-neck_w, -0.03), pt(neck_w, -0.03), pt(neck_w, p.neck + 0.03), pt(-neck_w, p.neck + 0.03)];
    if let Some(path) = polyline(&neck, true) {
        pen.fill(Some(path.clone()), p.skin);
        pen.stroke(&path, st.outline_w, st.skin_dark);
    }
    let mut pb = PathBuilder::new();
    let m = |pb: &mut PathBuilder, x: f64, y: f64| {
        let (a, b) = pt(x, y);
        pb.move_to(a, b)
    };
    m(&mut pb, -sw + 0.02, -0.9);
    let (a, b) = pt(-sw - 0.02, -0.18);
    pb.line_to(a, b);
    let (c1, c2) = pt(-sw - 0.06, 0.01);
    let (e1, e2) = pt(-sw + 0.05, 0.05);
    pb.quad_to(c1, c2, e1, e2);
    let (a, b) = pt(-0.075, 0.06);
    pb.line_to(a, b);
    let (c1, c2) = pt(0.0, -0.07);
    let (e1, e2) = pt(0.075, 0.06);
    pb.quad_to(c1, c2, e1, e2);
    let (a, b) = pt(sw - 0.05, 0.05);
    pb.line_to(a, b);
    let (c1, c2) = pt(sw + 0.06, 0.01);
    let (e1, e2) = pt(sw + 0.02, -0.18);
    pb.quad_to(c1, c2, e1, e2);
    let (a, b) = pt(sw - 0.02, -0.9);
    pb.line_to(a, b);
    pb.close();
    if let Some(path) = pb.finish() {
        pen.fill(Some(path.clone()), p.clothing);
        pen.stroke(&path, st.outline_w, st.clothing_dark);
    }
    draw_head(pen, body, p, st);
}

fn draw_head(pen: &mut Canvas<'_>, body: &Body, p: &super::Performer, st: &Style) {
    let m = st.px_per_m as f32;
    let (hx, hy) = cam(&body.camera, body.head);
    let (hw, hh) = (p.head_size.0 as f32 * m, p.head_size.1 as f32 * m);
    // Hair behind, ears, face, then the fringe over the forehead.
    pen.oval(hx, hy - 0.08 * hh, 0.55 * hw, 0.5 * hh, p.hair);
    pen.oval(hx - 0.5 * hw, hy, 0.09 * hw, 0.14 * hh, st.skin_dark);
    pen.oval(hx + 0.5 * hw, hy, 0.09 * hw, 0.14 * hh, st.skin_dark);
    pen.oval(hx, hy, 0.5 * hw + 0.5 * st.outline_w, 0.5 * hh + 0.5 * st.outline_w, st.skin_dark);
    pen.oval(hx, hy, 0.5 * hw, 0.5 * hh, p.skin);
    pen.oval(hx, hy - 0.36 * hh, 0.46 * hw, 0.17 * hh, p.hair);
    let feature = shade(p.skin, 0.35);
    for s in [-1.0f32, 1.0] {
        pen.oval(hx + s * 0.2 * hw, hy - 0.04 * hh, 0.065 * hw, 0.04 * hh, feature);
        if let Some(brow) =
            polyline(&[(hx + s * 0.1 * hw, hy - 0.12 * hh), (hx + s * 0.3 * hw, hy - 0.13 * hh)], false)
        {
            pen.stroke(&brow, 0.03 * hh, p.hair);
        }
    }
    if let Some(nose) = polyline(
        &[(hx, hy - 0.02 * hh), (hx - 0.03 * hw, hy + 0.1 * hh), (hx + 0.03 * hw, hy + 0.12 * hh)],
        false,
    ) {
        pen.stroke(&nose, 0.02 * hh, st.skin_dark);
    }
    let lips = [
        (p.skin[0] as f32 * 0.7 + 30.0).min(255.0) as u8,
        (p.skin[1] as f32 * 0.5) as u8,
        (p.skin[2] as f32 * 0.5) as u8,
    ];
    if let Some(mouth) =
        polyline(&[(hx - 0.14 * hw, hy + 0.25 * hh), (hx + 0.14 * hw, hy + 0.25 * hh)], false)
    {
        pen.stroke(&mouth, 0.035 * hh, lips);
    }
}

fn draw_hand(
    pen: &mut Canvas<'_>,
    c: &Camera,
    arm: &ArmPoints,
    shape: HandShape,
    p: &super::Performer,
    st: &Style,
) {
    let len = p.arm.hand;
    let across = 0.24 * len; // half the palm's width
    let w = arm.wrist;
    let at = |along: f64, side: f64| {
        let q: Vec3 = std::array::from_fn(|i| {
            w[i] + arm.hand_axis[i] * along * len + arm.thumb_side[i] * side * across
        });
        cam(c, q)
    };
    let ow = st.outline_w;
    let fw = st.finger_w;
    // Palm (or fist) as a thick round-joined polygon, so that it never vanishes when seen
    // edge-on or end-on.
    let (palm_len, blob_w) = match shape {
        HandShape::Open => (0.52, 0.11 * len as f32 * st.px_per_m as f32),
        _ => (0.45, 0.2 * len as f32 * st.px_per_m as f32),
    };
    let palm = [at(0.0, -0.85), at(0.0, 0.85), at(palm_len, 0.95), at(palm_len, -0.95)];
    let Some(palm_path) = polyline(&palm, true) else {
        return;
    };
    // Fingers: four for an open hand, the index alone for a point, none for a fist.
    let mut fingers: [[(f32, f32); 2]; 5] = [[(0.0, 0.0); 2]; 5];
    let mut n = 0;
    match shape {
        HandShape::Open => {
            for (k, (side, l)) in
                [(-0.7, 0.92), (-0.23, 1.0), (0.23, 0.96), (0.7, 0.8)].into_iter().enumerate()
            {
                fingers[k] = [at(palm_len, side), at(palm_len + 0.46 * l, side * 1.15)];
            }
            fingers[4] = [at(0.12, 1.0), at(0.42, 1.75)];
            n = 5;
        }
        HandShape::Point => {
            fingers[0] = [at(palm_len, 0.55), at(palm_len + 0.5, 0.6)];
            n = 1;
        }
        HandShape::Fist => {}
    }
    let dark = st.skin_dark;
    pen.stroke(&palm_path, blob_w + 2.0 * ow, dark);
    for f in &fingers[..n] {
        if let Some(path) = polyline(f, false) {
            pen.stroke(&path, fw + 2.0 * ow, dark);
        }
    }
    pen.fill(Some(palm_path.clone()), p.skin);
    pen.stroke(&palm_path, blob_w, p.skin);
    for f in &fingers[..n] {
        if let Some(path) = polyline(f, false) {
            pen.stroke(&path, fw, p.skin);
        }
    }
    if shape == HandShape::Fist {
        // Knuckle line: a fist reads as a fist, not a mitten.
        if let Some(k) = polyline(&[at(palm_len * 0.8, -0.6), at(palm_len * 0.8, 0.6)], false) {
            pen.stroke(&k, 0.5 * ow, dark);
        }
    }
}

/// Illumination and sensor noise of one output frame.
struct Lighting {
    gain: f32,
    grad_x: f32,
    grad_y: f32,
    sigma: f32,
    noise_state: u64,
}

impl Lighting {
    fn new(clip: &Clip, i: usize, width: usize, height: usize) -> Lighting {
        let v = clip.variation();
        let cfg = clip.config();
        let mut rng = seeded_rng(v.noise_seed, &["frame"], &[i as u64]);
        let jitter: f64 = rng.random_range(-1.0..=1.0);
        let noise_state: u64 = rng.random();
        let t = clip.time_of(i);
        let (gain, gx, gy) = if cfg.lighting {
            let (a, f, ph) = v.flicker;
            let flick = 1.0 + a * (std::f64::consts::TAU * f * t + ph).sin() + v.flicker_jitter * jitter;
            (v.gain * flick, v.gradient.0, v.gradient.1)
        } else {
            (1.0, 0.0, 0.0)
        };
        // A downscaled frame averages about native/output pixels into each pixel, which divides
        // the noise's standard deviation by the square root of that ratio.
        let ratio = ((width * height) as f64 / (cfg.width * cfg.height) as f64).min(1.0);
        let sigma = if cfg.noise { v.noise_sigma * ratio.sqrt() } else { 0.0 };
        Lighting { gain: gain as f32, grad_x: gx as f32, grad_y: gy as f32, sigma: sigma as f32, noise_state }
    }

    /// Lights `rgba` (the opaque canvas) into `out` with `channels` = 3 (RGB) or 1 (luma).
    fn apply(&self, rgba: &[u8], out: &mut [u8], width: usize, channels: usize) {
        let height = rgba.len() / 4 / width;
        // Sum of two uniform bytes minus 255: triangular, mean 0, standard deviation 104.5.
        let k = self.sigma / 104.5;
        let mut state = self.noise_state;
        let mut bits = 0u64;
        let mut left = 0u32;
        let gx_step = 2.0 * self.grad_x / width as f32;
        for y in 0..height {
            let row_gain = self.gain * (1.0 + self.grad_y * (2.0 * (y as f32 + 0.5) / height as f32 - 1.0));
            let mut g = row_gain * (1.0 - self.grad_x + 0.5 * gx_step);
            let row_in = &rgba[y * width * 4..(y + 1) * width * 4];
            let row_out = &mut out[y * width * channels..(y + 1) * width * channels];
            for x in 0..width {
                let gain = g.max(0.0);
                g += row_gain * gx_step;
                let noise = if k > 0.0 {
                    if left == 0 {
                        // splitmix64: a fast, fixed generator, seeded per frame from ChaCha.
                        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
                        let mut z = state;
                        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                        bits = z ^ (z >> 31);
                        left = 4;
                    }
                    let n = ((bits & 0xff) + ((bits >> 8) & 0xff)) as f32 - 255.0;
                    bits >>= 16;
                    left -= 1;
                    n * k
                } else {
                    0.0
                };
                let px = &row_in[x * 4..x * 4 + 3];
                if channels == 3 {
                    for c in 0..3 {
                        row_out[x * 3 + c] = (px[c] as f32 * gain + noise + 0.5).clamp(0.0, 255.0) as u8;
                    }
                } else {
                    let luma = 0.299 * px[0] as f32 + 0.587 * px[1] as f32 + 0.114 * px[2] as f32;
                    row_out[x] = (luma * gain + noise + 0.5).clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}
