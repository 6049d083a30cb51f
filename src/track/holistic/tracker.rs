//! Frame-to-frame tracking of a body and both hands, as MediaPipe's Holistic graph does it: the
//! pose detector only while no body is tracked, the pose's auxiliary landmarks placing the next
//! frame's crop; each hand found from its pose landmarks (wrist, pinky, index) by the re-crop
//! model and then followed from its own last landmarks while it stays where the pose puts it.

use super::HolisticModels;
use super::pose_detect::PoseDetector;
use super::pose_landmarks::{AUX_CENTRE, AUX_SCALE, Pose, PoseLandmarkModel};
use super::recrop::RecropModel;
use super::roi::{follows_pose, hand_search_rect, keeps_tracking, pose_rect};
use crate::frame::RgbFrame;
use crate::track::body::{BodyFrame, BodyHand, Side, below_shoulders, pose};
use crate::track::learned::rect::{Rect, Transform};
use crate::track::learned::{Hand, LandmarkModel, Palm, PalmDetector, PalmOptions};
use crate::{Error, Result};

/// Settings of the holistic tracker (MediaPipe Holistic's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HolisticOptions {
    /// Lowest pose presence that keeps a body (0.5).
    pub min_pose_presence: f32,
    /// Lowest visibility of a pose wrist for its hand to be looked for (0.1).
    pub min_wrist_visibility: f32,
    /// Lowest hand presence that keeps a hand (0.5).
    pub min_hand_presence: f32,
    /// In a video, a hand whose pose wrist lies this many shoulder widths or more below the
    /// shoulders rests (in the lap, on a table) and is not looked for (1.0; `None` looks for
    /// every hand, as MediaPipe does). The sign features read a hand below 0.85 as resting
    /// anyway, so this saves the hand models' runs on resting hands and changes no sign.
    pub rest_line: Option<f32>,
    /// Run the re-crop model on every frame and keep a followed hand's crop only when it agrees
    /// with the re-crop's, as MediaPipe's `RoiTrackingCalculator` does; off (the default), a
    /// followed hand is checked against its pose landmarks alone and the re-crop model runs only
    /// when the hand is lost.
    pub recrop_every_frame: bool,
    /// Where the pose's crop finds no hand, look for it with the palm detector over the whole
    /// frame (once a frame at most) and keep the palm nearest that side's pose wrist: a hand
    /// moving fast, or pressed to the other, that the pose's wrist point does not lead to.
    /// MediaPipe's Holistic has no such fallback.
    pub palm_fallback: bool,
}

impl Default for HolisticOptions {
    fn default() -> Self {
        HolisticOptions {
            min_pose_presence: 0.5,
            min_wrist_visibility: 0.1,
            min_hand_presence: 0.5,
            rest_line: Some(1.0),
            recrop_every_frame: false,
            palm_fallback: false,
        }
    }
}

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

/// How many times each model has run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HolisticRuns {
    pub pose_detector: usize,
    pub pose_landmarks: usize,
    pub recrop: usize,
    pub hand_landmarks: usize,
    pub palm_detector: usize,
}

/// The holistic tracker: the four models planned once, and what is carried between frames. Its
/// two stages (the body, then the hands from the body) keep their own state, so that a clip's
/// poses can be tracked on one thread while its hands follow on another ([`super::clip`]).
#[derive(Debug)]
pub struct HolisticTracker {
    body: PoseStage,
    hands: HandStage,
}

/// The pose detector and landmark model, and the crop carried to the next frame.
#[derive(Debug)]
pub(crate) struct PoseStage {
    detector: PoseDetector,
    pose: PoseLandmarkModel,
    min_presence: f32,
    next_pose: Option<Rect>,
    detector_runs: usize,
    landmark_runs: usize,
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
    /// The palm detector's palms in this frame, once it has run on it.
    palms: Option<Vec<Palm>>,
    recrop_runs: usize,
    landmark_runs: usize,
    palm_runs: usize,
}

impl HolisticOptions {
    /// Checks every setting; the message names the bad one.
    fn check(&self) -> Result<()> {
        for (name, v) in [
            ("min_pose_presence", self.min_pose_presence),
            ("min_wrist_visibility", self.min_wrist_visibility),
            ("min_hand_presence", self.min_hand_presence),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::config(format!("holistic tracker: {name} = {v} is not in 0..=1")));
            }
        }
        if let Some(line) = self.rest_line.filter(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::config(format!(
                "holistic tracker: rest_line = {line} shoulder widths: give a number above 0 (1.0 is usual)"
            )));
        }
        Ok(())
    }
}

