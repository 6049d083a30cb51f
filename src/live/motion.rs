//! The cheap per-frame cue the engine segments on, computed on a small gray working frame: the
//! share of pixels that changed over the last `lag` seconds (is something moving?) and the share
//! that differ from a running rest background (is the scene back where it started?).
//!
//! The change is measured against the frame about `lag` seconds back rather than the previous
//! frame, so that one setting means the same movement at 15 fps and at 60 fps (a frame-to-frame
//! difference halves when the rate doubles).
//!
//! Both comparisons first take out the overall brightness change between the two images (a
//! camera's auto-exposure, a flickering light): the gain is the ratio of their sums over the
//! pixels that did not change much, so that a moving arm does not bias it. The rest background is
//! an exponential running mean the engine updates only while nothing moves; no stage keeps the
//! whole stream.

use std::collections::VecDeque;

/// What one frame shows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cue {
    /// Share (0..=1) of the working pixels that changed over the lag.
    pub motion: f64,
    /// Share of the working pixels that differ from the rest background.
    pub away: f64,
    /// Share of the working pixels that changed since the previous frame, whatever the lag: a
    /// cut changes most of them at once, where a fast hand measured over the lag may too.
    pub jump: f64,
}

/// The running frame difference and rest background of one stream.
#[derive(Clone, Debug)]
pub struct MotionCue {
    threshold: f32,
    lag: f64,
    // Recent frames with their times, oldest first, spanning a little more than `lag`.
    past: VecDeque<(f64, Vec<f32>)>,
    scene: Scene,
    last_t: f64,
    started: bool,
}

impl MotionCue {
    /// A cue for working frames of `size`, a pixel counting as changed beyond `threshold` levels
    /// over `lag` seconds.
    pub fn new(size: (usize, usize), threshold: f64, lag: f64) -> MotionCue {
        let n = size.0 * size.1;
        MotionCue {
            threshold: threshold as f32,
            lag: lag.max(0.0),
            past: VecDeque::new(),
            scene: Scene::new(n),
            last_t: 0.0,
            started: false,
        }
    }

    /// Measures the working frame taken at `t` seconds (`size.0 * size.1` gray bytes; times
    /// increase). The first frame moves nothing and becomes the rest background.
    pub fn measure(&mut self, gray: &[u8], t: f64) -> Cue {
        debug_assert_eq!(gray.len(), self.scene.current.len());
        if self.started {
            // Keep the frame just measured; reuse the storage of one that is no longer needed.
            let mut keep = match self.past.front() {
                Some(&(t0, _)) if self.past.len() > 1 && t0 < t - 2.0 * self.lag => {
                    self.past.pop_front().map(|p| p.1).unwrap_or_default()
                }
                _ => Vec::with_capacity(self.scene.current.len()),
            };
            keep.clear();
            keep.extend_from_slice(&self.scene.current);
            self.past.push_back((self.last_t, keep));
        }
        self.scene.load(gray);
        self.last_t = t;
        if !self.started {
            self.started = true;
            self.scene.reset_rest();
            return Cue::default();
        }
        // The kept frame nearest `lag` seconds back (the previous one at the least).
        let target = t - self.lag;
        let reference = self
            .past
            .iter()
            .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
            .map(|p| &p.1)
            .expect("a frame was kept above");
        let motion = changed_share(&self.scene.current, reference, self.threshold);
        let previous = &self.past.back().expect("a frame was kept above").1;
        let jump = if std::ptr::eq(previous, reference) {
            motion
        } else {
            changed_share(&self.scene.current, previous, self.threshold)
        };
        Cue { motion, away: changed_share(&self.scene.current, &self.scene.rest, self.threshold), jump }
    }

    /// The last frame measured was a cut: forget the frames before it, so that the change over
    /// the lag is not measured across the cut (it would read as motion for a lag longer).
    pub fn cut(&mut self) {
        self.past.clear();
    }

    /// Moves the rest background towards the last measured frame by `alpha` (0..=1).
    pub fn learn_rest(&mut self, alpha: f64) {
        self.scene.learn_rest(alpha);
    }

    /// Makes the last measured frame the rest background.
    pub fn reset_rest(&mut self) {
        self.scene.reset_rest();
    }
}

/// The last frame, as floats, and the running rest background it is compared with: the motion
/// cue's and the glimpse's, each at its own size.
#[derive(Clone, Debug)]
pub(super) struct Scene {
    /// The last frame loaded.
    pub current: Vec<f32>,
    /// The exponential running mean of the still frames.
    pub rest: Vec<f32>,
}

impl Scene {
    /// A scene of `n` pixels, all 0.
    pub fn new(n: usize) -> Scene {
        Scene { current: vec![0.0; n], rest: vec![0.0; n] }
    }

    /// Makes `gray` (as many bytes as pixels) the current frame.
    pub fn load(&mut self, gray: &[u8]) {
        for (c, &g) in self.current.iter_mut().zip(gray) {
            *c = g as f32;
        }
    }

    /// Moves the rest background towards the current frame by `alpha` (0..=1).
    pub fn learn_rest(&mut self, alpha: f64) {
        let a = alpha.clamp(0.0, 1.0) as f32;
        for (r, &c) in self.rest.iter_mut().zip(&self.current) {
            *r += a * (c - *r);
        }
    }

    /// Makes the current frame the rest background.
    pub fn reset_rest(&mut self) {
        self.rest.copy_from_slice(&self.current);
    }
}

