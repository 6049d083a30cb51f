//! Synthetic sign videos: a performer's upper body on a dark background, both arms following a
//! gesture's keyframes from the [lexicon](crate::lexicon), with per-performer, per-sample,
//! lighting and noise variation, all deterministic from one seed.
//!
//! - `performer`: body proportions, framing and tones ([`Performer::new`]).
//! - `variation`: timing, amplitude, tremor, lighting and noise of one sample
//!   ([`SampleVariation::new`]).
//! - [`skeleton`]: arm forward kinematics and the camera.
//! - `render`: anti-aliased drawing (tiny-skia) into RGB or gray frames ([`FrameRenderer`]).
//! - [`dataset`]: writing a class-per-folder dataset of PNG frame folders or MP4 files.
//! - [`continuous`]: long streams of signs, rests and non-sign movements (`distractors`) with
//!   their truth, written frame by frame (`mp4`).
//!
//! A [`Clip`] is one sample as a function of the frame index: [`render_clip`] builds it without
//! drawing anything, and any single frame can then be rendered at any size, so that a caller that
//! needs 30 frames of a 45-frame clip at 150x140 draws exactly those 30, directly at that size.
//! The scene is composed for the clip's native size ([`RenderConfig`]) and only scaled for the
//! output size, so a small frame looks like a downscaled native frame.
//!
//! ```
//! use mudra::lexicon::Lexicon;
//! use mudra::synth::{render_clip, Performer, RenderConfig, SampleVariation};
//! let lex = Lexicon::builtin();
//! let g = lex.get("ABOVE").unwrap();
//! let clip = render_clip(g, &Performer::new(1, 0), &SampleVariation::new(1, "ABOVE", 0, 0),
//!                        &RenderConfig::default()).unwrap();
//! let small = clip.render_gray(clip.frame_count() / 2, 150, 140).unwrap();
//! assert_eq!((small.width, small.height), (150, 140));
//! ```

pub mod continuous;
pub mod dataset;
pub(crate) mod distractors;
pub(crate) mod mp4;
pub(crate) mod performer;
pub(crate) mod render;
pub mod skeleton;
pub(crate) mod variation;

pub use dataset::{DatasetSpec, DatasetSummary, OutputFormat, Protocol, SampleSpec, write_dataset};
pub use performer::Performer;
pub use render::FrameRenderer;
pub use skeleton::{ArmPoints, Camera, Side, Vec3};
pub use variation::SampleVariation;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::lexicon::{ArmPose, Gesture, Keyframe};
use crate::{Error, GrayFrame, Result, RgbFrame};

/// The native recording: frame size, frame rate, and whether lighting variation and sensor noise
/// are applied.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderConfig {
    /// Native frame width (pixels); the scene is composed for `width x height`.
    pub width: usize,
    /// Native frame height (pixels).
    pub height: usize,
    /// Frames per second.
    pub fps: f64,
    /// Apply the sample's illumination gain, gradient and flicker.
    pub lighting: bool,
    /// Add the sample's sensor noise.
    pub noise: bool,
}

impl Default for RenderConfig {
    /// 640x480 at 15 fps, as System A recorded, with lighting and noise.
    fn default() -> Self {
        RenderConfig { width: 640, height: 480, fps: 15.0, lighting: true, noise: true }
    }
}

impl RenderConfig {
    /// A configuration of the given native size and frame rate, with lighting and noise.
    pub fn new(width: usize, height: usize, fps: f64) -> RenderConfig {
        RenderConfig { width, height, fps, ..RenderConfig::default() }
    }

    /// Checks the size (16..=8192 pixels a side) and the frame rate (0 < fps <= 240).
    pub fn validate(&self) -> Result<()> {
        check_size(self.width, self.height)?;
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 240.0) {
            return Err(Error::config(format!("fps = {} must be in (0, 240]", self.fps)));
        }
        Ok(())
    }
}

/// Frame sizes that can be drawn: at least 16 pixels a side (smaller frames hold no gesture),
/// at most 8192.
pub(crate) fn check_size(width: usize, height: usize) -> Result<()> {
    if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
        return Err(Error::config(format!(
            "frame size {width}x{height} is not supported: each side must be 16 to 8192 pixels"
        )));
    }
    Ok(())
}