impl HolisticTracker {
    /// Loads and plans the four models.
    pub fn new(models: &HolisticModels, opts: HolisticOptions) -> Result<HolisticTracker> {
        Ok(HolisticTracker {
            // Checks `opts` first.
            body: PoseStage::new(models, &opts)?,
            hands: HandStage {
                recrop: RecropModel::load(&models.hand_recrop)?,
                hand: LandmarkModel::load(&models.hand_landmark)?,
                palm: match opts.palm_fallback {
                    true => Some(PalmDetector::load(&models.palm_detection, PalmOptions::default())?),
                    false => None,
                },
                opts,
                followed: [None, None],
                palms: None,
                recrop_runs: 0,
                landmark_runs: 0,
                palm_runs: 0,
            },
        })
    }

    /// The body and hands in the next frame of a video, tracked from the previous call's.
    pub fn process(&mut self, frame: &RgbFrame) -> Result<HolisticFrame> {
        self.run(frame, true)
    }

    /// The body and hands in a still image: the detectors always run, nothing is carried over
    /// (MediaPipe's `static_image_mode`).
    pub fn detect(&mut self, frame: &RgbFrame) -> Result<HolisticFrame> {
        self.reset();
        let found = self.run(frame, false);
        self.reset();
        found
    }

    /// The body alone (no hands) in the next frame of a video, tracked from the previous call's:
    /// what copying the arms needs, at the pose model's cost alone.
    pub fn process_pose(&mut self, frame: &RgbFrame) -> Result<BodyFrame> {
        self.body.process_pose(frame)
    }

    /// Forgets the tracked body and hands (a new video starts).
    pub fn reset(&mut self) {
        self.body.reset();
        self.hands.followed = [None, None];
    }

    /// How many times each model has run.
    pub fn runs(&self) -> HolisticRuns {
        HolisticRuns {
            pose_detector: self.body.detector_runs,
            pose_landmarks: self.body.landmark_runs,
            recrop: self.hands.recrop_runs,
            hand_landmarks: self.hands.landmark_runs,
            palm_detector: self.hands.palm_runs,
        }
    }

    /// The two stages, to be run apart (a clip's poses ahead of its hands).
    pub(crate) fn stages(&mut self) -> (&mut PoseStage, &mut HandStage) {
        (&mut self.body, &mut self.hands)
    }

    fn run(&mut self, frame: &RgbFrame, track: bool) -> Result<HolisticFrame> {
        check_frame(frame)?;
        let pose = self.body.find_pose(frame, track)?;
        self.hands.hands_with(frame, pose.as_ref(), track)
    }
}

impl PoseStage {
    /// The pose models of `models` alone, planned (the body without the hands: what copying the
    /// arms and the live end-of-sign check need); `opts` is checked whole.
    pub(crate) fn new(models: &HolisticModels, opts: &HolisticOptions) -> Result<PoseStage> {
        opts.check()?;
        Ok(PoseStage {
            detector: PoseDetector::load(&models.pose_detection)?,
            pose: PoseLandmarkModel::load(&models.pose_landmark)?,
            min_presence: opts.min_pose_presence,
            next_pose: None,
            detector_runs: 0,
            landmark_runs: 0,
        })
    }

    /// The body alone in the next frame of a video, tracked from the previous call's.
    pub(crate) fn process_pose(&mut self, frame: &RgbFrame) -> Result<BodyFrame> {
        let Some(pose) = self.pose_in(frame)? else {
            return Ok(BodyFrame::default());
        };
        Ok(body_of(&pose))
    }

    /// Forgets the tracked body.
    pub(crate) fn reset(&mut self) {
        self.next_pose = None;
    }

    /// The pose in the next frame of a video, tracked from the last one this found (the
    /// hands' pass, [`HandStage::hands_with`], comes after).
    pub(crate) fn pose_in(&mut self, frame: &RgbFrame) -> Result<Option<Pose>> {
        check_frame(frame)?;
        self.find_pose(frame, true)
    }

    /// The pose in `frame` in the crop `prev`'s auxiliary landmarks place, leaving the tracked
    /// state alone (a frame between two the pose was tracked in).
    pub(crate) fn pose_near(&mut self, frame: &RgbFrame, prev: &Pose) -> Result<Option<Pose>> {
        check_frame(frame)?;
        let rect = pose_rect(prev.points[AUX_CENTRE], prev.points[AUX_SCALE]);
        if !rect.is_valid() {
            return Ok(None);
        }
        self.landmark_runs += 1;
        let pose = self.pose.run(frame, &rect)?;
        Ok((pose.presence >= self.min_presence).then_some(pose))
    }

