//! Teaching from the page: takes of named gestures recorded from the camera, each turned into
//! features as it ends, then a model trained on them. What is taught is chosen before the first
//! take ([`TeachKind`]): signs, whose body and both hands the holistic tracker follows where
//! its models are installed (the sign features, as `mudra train --features sign` trains on
//! videos; else whole frames through System A's pipeline, 30 frames of orientation histograms),
//! or pointing gestures, whose frames a hand tracker follows and whose fingertip path is the
//! feature (as `mudra train --features fingertip` trains on videos). The pointing tracker is the
//! server's choice ([`Teacher::new`]; `mudra serve` picks the hybrid where the hand models are
//! installed, as the command line does) and the taught model keeps it, so that live recognition
//! follows the hand as the takes were followed. A pointing model's live events carry the seen
//! path, which the robot traces.

use std::collections::BTreeMap;

use super::protocol::{TakeKept, Takes, TeachKind, Trained};

use crate::classify::Labelled;
use crate::decision::DEFAULT_REJECTION_K;
use crate::frame::{GrayFrame, RgbFrame};
use crate::model::{Model, TrainedOn};
use crate::pipeline::tracked;
use crate::pipeline::{PipelineConfig, Planned};
use crate::robot::taught::{TakeArms, TaughtMotion, take_arms};
use crate::sequence::Sequence;
use crate::source::resize::Resizer;
use crate::source::rgb_to_gray;
use crate::track::{TrackMethod, TrackerConfig, track_clip};
use crate::{Error, Result};

/// Longest take, frames (8 s at 30 frames a second).
pub const MAX_TAKE_FRAMES: usize = 240;
/// Fewest frames in a take.
pub const MIN_TAKE_FRAMES: usize = 8;
/// Most takes of one gesture, and most gestures.
pub const MAX_TAKES: usize = 20;
/// The width a take's frames are kept at for the learned and hybrid trackers: their hand models
/// resample a crop to 192 or 224 pixels, and at 320 wide the longest take holds 55 MB (the
/// classical tracker's working size, 160 wide, holds a quarter of that).
pub const LEARNED_TAKE_WIDTH: usize = 320;

/// The width a sign take's frames are kept at for the holistic tracker: it finds the hands in
/// the body's crop, where 320 pixels leave a hand a few tens of pixels wide.
pub const HOLISTIC_TAKE_WIDTH: usize = 640;

/// The frames of the take under way.
enum TakeFrames {
    /// Gray at the camera's size (System A's pipeline reads them so).
    Gray(Vec<GrayFrame>),
    /// RGB at the tracker's working size ([`take_size`]), which bounds a take's memory whatever
    /// the camera sends.
    Tracked {
        frames: Vec<RgbFrame>,
        /// The camera's frame size, which the track's coordinates refer to.
        original: (usize, usize),
        /// Stream times of the first and last frame kept, s (for the take's frame rate).
        span: (f64, f64),
        resizer: Box<Resizer>,
    },
}

impl TakeFrames {
    fn len(&self) -> usize {
        match self {
            TakeFrames::Gray(f) => f.len(),
            TakeFrames::Tracked { frames, .. } => frames.len(),
        }
    }
}

/// One take kept: its features and, for a sign the body tracker followed, the arms the robot
/// copied from it (for the sign's own motion).
#[derive(Clone, Debug)]
struct Take {
    sequence: Sequence,
    arms: Option<TakeArms>,
}

/// The takes recorded so far and the model trained on them.
#[derive(Default)]
pub struct Teacher {
    kind: TeachKind,
    /// The tracker of pointing takes (the classical one by default, which needs no files).
    pointing: TrackerConfig,
    /// The tracker of sign takes: the holistic one where its models are installed; `None`
    /// teaches signs as whole frames.
    signing: Option<TrackerConfig>,
    takes: BTreeMap<String, Vec<Take>>,
    current: Option<(String, Option<TakeFrames>)>,
    trained: Option<Model>,
    planned: Option<Planned>,
}