/// Share of pixels where `a` and `b`, after the gain between them, differ by more than `t`.
fn changed_share(a: &[f32], b: &[f32], t: f32) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    let g = gain(a, b, t);
    let changed = a.iter().zip(b).filter(|&(&x, &y)| (x - g * y).abs() > t).count();
    changed as f64 / a.len() as f64
}

/// The overall brightness gain from `b` to `a`: the ratio of their sums over the pixels that do
/// not differ by more than `t` after a first, global estimate (so that a moving arm does not bias
/// it), within 0.67..=1.5.
pub(super) fn gain(a: &[f32], b: &[f32], t: f32) -> f32 {
    let gain = |mask: Option<f32>| -> f32 {
        let (mut sa, mut sb) = (0.0f64, 0.0f64);
        for (&x, &y) in a.iter().zip(b) {
            if mask.is_none_or(|g| (x - g * y).abs() <= t) {
                sa += x as f64;
                sb += y as f64;
            }
        }
        // Near-black images have no meaningful gain; exposure changes stay within 1.5x a frame.
        if sb < 1.0 || sa < 1.0 { 1.0 } else { ((sa / sb) as f32).clamp(0.67, 1.5) }
    };
    gain(Some(gain(None)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: usize, h: usize, base: u8, square: Option<(usize, usize)>) -> Vec<u8> {
        let mut f = vec![base; w * h];
        if let Some((x0, y0)) = square {
            for y in y0..y0 + 4 {
                for x in x0..x0 + 4 {
                    f[y * w + x] = 200;
                }
            }
        }
        f
    }

    #[test]
    fn motion_and_away_follow_a_moving_square() {
        let mut cue = MotionCue::new((20, 10), 12.0, 0.1);
        assert_eq!(cue.measure(&frame(20, 10, 40, None), 0.0), Cue::default());
        let c = cue.measure(&frame(20, 10, 40, Some((2, 2))), 0.1);
        assert!((c.motion - 16.0 / 200.0).abs() < 1e-9 && (c.away - 16.0 / 200.0).abs() < 1e-9, "{c:?}");
        let c = cue.measure(&frame(20, 10, 40, Some((10, 2))), 0.2);
        assert!((c.motion - 32.0 / 200.0).abs() < 1e-9, "{c:?}");
        // Still again, but away from the rest background until it is learned.
        let c = cue.measure(&frame(20, 10, 40, Some((10, 2))), 0.3);
        assert_eq!(c.motion, 0.0);
        assert!(c.away > 0.0);
        cue.reset_rest();
        assert_eq!(cue.measure(&frame(20, 10, 40, Some((10, 2))), 0.4).away, 0.0);

        // At twice the rate the change is measured over two frames: the same lag.
        let mut cue = MotionCue::new((20, 10), 12.0, 0.1);
        cue.measure(&frame(20, 10, 40, None), 0.0);
        cue.measure(&frame(20, 10, 40, Some((2, 2))), 0.05);
        let c = cue.measure(&frame(20, 10, 40, Some((10, 2))), 0.1);
        assert!((c.motion - 16.0 / 200.0).abs() < 1e-9, "{c:?}");
        assert!(cue.past.len() <= 4);
    }

    #[test]
    fn a_cut_jumps_once_and_is_not_motion_for_a_lag_after() {
        let mut cue = MotionCue::new((20, 10), 12.0, 0.2);
        for k in 0..10 {
            cue.measure(&frame(20, 10, 40, None), k as f64 / 30.0);
        }
        // Another scene: everything changes at once ...
        let c = cue.measure(&frame(20, 10, 160, Some((2, 2))), 10.0 / 30.0);
        assert!(c.jump > 0.9 && c.motion > 0.9, "{c:?}");
        cue.cut();
        // ... and the still frames after it move nothing, though the lag reaches back past it.
        for k in 11..16 {
            let c = cue.measure(&frame(20, 10, 160, Some((2, 2))), k as f64 / 30.0);
            assert_eq!((c.motion, c.jump), (0.0, 0.0), "{k}: {c:?}");
        }
        // Without the cut, the lag would still see the old scene.
        let mut cue = MotionCue::new((20, 10), 12.0, 0.2);
        for k in 0..10 {
            cue.measure(&frame(20, 10, 40, None), k as f64 / 30.0);
        }
        cue.measure(&frame(20, 10, 160, Some((2, 2))), 10.0 / 30.0);
        let c = cue.measure(&frame(20, 10, 160, Some((2, 2))), 11.0 / 30.0);
        assert!(c.motion > 0.9 && c.jump == 0.0, "{c:?}");
    }

    #[test]
    fn a_brightness_change_is_no_motion() {
        let mut cue = MotionCue::new((16, 16), 12.0, 0.1);
        let textured = |gain: f32| -> Vec<u8> {
            (0..256).map(|i| ((40 + (i * 37) % 160) as f32 * gain).min(255.0) as u8).collect()
        };
        cue.measure(&textured(1.0), 0.0);
        let c = cue.measure(&textured(1.12), 0.1);
        assert_eq!(c.motion, 0.0, "{c:?}");
        assert_eq!(c.away, 0.0, "{c:?}");
        // Learning the rest background moves it part of the way.
        let mut cue = MotionCue::new((2, 1), 12.0, 0.1);
        cue.measure(&[0, 0], 0.0);
        cue.measure(&[100, 100], 0.1);
        cue.learn_rest(0.5);
        assert_eq!(cue.scene.rest, vec![50.0, 50.0]);
    }
}
