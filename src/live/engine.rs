//! The streaming engine: frames pushed one at a time, movements spotted on the cheap motion cue,
//! each finished movement's frames handed to the model's own pipeline and decision stage.
//!
//! Per frame the engine shrinks the frame once ([`Intake`]), measures the [`Cue`], steps the
//! [`Segmenter`] and keeps the small frame in a bounded [`FrameBuffer`]. When a movement ends it
//! recognises the movement's frames with some still stream around them (the pre- and post-roll
//! the training clips also had): whole-frame models through their preprocessing (the 30 equally
//! spaced frames) and frame feature, tracked models through the clip tracker on the movement
//! alone. The model's decision stage says the label or "unknown gesture", and why.

use std::time::Instant;

use super::body_rest::BodyRest;
use super::buffer::FrameBuffer;
use super::config::LiveConfig;
use super::event::{SpottedEvent, Spotter};
use super::follow::Follow;
use super::glimpse::{Glimpse, Seen};
use super::intake::{Form, Intake};
use super::motion::{Cue, MotionCue};
use super::segmenter::{Phase, Rest, Segmenter, Step};
use super::tracked::{Tracked, clip_fps, recognise_tracked};
use super::watch::PhaseWatch;
use crate::frame::{GrayFrame, RgbFrame};
use crate::model::Model;
use crate::pipeline::{FrameFeatures, PipelineConfig, Planned};
use crate::recognize::Recognition;
use crate::{Error, Result};

/// Counts of what the engine has seen, for a summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LiveStats {
    /// Frames pushed.
    pub frames: u64,
    /// Movements that ended and were recognised (events with a label or unknown).
    pub recognised: u64,
    /// Events that carried a label.
    pub labelled: u64,
    /// Movements shorter than `min_s`, ignored.
    pub too_short: u64,
    /// Movements longer than `max_s`, reported unknown.
    pub overlong: u64,
    /// Movements whose path the learned or hybrid tracker followed as their frames arrived (the others
    /// were tracked when they ended).
    pub followed: u64,
}

enum Store {
    Gray(FrameBuffer<GrayFrame>),
    Rgb(FrameBuffer<RgbFrame>),
}

impl Store {
    fn drop_before(&mut self, t: f64) {
        match self {
            Store::Gray(b) => b.drop_before(t),
            Store::Rgb(b) => b.drop_before(t),
        }
    }
    fn clear(&mut self) {
        match self {
            Store::Gray(b) => b.clear(),
            Store::Rgb(b) => b.clear(),
        }
    }
    fn is_full(&self) -> bool {
        match self {
            Store::Gray(b) => b.is_full(),
            Store::Rgb(b) => b.is_full(),
        }
    }
}

/// What the first frame fixes: sizes, resizers, the motion cue and the frame buffer.
struct Stream {
    intake: Intake,
    cue: MotionCue,
    glimpse: Glimpse,
    store: Store,
    last_t: f64,
    last_dt: f64,
}

/// Spots and recognises gestures in a stream of frames with one model.
///
/// ```no_run
/// use mudra::live::{Engine, Spotter};
/// use mudra::model::Model;
///
/// let mut engine = Engine::new(Model::load("gestures.json".as_ref())?)?;
/// # let frames: Vec<mudra::RgbFrame> = Vec::new();
/// for (i, frame) in frames.iter().enumerate() {
///     for e in engine.push(frame, i as f64 / 30.0)? {
///         println!("{:.2}-{:.2} s: {}", e.start, e.end, e.label.as_deref().unwrap_or("unknown"));
///     }
/// }
/// let last = engine.finish()?;
/// # Ok::<(), mudra::Error>(())
/// ```
pub struct Engine {
    model: Model,
    cfg: LiveConfig,
    planned: Planned,
    hand_features: Option<FrameFeatures>,
    follow: Option<Follow>,
    // Sign models: the pose asked whether the hands rest when a movement waits for its rest.
    body_rest: Option<BodyRest>,
    segmenter: Segmenter,
    stream: Option<Stream>,
    watch: PhaseWatch,
    stats: LiveStats,
    last_cue: Cue,
    last_seen: Seen,
    // When the last frame that kept the movement going arrived: the latency's origin.
    active_at: Instant,
}

impl Engine {
    /// An engine for `model` with the defaults for its kind of pipeline
    /// ([`LiveConfig::for_pipeline`]).
    pub fn new(model: Model) -> Result<Engine> {
        let cfg = LiveConfig::for_pipeline(&model.pipeline);
        Engine::with_config(model, cfg)
    }