    /// The pose: in the crop carried from the last frame, else in the detector's.
    fn find_pose(&mut self, frame: &RgbFrame, track: bool) -> Result<Option<Pose>> {
        let rect = match self.next_pose.take().filter(|_| track) {
            Some(rect) => rect,
            None => {
                self.detector_runs += 1;
                let found = self.detector.detect(frame)?;
                match found.first().map(|d| pose_rect(d.keypoints[0], d.keypoints[1])) {
                    Some(rect) if rect.is_valid() => rect,
                    _ => return Ok(None),
                }
            }
        };
        self.landmark_runs += 1;
        let pose = self.pose.run(frame, &rect)?;
        if pose.presence < self.min_presence {
            self.next_pose = None;
            return Ok(None);
        }
        let next = pose_rect(pose.points[AUX_CENTRE], pose.points[AUX_SCALE]);
        self.next_pose = next.is_valid().then_some(next);
        Ok(Some(pose))
    }
}

impl HandStage {
    /// Both hands in `frame` from its `pose` (none without one), followed from the last frame's.
    pub(crate) fn hands_with(
        &mut self,
        frame: &RgbFrame,
        pose: Option<&Pose>,
        track: bool,
    ) -> Result<HolisticFrame> {
        check_frame(frame)?;
        let Some(pose) = pose else {
            self.followed = [None, None];
            return Ok(HolisticFrame::default());
        };
        let mut out = HolisticFrame { body: body_of(pose), hands: [None, None] };
        let mut found = [
            self.find_hand(frame, pose, Side::Left, track)?,
            self.find_hand(frame, pose, Side::Right, track)?,
        ];
        if self.palm.is_some() {
            self.palms = None;
            for (side, other) in [(Side::Left, Side::Right), (Side::Right, Side::Left)] {
                let k = side_index(side);
                if found[k].is_none() {
                    found[k] =
                        self.hand_by_palm(frame, pose, side, found[side_index(other)].as_ref(), track)?;
                }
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
        if let Some(line) = self.opts.rest_line.filter(|_| track)
            && below_shoulders(&pose.points, wrist).is_some_and(|d| d >= f64::from(line))
        {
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

    /// The hand of `side` where the pose's crop found none: of the palm detector's palms, the
    /// one nearest the side's pose wrist, within a shoulder width of it and nearer it than the
    /// other wrist, unless its hand is the `other` side's again.
    fn hand_by_palm(
        &mut self,
        frame: &RgbFrame,
        pose: &Pose,
        side: Side,
        other: Option<&Hand>,
        track: bool,
    ) -> Result<Option<Hand>> {
        let (own, theirs) = match side {
            Side::Left => (pose::LEFT_WRIST, pose::RIGHT_WRIST),
            Side::Right => (pose::RIGHT_WRIST, pose::LEFT_WRIST),
        };
        let wrist = pose.points[own];
        if let Some(line) = self.opts.rest_line.filter(|_| track)
            && below_shoulders(&pose.points, wrist).is_some_and(|d| d >= f64::from(line))
        {
            return Ok(None);
        }
        let shoulders = distance(pose.points[pose::LEFT_SHOULDER], pose.points[pose::RIGHT_SHOULDER]);
        if !(shoulders.is_finite() && shoulders > 0.0) {
            return Ok(None);
        }
        let palms = match (&self.palms, self.palm.as_mut()) {
            (Some(palms), _) => palms,
            (None, Some(detector)) => {
                self.palm_runs += 1;
                self.palms.insert(detector.detect(frame)?)
            }
            (None, None) => return Ok(None),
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

/// The body of a pose, no hands yet.
fn body_of(pose: &Pose) -> BodyFrame {
    BodyFrame {
        pose: pose.pose_points().to_vec(),
        visibility: pose.visibility[..pose.pose_points().len()].to_vec(),
        pose_world: pose.world.clone(),
        left: None,
        right: None,
    }
}

fn check_frame(frame: &RgbFrame) -> Result<()> {
    if frame.width == 0 || frame.height == 0 || frame.data.len() != 3 * frame.width * frame.height {
        return Err(Error::data(format!(
            "holistic tracker: a {}x{} frame of {} bytes is not an RGB image",
            frame.width,
            frame.height,
            frame.data.len()
        )));
    }
    Ok(())
}