impl Teacher {
    /// A teacher whose pointing takes are followed by `pointing` (its method and settings), and
    /// whose sign takes the holistic tracker follows where its models are installed.
    pub fn new(pointing: TrackerConfig) -> Teacher {
        let signing = crate::track::holistic::HolisticModels::locate()
            .is_ok()
            .then(|| TrackerConfig { method: TrackMethod::Holistic, ..TrackerConfig::default() });
        Teacher { pointing, signing, ..Teacher::default() }
    }

    #[cfg(test)]
    /// The tracker that follows pointing takes, and that a pointing model taught here keeps.
    pub fn pointing_tracker(&self) -> &TrackerConfig {
        &self.pointing
    }

    /// The pipeline the model taught is trained with.
    fn pipeline(&self) -> Result<PipelineConfig> {
        let (name, tracker) = match (self.kind, &self.signing) {
            (TeachKind::Sign, None) => return crate::presets::pipeline("orientation", true),
            (TeachKind::Sign, Some(t)) => ("sign", t),
            (TeachKind::Pointing, _) => ("fingertip", &self.pointing),
        };
        let mut pipe = crate::presets::pipeline(name, true)?;
        if let Some(t) = pipe.tracker_mut() {
            *t = tracker.clone();
        }
        Ok(pipe)
    }

    /// The tracker that follows this kind's takes, if one does.
    fn tracker(&self) -> Option<&TrackerConfig> {
        match self.kind {
            TeachKind::Sign => self.signing.as_ref(),
            TeachKind::Pointing => Some(&self.pointing),
        }
    }

    /// True while a take is recorded.
    pub fn recording(&self) -> bool {
        self.current.is_some()
    }

    #[cfg(test)]
    /// What is taught.
    pub fn kind(&self) -> TeachKind {
        self.kind
    }

    /// Chooses what is taught; refused once takes exist or one is under way (unless unchanged).
    pub fn set_kind(&mut self, kind: TeachKind) -> Result<Takes> {
        if kind != self.kind && (!self.takes.is_empty() || self.current.is_some()) {
            return Err(Error::data(format!(
                "takes of {} are kept: delete them all before teaching {} instead",
                self.kind.plural(),
                kind.plural()
            )));
        }
        self.kind = kind;
        Ok(self.summary(None))
    }

    /// Starts a take of `gesture` (a name of 1-32 letters, digits, `-`, `_`).
    pub fn start(&mut self, gesture: &str) -> Result<()> {
        let ok = !gesture.is_empty()
            && gesture.len() <= 32
            && gesture.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !ok {
            return Err(Error::data(format!(
                "gesture name {gesture:?}: use 1-32 letters, digits, '-' or '_'"
            )));
        }
        if !self.takes.contains_key(gesture) && self.takes.len() >= MAX_TAKES {
            return Err(Error::data(format!("at most {MAX_TAKES} gestures can be taught at once")));
        }
        if self.takes.get(gesture).is_some_and(|t| t.len() >= MAX_TAKES) {
            return Err(Error::data(format!("{gesture} has {MAX_TAKES} takes already: delete one first")));
        }
        self.current = Some((gesture.to_string(), None));
        Ok(())
    }

    /// Adds a frame, seen at stream time `t` s, to the take under way (kept gray for a
    /// whole-frame sign, shrunk to the tracker's working size for a tracked one; frames past the
    /// longest take are ignored).
    pub fn push(&mut self, frame: RgbFrame, t: f64) -> Result<()> {
        let tracker = self.tracker().cloned();
        let Some((_, take)) = self.current.as_mut() else { return Ok(()) };
        let size = (frame.width, frame.height);
        if size.0 == 0 || size.1 == 0 || frame.data.len() != 3 * size.0 * size.1 {
            return Err(Error::data("an empty or malformed frame: the take ignores it"));
        }
        let take = match take {
            Some(t) => t,
            None => take.insert(match &tracker {
                None => TakeFrames::Gray(Vec::new()),
                Some(tracker) => {
                    let work = take_size(tracker, size);
                    let resizer = Box::new(Resizer::new(size, work, 3));
                    TakeFrames::Tracked { frames: Vec::new(), original: size, span: (t, t), resizer }
                }
            }),
        };
        let first = match take {
            TakeFrames::Gray(f) => f.first().map(|g| (g.width, g.height)),
            TakeFrames::Tracked { frames, original, .. } => (!frames.is_empty()).then_some(*original),
        };
        if first.is_some_and(|f| f != size) {
            return Err(Error::data("the camera's frame size changed during the take: record it again"));
        }
        if take.len() >= MAX_TAKE_FRAMES {
            return Ok(());
        }
        match take {
            TakeFrames::Gray(frames) => {
                let mut g = GrayFrame::new(frame.width, frame.height);
                rgb_to_gray(&frame.data, &mut g.data);
                frames.push(g);
            }
            TakeFrames::Tracked { frames, span, resizer, .. } => {
                let work = resizer.dst();
                let mut small = RgbFrame::new(work.0, work.1);
                resizer.resize(&frame.data, &mut small.data);
                frames.push(small);
                span.1 = t;
            }
        }
        Ok(())
    }