/// The solved body at one frame, in world coordinates, with the camera of the native frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// The performer's left arm (image right).
    pub left: ArmPoints,
    /// The performer's right arm (image left).
    pub right: ArmPoints,
    /// Centre of the head.
    pub head: Vec3,
    /// Hand shapes `[left, right]`.
    pub hands: [crate::lexicon::HandShape; 2],
    /// Camera of the native frame (pixels of `RenderConfig::width x height`).
    pub camera: Camera,
}

/// One synthetic sample: a gesture as performed by a performer under one variation, as a function
/// of the frame index. Building it draws nothing; each frame is drawn on request.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    performed: Gesture,
    performer: Performer,
    variation: SampleVariation,
    config: RenderConfig,
    frames: usize,
    motion_s: f64,
}

/// Prepares one sample: `gesture` performed by `performer` with `variation`, recorded as `cfg`
/// says. The clip lasts lead-in + the gesture's duration times the variation's factor +
/// lead-out (about 2 to 4 s for the built-in lexicon), at least two frames.
pub fn render_clip(
    gesture: &Gesture,
    performer: &Performer,
    variation: &SampleVariation,
    cfg: &RenderConfig,
) -> Result<Clip> {
    cfg.validate()?;
    variation.validate()?;
    gesture.validate()?;
    let motion_s = gesture.duration_s * variation.duration_factor;
    let total = variation.lead_in_s + motion_s + variation.lead_out_s;
    let frames = ((total * cfg.fps).round() as usize).max(2);
    Ok(Clip {
        performed: variation.apply(gesture),
        performer: performer.clone(),
        variation: variation.clone(),
        config: cfg.clone(),
        frames,
        motion_s,
    })
}

impl Clip {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// The native recording configuration.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// The performer.
    pub fn performer(&self) -> &Performer {
        &self.performer
    }

    /// The sample's variation.
    pub fn variation(&self) -> &SampleVariation {
        &self.variation
    }

    /// The gesture as this sample performs it (jittered times, scaled amplitude).
    pub fn performed(&self) -> &Gesture {
        &self.performed
    }

    /// Duration in seconds (`frame_count / fps`).
    pub fn duration_s(&self) -> f64 {
        self.frames as f64 / self.config.fps
    }

    /// Time of frame `i` in seconds.
    pub fn time_of(&self, i: usize) -> f64 {
        i as f64 / self.config.fps
    }

    /// The `n` frame indices `round(i * (F - 1) / (n - 1))`, i = 0..n, of this clip's F frames:
    /// the project's temporal sampling (DESIGN.md). `n == 1` gives frame 0; `n == 0` nothing.
    pub fn sample_indices(&self, n: usize) -> Vec<usize> {
        let f = self.frames;
        match n {
            0 => Vec::new(),
            1 => vec![0],
            _ => (0..n).map(|i| ((i * (f - 1)) as f64 / (n - 1) as f64).round() as usize).collect(),
        }
    }

    fn check_index(&self, i: usize) -> Result<()> {
        if i >= self.frames {
            return Err(Error::config(format!(
                "frame {i} is out of range: the clip has {} frames (0..{})",
                self.frames,
                self.frames - 1
            )));
        }
        Ok(())
    }

    /// Both arms' joint angles at frame `i` (phase of the gesture, amplitude, tremor applied).
    /// Frames past the end hold the last pose.
    pub fn pose_at_frame(&self, i: usize) -> Keyframe {
        let t_s = self.time_of(i);
        let phase = (t_s - self.variation.lead_in_s) / self.motion_s;
        let mut k = self.performed.pose_at(phase);
        let tremor = self.variation.tremor(t_s);
        let shake = |p: &ArmPose, off: &[f64]| {
            let mut a = p.angles();
            for (x, d) in a.iter_mut().zip(off) {
                *x += d;
            }
            ArmPose::from_angles(a, p.hand).clamped()
        };
        k.left = shake(&k.left, &tremor[..5]);
        k.right = shake(&k.right, &tremor[5..]);
        k
    }

