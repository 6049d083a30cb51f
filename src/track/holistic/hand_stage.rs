//! The holistic tracker's second stage: both hands from the body. Each hand is found from its
//! pose landmarks (wrist, pinky, index) by the re-crop model, then followed from its own last
//! landmarks while it stays where the pose puts it; where neither finds it, the palm detector
//! may look over the whole frame ([`HolisticOptions::palm_fallback`]).

use super::HolisticModels;
use super::options::HolisticOptions;
use super::pose_landmarks::Pose;
use super::pose_stage::body_of;
use super::recrop::RecropModel;
use super::roi::{follows_pose, hand_search_rect, keeps_tracking};
use crate::Result;
use crate::frame::RgbFrame;
use crate::track::body::{BodyFrame, BodyHand, Side, below_shoulders, pose};
use crate::track::learned::rect::{Rect, Transform};
use crate::track::learned::{Hand, LandmarkModel, Palm, PalmDetector, PalmOptions};

/// What the tracker found in one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HolisticFrame {
    /// The body and hands, as the sign features read them.
    pub body: BodyFrame,
    /// The hands as the landmark model gave them (their crop, depth, handedness score), left
    /// then right.
    pub hands: [Option<Hand>; 2],
}

impl HolisticFrame {
    /// The hand of `side`, when found.
    pub fn hand(&self, side: Side) -> Option<&Hand> {
        self.hands[side_index(side)].as_ref()
    }
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// A hand followed from frame to frame: the crop made from its last landmarks, and its wrist.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Followed {
    rect: Rect,
    wrist: [f32; 2],
    landmarks: [[f32; 2]; 21],
}

/// The re-crop, hand landmark and (when asked for) palm models, and each hand followed from the
/// last frame.
#[derive(Debug)]
pub(crate) struct HandStage {
    recrop: RecropModel,
    hand: LandmarkModel,
    palm: Option<PalmDetector>,
    opts: HolisticOptions,
    followed: [Option<Followed>; 2],
    pub(super) recrop_runs: usize,
    pub(super) landmark_runs: usize,
    pub(super) palm_runs: usize,
}

impl HandStage {
    /// The hand models of `models`, planned (the palm detector only for the fallback).
    pub(super) fn new(models: &HolisticModels, opts: HolisticOptions) -> Result<HandStage> {
        Ok(HandStage {
            recrop: RecropModel::load(&models.hand_recrop)?,
            hand: LandmarkModel::load(&models.hand_landmark)?,
            palm: match opts.palm_fallback {
                true => Some(PalmDetector::load(&models.palm_detection, PalmOptions::default())?),
                false => None,
            },
            opts,
            followed: [None, None],
            recrop_runs: 0,
            landmark_runs: 0,
            palm_runs: 0,
        })
    }

    /// Forgets the followed hands.
    pub(super) fn reset(&mut self) {
        self.followed = [None, None];
    }

    /// Both hands in `frame` from its `pose` (none without one), followed from the last frame's.
    pub(crate) fn hands_with(
        &mut self,
        frame: &RgbFrame,
        pose: Option<&Pose>,
        track: bool,
    ) -> Result<HolisticFrame> {
        frame.check("holistic tracker")?;
        let Some(pose) = pose else {
            self.followed = [None, None];
            return Ok(HolisticFrame::default());
        };
        let mut out = HolisticFrame { body: body_of(pose), hands: [None, None] };
        let mut found = [
            self.find_hand(frame, pose, Side::Left, track)?,
            self.find_hand(frame, pose, Side::Right, track)?,
        ];
        // The palm detector's palms in this frame, once it has run on it.
        let mut palms = None;
        for (side, other) in [(Side::Left, Side::Right), (Side::Right, Side::Left)] {
            let k = side_index(side);
            if found[k].is_none() {
                let other = found[side_index(other)].as_ref();
                found[k] = self.hand_by_palm(frame, pose, side, other, &mut palms, track)?;
            }
        }
        for (side, hand) in [Side::Left, Side::Right].into_iter().zip(found) {
            let k = side_index(side);
            self.followed[k] = hand.as_ref().and_then(|h| {
                let rect = Rect::around_landmarks(&h.points).transformed(&Transform::LANDMARKS_TO_HAND);
                rect.is_valid().then_some(Followed { rect, wrist: h.points[0], landmarks: h.points })
            });
            let body_hand = hand.as_ref().map(|h| BodyHand {
                landmarks: h.points.to_vec(),
                world: h.world.to_vec(),
                score: h.presence,
            });
            match side {
                Side::Left => out.body.left = body_hand,
                Side::Right => out.body.right = body_hand,
            }
            out.hands[k] = hand;
        }
        Ok(out)
    }