    /// An engine for `model` with `cfg`. Series models are refused: they read no frames.
    pub fn with_config(model: Model, cfg: LiveConfig) -> Result<Engine> {
        cfg.validate()?;
        if let PipelineConfig::Series { .. } = model.pipeline {
            return Err(Error::config(
                "this model reads series files, not video: live recognition needs a model trained with \
                 a video feature (orientation, fourier, fingertip, hand-*)",
            ));
        }
        let planned = Planned::new(model.pipeline.clone())?;
        let hand_features = match &model.pipeline {
            PipelineConfig::HandRegion { features, .. } => Some(FrameFeatures::new(features.clone())),
            _ => None,
        };
        // Fingertip paths and hand shapes from the learned and hybrid trackers are followed as frames arrive.
        let follow = match &model.pipeline {
            PipelineConfig::Fingertip { tracker, .. } | PipelineConfig::HandShape { tracker, .. } => {
                Follow::for_tracker(tracker)?
            }
            _ => None,
        };
        let body_rest = match cfg.body_rest_line {
            Some(line) if model.pipeline.tracker().is_some() => Some(BodyRest::new(line)?),
            _ => None,
        };
        Ok(Engine {
            follow,
            body_rest,
            segmenter: Segmenter::new(cfg.clone()),
            model,
            cfg,
            planned,
            hand_features,
            stream: None,
            watch: PhaseWatch::default(),
            stats: LiveStats::default(),
            last_cue: Cue::default(),
            last_seen: Seen::default(),
            active_at: Instant::now(),
        })
    }

    /// The model it recognises with.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Its settings.
    pub fn config(&self) -> &LiveConfig {
        &self.cfg
    }

    /// What it has seen so far.
    pub fn stats(&self) -> LiveStats {
        self.stats
    }

    /// The motion cue of the last frame pushed (what the segmentation saw, for tuning).
    pub fn last_cue(&self) -> Cue {
        self.last_cue
    }

    /// What the last frame pushed showed: the region away from the rest background and, for
    /// tracked models, its topmost point (`Glimpse`), for drawing on the picture.
    pub fn last_seen(&self) -> Seen {
        self.last_seen
    }

    /// A view of its phase and frame count for another thread.
    pub fn watch(&self) -> PhaseWatch {
        self.watch.clone()
    }

    /// The form frames are kept in for the recogniser.
    fn form(&self, input: (usize, usize)) -> Form {
        let pipeline = &self.model.pipeline;
        match (pipeline, pipeline.tracker()) {
            (PipelineConfig::Video { preprocess, .. }, _) => {
                Form::Gray((preprocess.width, preprocess.height))
            }
            // The hand models resample a crop to 192 or 224 pixels: 640 wide is enough, and keeps
            // a gesture's frames in a few tens of megabytes.
            (_, Some(tracker)) => Form::Rgb(tracker.frame_size(input, Some(LEARNED_LIVE_WIDTH))),
            (_, None) => unreachable!("series models are refused by with_config"),
        }
    }

    fn check(&self, frame: &RgbFrame, t: f64) -> Result<()> {
        let (w, h) = (frame.width, frame.height);
        if w == 0 || h == 0 || frame.data.len() != 3 * w * h {
            return Err(Error::data(format!(
                "live: a frame of {w}x{h} with {} bytes is not an RGB image (3 bytes a pixel)",
                frame.data.len()
            )));
        }
        if let Some(s) = &self.stream {
            if s.intake.input() != (w, h) {
                let (w0, h0) = s.intake.input();
                return Err(Error::data(format!(
                    "live: frame at {t:.3} s is {w}x{h}, the stream's first frame {w0}x{h0}: one stream has one size"
                )));
            }
            // NaN fails this too.
            if t.partial_cmp(&s.last_t) != Some(std::cmp::Ordering::Greater) {
                return Err(Error::data(format!(
                    "live: frame time {t} s does not follow the previous frame's {} s: times must increase",
                    s.last_t
                )));
            }
        }
        if !t.is_finite() {
            return Err(Error::data(format!("live: frame time {t} is not a number of seconds")));
        }
        Ok(())
    }

    fn start_stream(&self, size: (usize, usize), t: f64) -> Stream {
        let form = self.form(size);
        let intake = Intake::new(size, form, self.cfg.motion_width);
        let cap = self.cfg.max_frames(30.0);
        let store = match form {
            Form::Gray(_) => Store::Gray(FrameBuffer::new(cap)),
            Form::Rgb(_) => Store::Rgb(FrameBuffer::new(cap)),
        };
        let cue = MotionCue::new(intake.motion_size(), self.cfg.pixel_threshold, self.cfg.motion_lag_s);
        let glimpse = Glimpse::new(intake.glimpse_size(), self.cfg.pixel_threshold);
        Stream { intake, cue, glimpse, store, last_t: t, last_dt: 1.0 / 30.0 }
    }

