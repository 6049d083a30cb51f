//! Movements that are no sign, for continuous streams: fidgeting, scratching the head, and a hand
//! passing in front of the camera. The first two are arm motions like a sign's (keyframes from
//! rest to rest, so the renderer draws them as it draws signs); the third leaves the performer at
//! rest and draws someone else's hand crossing the frame.

use rand::Rng;

use super::Clip;
use crate::RgbFrame;
use crate::lexicon::{ArmPose, Gesture, HandShape, Keyframe};

/// A kind of non-sign movement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distractor {
    /// Small restless movements of one forearm near the hip.
    Fidget,
    /// A hand raised to the side of the head, rubbing.
    Scratch,
    /// Another person's hand crossing the frame while the performer rests.
    Passing,
}

impl Distractor {
    /// All kinds, for drawing one at random.
    pub const ALL: [Distractor; 3] = [Distractor::Fidget, Distractor::Scratch, Distractor::Passing];

    /// The arm motion of this movement, as a gesture (rest to rest) of `duration_s` seconds;
    /// `right` picks the arm. A passing hand keeps both arms at rest.
    pub fn gesture(self, duration_s: f64, right: bool, rng: &mut impl Rng) -> Gesture {
        let rest = ArmPose::REST;
        let key = |t: f64, pose: ArmPose| {
            let (l, r) = if right { (rest, pose) } else { (pose, rest) };
            Keyframe { t, left: l, right: r }
        };
        let mut j = |lo: f64, hi: f64| rng.random_range(lo..=hi);
        let keyframes = match self {
            Distractor::Fidget => {
                let mut ks = vec![key(0.0, rest)];
                for (i, t) in [0.25, 0.5, 0.75].into_iter().enumerate() {
                    let pose = ArmPose {
                        shoulder_pitch: j(68.0, 85.0),
                        shoulder_roll: j(5.0, 20.0),
                        elbow: if i % 2 == 0 { j(30.0, 50.0) } else { j(15.0, 25.0) },
                        wrist: j(-20.0, 20.0),
                        ..rest
                    };
                    ks.push(key(t, pose));
                }
                ks.push(key(1.0, rest));
                ks
            }
            Distractor::Scratch => {
                let up = ArmPose {
                    shoulder_pitch: j(-5.0, 10.0),
                    shoulder_roll: j(35.0, 50.0),
                    shoulder_yaw: j(10.0, 25.0),
                    elbow: j(105.0, 115.0),
                    wrist: 0.0,
                    hand: HandShape::Fist,
                };
                // Rubbing: the forearm swings a little about the elbow as the wrist flicks.
                let rub = |w: f64| ArmPose { wrist: w, elbow: up.elbow - 0.6 * w.abs(), ..up };
                vec![
                    key(0.0, rest),
                    key(0.3, up),
                    key(0.42, rub(25.0)),
                    key(0.54, rub(-20.0)),
                    key(0.66, rub(25.0)),
                    key(0.78, up),
                    key(1.0, rest),
                ]
            }
            Distractor::Passing => vec![key(0.0, rest), key(1.0, rest)],
        };
        let name = match self {
            Distractor::Fidget => "FIDGET",
            Distractor::Scratch => "SCRATCH",
            Distractor::Passing => "PASSING",
        };
        Gesture { name: name.into(), description: String::new(), duration_s, keyframes }
    }
}

/// A non-sign movement ready to render: its arm motion and, for a passing hand, the hand.
#[derive(Clone, Debug)]
pub struct NonSign {
    /// The performer's arm motion (both arms at rest for a passing hand).
    pub gesture: Gesture,
    /// The hand that crosses the frame, for [`Distractor::Passing`].
    pub passing: Option<PassingHand>,
}

impl NonSign {
    /// A random movement of `kind`, 1.2-2.2 s long, of a random arm.
    pub fn random(kind: Distractor, rng: &mut impl Rng) -> NonSign {
        let duration = rng.random_range(1.2..=2.2);
        let passing = (kind == Distractor::Passing).then(|| PassingHand::random(rng));
        let right = rng.random_bool(0.5);
        NonSign { gesture: kind.gesture(duration, right, rng), passing }
    }
}

/// A hand and forearm entering from one side, crossing the frame at a height and leaving.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassingHand {
    /// Vertical position, as a fraction of the frame height.
    pub y: f64,
    /// From the left edge to the right (else the other way).
    pub left_to_right: bool,
    /// Skin colour.
    pub skin: [u8; 3],
}

impl PassingHand {
    /// A random crossing.
    pub fn random(rng: &mut impl Rng) -> PassingHand {
        let tone = rng.random_range(0.55..=1.0);
        let skin = [(225.0 * tone) as u8, (170.0 * tone) as u8, (135.0 * tone) as u8];
        PassingHand { y: rng.random_range(0.25..=0.7), left_to_right: rng.random_bool(0.5), skin }
    }

    /// Draws the hand at phase `s` in [0, 1] of its crossing (0 and 1: just outside the frame).
    pub fn draw(&self, frame: &mut RgbFrame, s: f64) {
        let (w, h) = (frame.width as f64, frame.height as f64);
        let r = 0.09 * h;
        let arm_len = 0.6 * w;
        // The hand's centre travels from just outside one edge until the forearm trailing behind
        // it has left by the other.
        let travel = -1.2 * r + s.clamp(0.0, 1.0) * (w + arm_len + 2.4 * r);
        let cx = if self.left_to_right { travel } else { w - travel };
        let cy = self.y * h;
        let back = if self.left_to_right { -1.0 } else { 1.0 };
        // Drawn by the exact test at each pixel's centre (not a path rasteriser's curve
        // approximation), which keeps the recorded streams, and the figures measured on them,
        // the same pixel for pixel.
        let w = frame.width;
        for (i, px) in frame.data.chunks_exact_mut(3).enumerate() {
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let (dx, dy) = (x - cx, y - cy);
            let hand = (dx / (1.2 * r)).powi(2) + (dy / r).powi(2) <= 1.0;
            // The forearm: a band of 0.7 r either side of the hand's row, behind the hand.
            let arm = dy.abs() <= 0.7 * r && (0.0..=arm_len).contains(&(dx * back));
            if hand || arm {
                px.copy_from_slice(&self.skin);
            }
        }
    }
}

impl PassingHand {
    /// Draws the hand over frame `k` of `clip`, at its phase of the clip's movement (nothing
    /// before or after it).
    pub fn draw_over(&self, clip: &Clip, k: usize, frame: &mut RgbFrame) {
        let phase = (clip.time_of(k) - clip.variation().lead_in_s) / clip.motion_s;
        if (0.0..=1.0).contains(&phase) {
            self.draw(frame, phase);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn movements_are_valid_gestures_and_the_hand_crosses() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for d in Distractor::ALL {
            for right in [false, true] {
                d.gesture(1.5, right, &mut rng).validate().unwrap();
            }
        }
        let hand = PassingHand { y: 0.5, left_to_right: true, skin: [200, 150, 120] };
        let lit = |s: f64| {
            let mut f = RgbFrame::new(64, 48);
            hand.draw(&mut f, s);
            f.data.chunks_exact(3).filter(|p| p[0] == 200).count()
        };
        // Outside at both ends, across the middle of the frame half-way.
        assert_eq!((lit(0.0), lit(1.0)), (0, 0));
        assert!(lit(0.4) > 200, "{}", lit(0.4));
    }
}