    /// The hand of `side`: followed from its last landmarks while they agree with the pose,
    /// else found by the re-crop model in the region the pose's hand points give.
    fn find_hand(&mut self, frame: &RgbFrame, pose: &Pose, side: Side, track: bool) -> Result<Option<Hand>> {
        let (w, p, i) = match side {
            Side::Left => (pose::LEFT_WRIST, pose::LEFT_PINKY, pose::LEFT_INDEX),
            Side::Right => (pose::RIGHT_WRIST, pose::RIGHT_PINKY, pose::RIGHT_INDEX),
        };
        if pose.visibility[w] < self.opts.min_wrist_visibility {
            return Ok(None);
        }
        let (wrist, pinky, index) = (pose.points[w], pose.points[p], pose.points[i]);
        if self.rests(pose, wrist, track) {
            return Ok(None);
        }
        let search = hand_search_rect(wrist, pinky, index);
        let followed = self.followed[side_index(side)].filter(|_| track);
        let mut recropped = None;
        let (rect, from_followed) = match followed {
            Some(f) if self.opts.recrop_every_frame => {
                recropped = self.recrop_rect(frame, &search)?;
                match recropped {
                    Some(r) if keeps_tracking(&f.rect, &f.landmarks, &r) => (Some(f.rect), true),
                    other => (other, false),
                }
            }
            Some(f) if follows_pose(&f.rect, f.wrist, wrist, pinky, index) => (Some(f.rect), true),
            _ => (self.recrop_rect(frame, &search)?, false),
        };
        let Some(rect) = rect else { return Ok(None) };
        if let Some(hand) = self.hand_in(frame, &rect)? {
            return Ok(Some(hand));
        }
        // The followed crop lost the hand: the re-crop model looks for it in this frame still.
        if from_followed {
            let again = match recropped {
                Some(r) => Some(r),
                None => self.recrop_rect(frame, &search)?,
            };
            if let Some(rect) = again {
                return self.hand_in(frame, &rect);
            }
        }
        Ok(None)
    }

    /// In a video, a hand whose pose wrist lies on or below the rest line rests and is not
    /// looked for.
    fn rests(&self, pose: &Pose, wrist: [f32; 2], track: bool) -> bool {
        self.opts
            .rest_line
            .filter(|_| track)
            .is_some_and(|line| below_shoulders(&pose.points, wrist).is_some_and(|d| d >= f64::from(line)))
    }

    /// With the palm fallback, the hand of `side` where the pose's crop found none: of the palm
    /// detector's palms in this frame (`palms`, filled by the first call), the one nearest the
    /// side's pose wrist, within a shoulder width of it and nearer it than the other wrist,
    /// unless its hand is the `other` side's again.
    fn hand_by_palm(
        &mut self,
        frame: &RgbFrame,
        pose: &Pose,
        side: Side,
        other: Option<&Hand>,
        palms: &mut Option<Vec<Palm>>,
        track: bool,
    ) -> Result<Option<Hand>> {
        if self.palm.is_none() {
            return Ok(None);
        }
        let (own, theirs) = match side {
            Side::Left => (pose::LEFT_WRIST, pose::RIGHT_WRIST),
            Side::Right => (pose::RIGHT_WRIST, pose::LEFT_WRIST),
        };
        let wrist = pose.points[own];
        if self.rests(pose, wrist, track) {
            return Ok(None);
        }
        let shoulders = distance(pose.points[pose::LEFT_SHOULDER], pose.points[pose::RIGHT_SHOULDER]);
        if !(shoulders.is_finite() && shoulders > 0.0) {
            return Ok(None);
        }
        let palms = match palms {
            Some(palms) => palms,
            None => {
                let Some(detector) = self.palm.as_mut() else { return Ok(None) };
                self.palm_runs += 1;
                palms.insert(detector.detect(frame)?)
            }
        };
        let nearest = palms
            .iter()
            .map(|p| (distance(p.keypoints[0], wrist), p))
            .filter(|&(d, p)| d <= shoulders && d < distance(p.keypoints[0], pose.points[theirs]))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p)| p.hand_rect());
        let Some(rect) = nearest.filter(Rect::is_valid) else { return Ok(None) };
        let Some(hand) = self.hand_in(frame, &rect)? else { return Ok(None) };
        // The palm of a hand the other side already has: the same hand twice.
        let size = distance(hand.points[0], hand.points[9]);
        if other.is_some_and(|o| distance(centroid(&o.points), centroid(&hand.points)) < 0.5 * size) {
            return Ok(None);
        }
        Ok(Some(hand))
    }

    fn recrop_rect(&mut self, frame: &RgbFrame, search: &Rect) -> Result<Option<Rect>> {
        if !search.is_valid() {
            return Ok(None);
        }
        self.recrop_runs += 1;
        self.recrop.hand_rect(frame, search)
    }

    fn hand_in(&mut self, frame: &RgbFrame, rect: &Rect) -> Result<Option<Hand>> {
        self.landmark_runs += 1;
        let hand = self.hand.run(frame, rect)?;
        Ok((hand.presence >= self.opts.min_hand_presence).then_some(hand))
    }
}

fn distance(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn centroid(points: &[[f32; 2]]) -> [f32; 2] {
    let n = points.len().max(1) as f32;
    let (x, y) = points.iter().fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    [x / n, y / n]
}