    /// Shrinks `frame`, keeps it and measures its cue.
    fn take_in(s: &mut Stream, frame: &RgbFrame, t: f64, cfg: &LiveConfig) -> Cue {
        let size = s.intake.form().size();
        if t > s.last_t {
            s.last_dt = t - s.last_t;
            // Room for the longest gesture at the fastest rate seen (bounded at 240 fps).
            let cap = cfg.max_frames(1.0 / s.last_dt);
            match &mut s.store {
                Store::Gray(b) => b.reserve_to(cap),
                Store::Rgb(b) => b.reserve_to(cap),
            }
        }
        s.last_t = t;
        match &mut s.store {
            Store::Gray(b) => {
                let mut f = b.blank(size);
                s.intake.gray(frame, &mut f);
                b.push(t, f);
            }
            Store::Rgb(b) => {
                let mut f = b.blank(size);
                s.intake.rgb(frame, &mut f);
                b.push(t, f);
            }
        }
        s.cue.measure(s.intake.motion(), t)
    }

    fn idle_window(&self, dt: f64) -> f64 {
        // The pre-roll before a start that may lie up to a pre-roll before its onset.
        2.0 * self.cfg.preroll_s + (self.cfg.start_frames as f64 + 1.0) * dt
    }

    /// Recognises the movement from `start` to `end` on the frames up to stream time `t`.
    fn recognise(&mut self, start: f64, end: f64, t: f64) -> Result<SpottedEvent> {
        self.watch.set(Phase::Recognising);
        let (from, to) = (start - self.cfg.preroll_s, (end + self.cfg.postroll_s).min(t));
        let stream = self.stream.as_mut().expect("a movement needs a stream");
        let size = stream.intake.input();
        let (mut path, mut body) = (None, None);
        let outcome = match &mut stream.store {
            Store::Gray(b) => {
                let (frames, _) = b.copy_between(from, to);
                self.planned.gray_frames(&frames, 0.0).and_then(|e| Recognition::of(&self.model, e)).map(Ok)
            }
            Store::Rgb(b) => {
                let (frames, span) = b.copy_between(from, to);
                let fps = clip_fps(frames.len(), span);
                let followed = match (&mut self.follow, span) {
                    (Some(f), Some((first, _))) => f.take(first, to, fps),
                    _ => None,
                };
                self.stats.followed += u64::from(followed.is_some());
                let tracked = Tracked { frames, fps, original: size, followed };
                recognise_tracked(&self.model, &mut self.hand_features, tracked, &mut path, &mut body)
            }
        };
        self.stats.recognised += 1;
        // The motion cue misses the slow first and last moments of a movement: the event says
        // where the gesture itself began and ended, by the calibrated lead and lag.
        let (start, end) = ((start - self.cfg.lead_s).max(0.0), end + self.cfg.lag_s);
        let mut event = SpottedEvent {
            start,
            end,
            label: None,
            reason: None,
            scores: Vec::new(),
            latency_ms: 0.0,
            path,
            body,
        };
        match outcome {
            Ok(Ok(r)) => {
                event.scores = r.ranked(&self.model).into_iter().map(|(c, s)| (c.to_string(), s)).collect();
                if r.label.is_none() {
                    event.reason = Some(r.verdict(&self.model));
                }
                event.label = r.label;
            }
            Ok(Err(why)) => event.reason = Some(format!("unknown gesture ({why})")),
            Err(e @ Error::Config(_)) => return Err(e),
            Err(e) => event.reason = Some(format!("unknown gesture (not recognised: {e})")),
        }
        if event.label.is_some() {
            self.stats.labelled += 1;
        }
        event.latency_ms = self.active_at.elapsed().as_secs_f64() * 1e3;
        Ok(event)
    }

    fn overlong(&mut self, start: f64, now: f64) -> SpottedEvent {
        self.stats.overlong += 1;
        SpottedEvent {
            start,
            end: now,
            label: None,
            reason: Some(format!(
                "unknown gesture (a movement longer than {:.1} s: no gesture lasts that long)",
                self.cfg.max_s
            )),
            scores: Vec::new(),
            latency_ms: 0.0,
            path: None,
            body: None,
        }
    }
}

/// Width at which a live engine keeps frames for the learned and hybrid trackers: the hand
/// models lost the hand on EgoGestAR clips shrunk to 320 (`square/2` among them).
const LEARNED_LIVE_WIDTH: usize = 640;