    /// The solved body at frame `i`, with the camera of the native frame size.
    pub fn body_at_frame(&self, i: usize) -> Body {
        let k = self.pose_at_frame(i);
        let p = &self.performer;
        let (w, h) = (self.config.width as f64, self.config.height as f64);
        let t_s = self.time_of(i);
        let v = &self.variation;
        let sway = v.sway * (std::f64::consts::TAU * v.sway_hz * t_s + v.sway_phase).sin();
        // Framing: the shoulders at 60% of the height and 0.82 frame heights per metre, so that a
        // hand raised straight up stays in the frame and the waist is just below it.
        let camera = Camera {
            cx: w * (0.5 + p.offset_x + sway),
            cy: h * (0.6 + p.offset_y),
            px_per_m: 0.82 * h * p.scale,
            distance: 3.0,
        };
        let sw = p.shoulder_half_width;
        let left = skeleton::solve_arm(Side::Left, &k.left, [sw, 0.0, 0.0], &p.arm);
        let right = skeleton::solve_arm(Side::Right, &k.right, [-sw, 0.0, 0.0], &p.arm);
        let head = [0.0, p.neck + 0.5 * p.head_size.1 - 0.02, 0.0];
        Body { left, right, head, hands: [k.left.hand, k.right.hand], camera }
    }

    /// Frame `i` as RGB at the native size. Allocates a renderer: for many frames, keep a
    /// [`FrameRenderer`] instead.
    pub fn render_rgb(&self, i: usize) -> Result<RgbFrame> {
        let mut r = FrameRenderer::new(self.config.width, self.config.height)?;
        let mut out = RgbFrame::new(self.config.width, self.config.height);
        r.render_rgb(self, i, &mut out)?;
        Ok(out)
    }

    /// Frame `i` as gray at `width x height`, drawn directly at that size (the native scene
    /// scaled). Allocates a renderer: for many frames, keep a [`FrameRenderer`] instead.
    pub fn render_gray(&self, i: usize, width: usize, height: usize) -> Result<GrayFrame> {
        let mut r = FrameRenderer::new(width, height)?;
        let mut out = GrayFrame::new(width, height);
        r.render_gray(self, i, &mut out)?;
        Ok(out)
    }
}

/// A ChaCha stream from a seed, text tags and numbers, through a fixed FNV-1a hash (std's hasher
/// is not promised to be stable across Rust releases, and datasets must be reproducible).
pub(crate) fn seeded_rng(seed: u64, tags: &[&str], nums: &[u64]) -> ChaCha8Rng {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(PRIME);
        }
        // A separator, so that ("AB", "C") and ("A", "BC") differ.
        h ^= 0xff;
        h = h.wrapping_mul(PRIME);
    };
    eat(&seed.to_le_bytes());
    for t in tags {
        eat(t.as_bytes());
    }
    for n in nums {
        eat(&n.to_le_bytes());
    }
    ChaCha8Rng::seed_from_u64(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn seeds_are_separated() {
        let a: u64 = seeded_rng(1, &["AB", "C"], &[]).random();
        let b: u64 = seeded_rng(1, &["A", "BC"], &[]).random();
        let c: u64 = seeded_rng(1, &["AB", "C"], &[]).random();
        assert_ne!(a, b);
        assert_eq!(a, c);
    }

    #[test]
    fn sample_indices_follow_the_convention() {
        let lex = crate::lexicon::Lexicon::builtin();
        let clip = render_clip(
            lex.get("ARISE").unwrap(),
            &Performer::new(0, 0),
            &SampleVariation::neutral(),
            &RenderConfig::default(),
        )
        .unwrap();
        let f = clip.frame_count();
        let idx = clip.sample_indices(30);
        assert_eq!(idx.len(), 30);
        assert_eq!(idx[0], 0);
        assert_eq!(idx[29], f - 1);
        assert!(idx.windows(2).all(|w| w[0] <= w[1]));
        assert!(clip.render_gray(f, 32, 32).is_err());
        let bad = RenderConfig { fps: 0.0, ..RenderConfig::default() };
        assert!(
            render_clip(lex.get("ARISE").unwrap(), &Performer::new(0, 0), &SampleVariation::neutral(), &bad)
                .is_err()
        );
    }
}