    /// Ends the take under way and keeps its features; answers with every gesture's take count.
    /// A pointing take in which the tracker followed no hand is refused, saying what it saw.
    pub fn end(&mut self) -> Result<Takes> {
        let Some((gesture, take)) = self.current.take() else {
            return Err(Error::data("no take is being recorded"));
        };
        let n = take.as_ref().map_or(0, TakeFrames::len);
        if n < MIN_TAKE_FRAMES {
            return Err(Error::data(format!(
                "the take of {gesture} has {n} frames, fewer than {MIN_TAKE_FRAMES}: record it again"
            )));
        }
        let seq = match take {
            Some(TakeFrames::Gray(frames)) => {
                let planned = match self.planned.as_mut() {
                    Some(p) => p,
                    None => self.planned.insert(Planned::new(self.pipeline()?)?),
                };
                Take { sequence: planned.gray_frames(&frames, 0.0)?.sequence, arms: None }
            }
            Some(TakeFrames::Tracked { frames, original, span, .. }) => {
                tracked_take(&gesture, frames, original, span, &self.pipeline()?)?
            }
            None => return Err(Error::data("internal: a take without frames")),
        };
        self.takes.entry(gesture.clone()).or_default().push(seq);
        Ok(self.summary(Some(TakeKept { gesture, frames: n })))
    }

    /// Forgets take `index` of `gesture`.
    pub fn delete(&mut self, gesture: &str, index: usize) -> Result<Takes> {
        let takes = self
            .takes
            .get_mut(gesture)
            .filter(|t| index < t.len())
            .ok_or_else(|| Error::data(format!("{gesture} has no take {}", index + 1)))?;
        takes.remove(index);
        if takes.is_empty() {
            self.takes.remove(gesture);
        }
        Ok(self.summary(None))
    }

    /// Trains on the takes: 1-NN DTW on the sign features (or the orientation histograms) or on
    /// the fingertip paths (pointing; the hand rule then also reviews decisions), rejecting
    /// beyond the takes' own spread where there are enough takes to measure it.
    pub fn train(&mut self) -> Result<(Model, Trained)> {
        if self.takes.len() < 2 {
            return Err(Error::data("teach at least two gestures (one take each or more) before training"));
        }
        let classes: Vec<String> = self.takes.keys().cloned().collect();
        let mut sequences = Vec::new();
        let mut labels = Vec::new();
        for (c, takes) in self.takes.values().enumerate() {
            sequences.extend(takes.iter().map(|t| t.sequence.clone()));
            labels.extend(std::iter::repeat_n(c, takes.len()));
        }
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let spec = crate::presets::classifier("dtw")?;
        let trained_on = TrainedOn { dataset: "taught in the browser".into(), samples: sequences.len() };
        let enough = self.takes.values().all(|t| t.len() >= 3);
        let k = enough.then_some(DEFAULT_REJECTION_K);
        let mut model = Model::fit(self.pipeline()?, &spec, k, &data, trained_on)?;
        model.motions = self
            .takes
            .iter()
            .filter_map(|(g, takes)| {
                let arms: Vec<TakeArms> = takes.iter().filter_map(|t| t.arms.clone()).collect();
                Some((g.clone(), TaughtMotion::from_takes(&arms)?))
            })
            .collect();
        self.trained = Some(model.clone());
        Ok((model, Trained { takes: self.summary(None).takes, rejects: enough }))
    }

