//! What the engine sees in each frame, for a person to look at while it runs: the region that
//! differs from the rest background, as a box (for a sign, every such region: both hands), and
//! for fingertip models that region's topmost point, the fingertip as the classical tracker also
//! takes it (during a movement that the learned or hybrid tracker follows, the engine shows its
//! landmarks' fingertip instead).
//!
//! It is causal and cheap (a small gray frame, one labelling a frame), so it can be drawn on every
//! frame; the path a gesture is recognised on still comes from the model's own tracker over the
//! whole movement. The rest background follows the engine's: learned while nothing moves, reset
//! at a cut.

use super::motion::{Scene, gain};
use crate::track::blob::{Labeller, choose_hand};
use crate::track::fingertip::topmost;

/// Width of the frame a glimpse is taken on, pixels (its height keeps the aspect).
pub const GLIMPSE_WIDTH: usize = 96;

/// Regions smaller than this share of the glimpse frame are noise.
const MIN_AREA: f64 = 0.004;

/// An edge-touching region (an arm entering the view) counts this many times its area.
const EDGE_BONUS: f64 = 2.0;

/// What one frame showed, in coordinates from 0 to 1 of the frame's width and height.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Seen {
    /// The box `[x0, y0, x1, y1]` of the largest region away from the rest background (an
    /// edge-touching one counting double), or for a whole-frame model of all regions.
    pub region: Option<[f64; 4]>,
    /// The region's topmost point `[x, y]` (fingertip models only), or, during a movement the
    /// learned or hybrid tracker follows, the fingertip its hand landmarks found (`followed`).
    pub tip: Option<[f64; 2]>,
    /// True when `tip` is the followed landmarks' fingertip, the one the gesture's path is made
    /// of, rather than the glimpse's topmost point.
    pub followed: bool,
}

/// The running rest background and scratch buffers of one stream's glimpses.
#[derive(Clone, Debug)]
pub struct Glimpse {
    size: (usize, usize),
    threshold: f32,
    scene: Scene,
    mask: Vec<u8>,
    labeller: Labeller,
    started: bool,
}

impl Glimpse {
    /// Glimpses of gray frames of `size`, a pixel counting as away from the rest background beyond
    /// `threshold` levels.
    pub fn new(size: (usize, usize), threshold: f64) -> Glimpse {
        let n = size.0 * size.1;
        Glimpse {
            size,
            threshold: threshold as f32,
            scene: Scene::new(n),
            mask: vec![0; n],
            labeller: Labeller::default(),
            started: false,
        }
    }

    /// Looks at one gray frame (`size.0 * size.1` bytes); `tip` asks for the fingertip too. The
    /// first frame becomes the rest background and shows nothing.
    pub fn see(&mut self, gray: &[u8], tip: bool) -> Seen {
        let (w, h) = self.size;
        debug_assert_eq!(gray.len(), w * h);
        self.scene.load(gray);
        if !self.started {
            self.started = true;
            self.scene.reset_rest();
            return Seen::default();
        }
        let (t, Scene { current, rest }) = (self.threshold, &self.scene);
        let g = gain(current, rest, t);
        for ((m, &c), &r) in self.mask.iter_mut().zip(current).zip(rest) {
            *m = u8::from((c - g * r).abs() > t);
        }
        let min_area = (MIN_AREA * (w * h) as f64).ceil() as usize;
        let blobs = self.labeller.label(&self.mask, w, h);
        let Some(hand) = choose_hand(blobs, min_area, EDGE_BONUS) else { return Seen::default() };
        // A fingertip model follows one hand; a sign is made with both, so its box holds every
        // region that is no speck.
        let [x0, y0, x1, y1] = if tip {
            hand.bbox
        } else {
            blobs.iter().filter(|b| b.area >= min_area).fold(hand.bbox, |[a, b, c, d], r| {
                [a.min(r.bbox[0]), b.min(r.bbox[1]), c.max(r.bbox[2]), d.max(r.bbox[3])]
            })
        };
        let (fw, fh) = (w as f64, h as f64);
        let region = Some([x0 as f64 / fw, y0 as f64 / fh, (x1 + 1) as f64 / fw, (y1 + 1) as f64 / fh]);
        let tip = tip.then(|| {
            let [x, y] = topmost(self.labeller.labels(), w, &hand, 2);
            [(x + 0.5) / fw, (y + 0.5) / fh]
        });
        Seen { region, tip, followed: false }
    }

    /// Moves the rest background towards the last frame seen by `alpha` (0..=1).
    pub fn learn_rest(&mut self, alpha: f64) {
        self.scene.learn_rest(alpha);
    }

    /// Makes the last frame seen the rest background.
    pub fn reset_rest(&mut self) {
        self.scene.reset_rest();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 40x30 frame of level 50 with a bright arm entering from the bottom edge at columns
    /// 18..22, up to row `top`.
    fn arm(top: usize) -> Vec<u8> {
        let mut f = vec![50u8; 40 * 30];
        for y in top..30 {
            for x in 18..22 {
                f[y * 40 + x] = 200;
            }
        }
        f
    }

    #[test]
    fn the_arm_gets_a_box_and_its_top_the_tip() {
        let mut g = Glimpse::new((40, 30), 25.0);
        assert_eq!(g.see(&vec![50; 1200], true), Seen::default());
        let s = g.see(&arm(10), true);
        let r = s.region.expect("the arm is away from the rest background");
        assert_eq!(r, [18.0 / 40.0, 10.0 / 30.0, 22.0 / 40.0, 1.0]);
        let [x, y] = s.tip.expect("a tip was asked for");
        assert!((x - 20.0 / 40.0).abs() < 1e-9 && (y - 11.0 / 30.0).abs() < 1e-9, "{x} {y}");
        // Without the tip asked for, only the box, around every region: here a second arm.
        let mut two = arm(10);
        for y in 20..30 {
            for x in 2..6 {
                two[y * 40 + x] = 200;
            }
        }
        assert_eq!(
            g.see(&two, false),
            Seen { region: Some([2.0 / 40.0, 10.0 / 30.0, 22.0 / 40.0, 1.0]), tip: None, followed: false }
        );
        assert_eq!(g.see(&two, true).region, Some(r));
        // Once the arm is the rest background, nothing is away.
        g.see(&arm(10), true);
        g.reset_rest();
        assert_eq!(g.see(&arm(10), true), Seen::default());
    }

    #[test]
    fn a_brightness_change_or_a_speck_shows_nothing() {
        let mut g = Glimpse::new((40, 30), 25.0);
        let textured: Vec<u8> = (0..1200).map(|i| (40 + (i * 37) % 160) as u8).collect();
        g.see(&textured, true);
        let brighter: Vec<u8> = textured.iter().map(|&v| (v as f32 * 1.12) as u8).collect();
        assert_eq!(g.see(&brighter, true), Seen::default());
        let mut speck = textured.clone();
        speck[600] = 255;
        speck[601] = 255;
        assert_eq!(g.see(&speck, true), Seen::default());
        // Learning moves the rest part of the way: no NaN, a bounded change.
        g.learn_rest(0.5);
        assert!(g.scene.rest.iter().all(|v| v.is_finite()));
    }
}