impl Spotter for Engine {
    fn push(&mut self, frame: &RgbFrame, t: f64) -> Result<Vec<SpottedEvent>> {
        let arrived = Instant::now();
        self.check(frame, t)?;
        if self.stream.is_none() {
            self.stream = Some(self.start_stream((frame.width, frame.height), t));
        }
        let cfg = self.cfg.clone();
        let stream = self.stream.as_mut().expect("started above");
        let cue = Self::take_in(stream, frame, t, &cfg);
        self.last_cue = cue;
        let tracked = self.model.pipeline.tracker().is_some();
        self.last_seen = stream.glimpse.see(stream.intake.glimpse(), tracked);
        let body_rests = match &mut self.body_rest {
            // A frame the pose model fails on is no rest seen: the hold waits `hold_max_s`.
            Some(b) if self.segmenter.awaits_rest(t, &cue) => b.check(frame).unwrap_or(false),
            _ => false,
        };
        let outcome = self.segmenter.step(t, cue, body_rests);
        if let (Step::Started { .. }, Some(b)) = (outcome.step, &mut self.body_rest) {
            b.reset();
        }
        if outcome.cut {
            stream.cue.cut();
        }
        let dt = stream.last_dt;
        match outcome.rest {
            Rest::Keep => {}
            Rest::Learn => {
                let alpha = 1.0 - (-dt / cfg.background_s.max(1e-6)).exp();
                stream.cue.learn_rest(alpha);
                stream.glimpse.learn_rest(alpha);
            }
            Rest::Reset => {
                stream.cue.reset_rest();
                stream.glimpse.reset_rest();
            }
        }
        // A movement that fills the buffer is as good as overlong.
        let full = stream.store.is_full() && self.segmenter.phase() == Phase::Moving;
        if outcome.active || matches!(outcome.step, Step::Started { .. }) {
            self.active_at = arrived;
        }
        self.stats.frames += 1;
        self.watch.count_frame();
        if let (Some(follow), Store::Rgb(b)) = (&mut self.follow, &mut stream.store) {
            match outcome.step {
                Step::Started { start } => {
                    let from = start - cfg.preroll_s;
                    let (frames, _) = b.copy_between(from, t);
                    follow.start(&frames, &b.times_between(from, t));
                }
                Step::Nothing if self.segmenter.phase() == Phase::Moving => {
                    if let Some(f) = b.last() {
                        follow.push(f, t);
                    }
                }
                _ => {}
            }
            // While the landmarks follow the hand, the fingertip shown is theirs.
            if let Some(tip) = follow.fingertip() {
                self.last_seen.tip = Some(tip);
                self.last_seen.followed = true;
            }
        }
        let mut events = Vec::new();
        match outcome.step {
            Step::Nothing | Step::Started { .. } => {}
            // A movement a cut ended sees none of the new scene's frames.
            Step::Ended { start, end } => {
                events.push(self.recognise(start, end, if outcome.cut { t - 0.5 * dt } else { t })?)
            }
            Step::TooShort { .. } => self.stats.too_short += 1,
            Step::Overlong { start, now } => events.push(self.overlong(start, now)),
        }
        if !matches!(outcome.step, Step::Nothing | Step::Started { .. })
            && let Some(f) = &mut self.follow
        {
            f.cancel();
        }
        // Frames before a cut show another scene: no pre-roll from them (once a movement the
        // cut ended has been recognised on them).
        if outcome.cut
            && let Some(s) = self.stream.as_mut()
        {
            s.store.drop_before(t);
        }
        if full && let Some((start, _)) = self.segmenter.moving_since() {
            self.segmenter.force_overlong();
            if let Some(f) = &mut self.follow {
                f.cancel();
            }
            events.push(self.overlong(start, t));
        }
        if self.segmenter.phase() == Phase::Idle {
            let keep = self.idle_window(dt);
            if let Some(s) = self.stream.as_mut() {
                s.store.drop_before(t - keep);
            }
        }
        self.watch.set(self.segmenter.phase());
        Ok(events)
    }

    fn finish(&mut self) -> Result<Vec<SpottedEvent>> {
        let t = self.stream.as_ref().map_or(0.0, |s| s.last_t);
        let mut events = Vec::new();
        match self.segmenter.finish() {
            Step::Ended { start, end } => events.push(self.recognise(start, end, t)?),
            Step::TooShort { .. } => self.stats.too_short += 1,
            _ => {}
        }
        if let Some(s) = self.stream.as_mut() {
            s.store.clear();
        }
        self.watch.set(Phase::Idle);
        Ok(events)
    }
}