    /// The last model trained.
    pub fn trained(&self) -> Option<&Model> {
        self.trained.as_ref()
    }

    /// The takes kept, with `last` just kept.
    fn summary(&self, last: Option<TakeKept>) -> Takes {
        Takes {
            kind: self.kind,
            takes: self.takes.iter().map(|(g, t)| (g.clone(), t.len())).collect(),
            // What follows the hand or the body in the takes (the page says so).
            tracker: self.tracker().map(|t| t.method),
            last,
        }
    }
}

impl TeachKind {
    fn plural(self) -> &'static str {
        match self {
            TeachKind::Sign => "signs",
            TeachKind::Pointing => "pointing gestures",
        }
    }
}

/// The size a take's frames are kept at for `tracker`: its working size (classical),
/// [`LEARNED_TAKE_WIDTH`] wide for the hand models, [`HOLISTIC_TAKE_WIDTH`] for the holistic
/// tracker (never larger than the camera's).
fn take_size(tracker: &TrackerConfig, size: (usize, usize)) -> (usize, usize) {
    let width =
        if tracker.method == TrackMethod::Holistic { HOLISTIC_TAKE_WIDTH } else { LEARNED_TAKE_WIDTH };
    tracker.frame_size(size, Some(width))
}

/// A tracked take's features: its frames (at [`take_size`]) tracked by `pipe`'s tracker, then
/// `pipe`'s feature (the fingertip's path, or the sign features of the body and hands); with
/// the arms the robot copies from a sign's body.
fn tracked_take(
    gesture: &str,
    frames: Vec<RgbFrame>,
    original: (usize, usize),
    span: (f64, f64),
    pipe: &PipelineConfig,
) -> Result<Take> {
    let n = frames.len();
    let secs = span.1 - span.0;
    // The page's frame rate as the take saw it, within what a camera can give.
    let fps = if n > 1 && secs > 0.0 { ((n - 1) as f64 / secs).clamp(1.0, 120.0) } else { 30.0 };
    let tracker = pipe
        .tracker()
        .ok_or_else(|| Error::config("internal: a tracked take's pipeline without a tracker"))?;
    let source = std::path::PathBuf::from(format!("take of {gesture}"));
    // As a video is tracked: the hand models (the hybrid with the classical tracker watching
    // the frames between their runs), the classical tracker taking over where they find no hand.
    let clip = track_clip(source, frames, original, fps, 0.0, tracker, None)?;
    if let Some(why) = clip.why_not_tracked() {
        return Err(Error::data(format!(
            "the hand was not followed in this take: {why}; the take of {gesture} is not kept, record it again"
        )));
    }
    let arms = take_arms(&clip.track.body, fps);
    Ok(Take { sequence: tracked::extract(pipe, &clip, None)?.sequence, arms })
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use serde_json::{Value, json};

    use super::*;
    use crate::live::{Engine, Spotter};
    use crate::require::{self, Need};
    use crate::source::{Input, SourceOptions, decode_all};

    /// `<shared>/data/egogestar/videos` with ffmpeg to decode it, else `None` (a skip, or a
    /// failure under CI: [`crate::require`]).
    fn egogestar() -> Option<PathBuf> {
        let dir = require::shared("data/egogestar/videos")?;
        require::ffmpeg().then_some(dir)
    }

    /// A clip's frames at the page's camera size.
    fn clip(dir: &std::path::Path, rel: &str) -> Vec<RgbFrame> {
        let opts = SourceOptions { size: Some((320, 240)), ..Default::default() };
        decode_all(&Input::File(dir.join(rel)), &opts).unwrap()
    }

    fn take(teacher: &mut Teacher, gesture: &str, frames: &[RgbFrame]) -> Result<Value> {
        teacher.start(gesture)?;
        for (k, f) in frames.iter().enumerate() {
            teacher.push(f.clone(), k as f64 / 30.0)?;
        }
        Ok(json!(teacher.end()?))
    }

    #[test]
    fn a_pointing_gesture_is_taught_from_its_fingertip_path_and_recognised_with_it() {
        let Some(dir) = egogestar() else { return };
        let teacher = Teacher::default();
        assert_eq!(teacher.pointing_tracker().method, TrackMethod::Classical, "the library's default");
        teach_up_and_down_then_recognise(&dir, teacher);
    }

    #[test]
    fn the_hybrid_tracker_follows_pointing_takes_where_the_hand_models_are() {
        let Some(dir) = egogestar() else { return };
        let hybrid = TrackerConfig { method: TrackMethod::Hybrid, ..TrackerConfig::default() };
        let models = crate::track::learned::Models::locate(hybrid.hand_models());
        let Some(_) = require::found(Need::Models, models) else { return };
        let mut teacher = Teacher::new(hybrid);
        teacher.set_kind(TeachKind::Pointing).unwrap();
        teacher.start("up").unwrap();
        teacher.push(RgbFrame::new(640, 480), 0.0).unwrap();
        let Some((_, Some(TakeFrames::Tracked { frames, .. }))) = &teacher.current else { panic!() };
        // Kept at the hand models' take width, not the classical tracker's 160.
        assert_eq!((frames[0].width, frames[0].height), (LEARNED_TAKE_WIDTH, 240));
        teacher.current = None;
        teach_up_and_down_then_recognise(&dir, teacher);
    }

    /// Two takes each of `up` and `down`, a refused take, training, and `up/3` through the live
    /// engine with the model taught.
    fn teach_up_and_down_then_recognise(dir: &std::path::Path, mut teacher: Teacher) {
        teacher.set_kind(TeachKind::Pointing).unwrap();
        let method = teacher.pointing_tracker().method;
        for (g, i) in [("up", 1), ("up", 2), ("down", 1), ("down", 2)] {
            let v = take(&mut teacher, g, &clip(dir, &format!("{g}/{i}.mp4"))).unwrap();
            assert_eq!(v["kind"], "pointing");
            assert_eq!(v["tracker"], json!(method), "the page is told which tracker follows the hand");
        }
        // A take where no hand moves is refused, saying so, and not kept.
        let black = vec![RgbFrame::new(320, 240); 20];
        let e = take(&mut teacher, "up", &black).unwrap_err().to_string();
        assert!(e.contains("the hand was not followed in this take"), "{e}");
        // What is taught is fixed while takes exist.
        assert!(teacher.set_kind(TeachKind::Sign).is_err());
        let (model, v) = teacher.train().unwrap();
        assert_eq!(json!(v.takes), json!({"down": 2, "up": 2}));
        assert!(model.pipeline.is_fingertip(), "{}", model.pipeline.name());
        // Live recognition tracks as the takes were tracked.
        assert_eq!(model.pipeline.tracker(), Some(teacher.pointing_tracker()));
        // The usual model file.
        let file = tempfile::NamedTempFile::new().unwrap();
        model.save(file.path()).unwrap();
        let model = Model::load(file.path()).unwrap();

        // A third take of `up` through the live engine, still before and after: recognised, with
        // the fingertip's path for the robot to trace.
        let probe = clip(dir, "up/3.mp4");
        let (first, last) = (probe[0].clone(), probe[probe.len() - 1].clone());
        let frames: Vec<RgbFrame> =
            std::iter::repeat_n(first, 30).chain(probe).chain(std::iter::repeat_n(last, 45)).collect();
        let mut engine = Engine::new(model).unwrap();
        let mut events = Vec::new();
        let mut followed = 0;
        for (k, f) in frames.iter().enumerate() {
            events.extend(engine.push(f, k as f64 / 30.0).unwrap());
            let seen = engine.last_seen();
            if seen.followed {
                followed += 1;
                assert!(seen.tip.is_some_and(|p| p.iter().all(|v| (0.0..=1.0).contains(v))), "{seen:?}");
            }
        }
        events.extend(engine.finish().unwrap());
        // The fingertip shown while the gesture goes on: the followed landmarks' with the hand
        // models, the glimpse's topmost point with the classical tracker.
        match method {
            TrackMethod::Classical => assert_eq!(followed, 0),
            _ => assert!(followed > 20, "the landmarks' fingertip shown on {followed} frames"),
        }
        let labels: Vec<_> = events.iter().map(|e| e.label.clone()).collect();
        let up =
            events.iter().find(|e| e.label.as_deref() == Some("up")).unwrap_or_else(|| panic!("{labels:?}"));
        assert!(up.path.as_ref().is_some_and(|p| p.points.len() > 5), "{labels:?}");
    }

    /// Two signs taught from two signers' clips (640 wide, as the page keeps them) with the
    /// holistic tracker, and a third signer's recognised: the sign pipeline the command line trains.
    #[test]
    fn signs_are_taught_with_the_body_tracker_where_its_models_are() {
        let Some(arsl) = require::shared("data/arsl") else { return };
        if !require::ffmpeg() {
            return;
        }
        let models = crate::track::holistic::HolisticModels::locate();
        let Some(_) = require::found(Need::Models, models) else { return };
        let mut teacher = Teacher::new(TrackerConfig::default());
        assert_eq!(teacher.kind(), TeachKind::Sign);
        let read = |rel: &str| {
            let opts = SourceOptions { size: Some((640, 360)), ..Default::default() };
            decode_all(&Input::File(arsl.join(rel)), &opts).unwrap()
        };
        let push_take = |teacher: &mut Teacher, sign: &str, rel: &str| -> Result<Value> {
            teacher.start(sign)?;
            for (k, f) in read(rel).into_iter().enumerate() {
                teacher.push(f, k as f64 / 15.0)?;
            }
            Ok(json!(teacher.end()?))
        };
        for signer in ["user06", "user07"] {
            push_take(&mut teacher, "hi", &format!("G01_hi/{signer}_R01.mp4")).unwrap();
            let v = push_take(&mut teacher, "sleep", &format!("G08_sleep/{signer}_R01.mp4")).unwrap();
            assert_eq!(v["tracker"], "holistic", "{v}");
        }
        let (model, _) = teacher.train().unwrap();
        assert_eq!(model.pipeline.name(), "sign");
        assert_eq!(model.pipeline.tracker().map(|t| t.method), Some(TrackMethod::Holistic));
        let mut planned = Planned::new(model.pipeline.clone()).unwrap();
        for (sign, rel) in [("hi", "G01_hi/user08_R01.mp4"), ("sleep", "G08_sleep/user08_R01.mp4")] {
            let seq = planned.rgb_frames(&read(rel), 15.0, 0.0).unwrap().sequence;
            let got = model.decide_sequence(&seq, None).unwrap().prediction;
            assert_eq!(model.classes[got.best], sign, "{rel}");
        }
    }

    #[test]
    fn takes_are_bounded_and_checked() {
        let mut teacher = Teacher::default();
        teacher.set_kind(TeachKind::Pointing).unwrap();
        assert!(teacher.start("no spaces").is_err());
        teacher.start("up").unwrap();
        assert!(teacher.set_kind(TeachKind::Sign).is_err(), "not during a take");
        for k in 0..MAX_TAKE_FRAMES + 10 {
            teacher.push(RgbFrame::new(640, 480), k as f64 / 30.0).unwrap();
        }
        let Some((_, Some(TakeFrames::Tracked { frames, .. }))) = &teacher.current else { panic!() };
        // At the tracker's working size, and no more than the longest take.
        assert_eq!((frames.len(), frames[0].width, frames[0].height), (MAX_TAKE_FRAMES, 160, 120));
        let e = teacher.push(RgbFrame::new(320, 240), 9.0).unwrap_err().to_string();
        assert!(e.contains("frame size changed"), "{e}");
        let e = teacher.end().unwrap_err().to_string();
        assert!(e.contains("the hand was not followed"), "{e}");
        // Nothing kept: the kind may change again.
        teacher.set_kind(TeachKind::Sign).unwrap();
        assert_eq!(teacher.kind(), TeachKind::Sign);
    }
}
