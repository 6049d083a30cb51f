//! The messages between a page and the server, as JSON.
//!
//! The page sends frames as binary JPEG messages and commands as text (one JSON object each,
//! tagged by `"cmd"`). The server answers with text messages tagged by `"type"`: `hello` once,
//! `frame` per processed frame (with the moving region's box and fingertip), `event` per
//! spotted gesture, `take` / `trained` / `saved` for teaching, `error` for anything this tab did
//! wrong.

use serde::Deserialize;
use serde_json::{Value, json};

use super::robot::RobotAnswer;
use super::teach::TeachKind;
use crate::classify::Classifier;
use crate::live::{LiveStats, Phase, Seen, SpottedEvent};
use crate::model::Model;

/// A command from the page.
#[derive(Debug, Deserialize, PartialEq)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub enum Command {
    /// Recognise with the model called `name` from now on.
    Model {
        /// A model name of the store.
        name: String,
    },
    /// Teach signs or pointing gestures from now on (refused once takes exist).
    Teach {
        /// What is taught.
        kind: TeachKind,
    },
    /// Frames from now on are a take of `gesture` (teaching), not recognised.
    TakeStart {
        /// The gesture's name.
        gesture: String,
    },
    /// The take under way ends: its features are kept.
    TakeEnd,
    /// Forget take `index` of `gesture`.
    TakeDelete {
        /// The gesture's name.
        gesture: String,
        /// Its position among the gesture's takes, from 0.
        index: usize,
    },
    /// Train a model on the takes and recognise with it at once.
    Train,
    /// Save the taught model under `name` in the models folder.
    Save {
        /// The model's name (letters, digits, `-`, `_`).
        name: String,
    },
}

/// A JSON number, or null where JSON has none (infinities, NaN).
pub fn number(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// The greeting: the models offered and the one in use.
pub fn hello(models: &[String], current: &str, model: Option<&Model>, rest_pose: &[[f32; 3]]) -> Value {
    json!({
        "type": "hello",
        "models": models,
        "model": current,
        "classes": model.map(|m| m.classes.clone()).unwrap_or_default(),
        "tracks_hand": model.is_some_and(|m| m.pipeline.tracker().is_some()),
        "rest_pose": rest_pose,
    })
}

/// What one frame did.
pub struct FrameReport {
    /// The frame's number among those received (dropped ones included), from 0.
    pub seq: u64,
    /// Stream time, s.
    pub t: f64,
    /// The engine's phase after it.
    pub phase: Phase,
    /// Motion cue: share of pixels changed, share away from the rest background.
    pub cue: (f64, f64),
    /// Frame size.
    pub size: (usize, usize),
    /// What the engine saw in it: the moving region's box and fingertip, 0..1 of the frame.
    pub seen: Seen,
    /// Time from the frame's arrival to this report, ms.
    pub ms: f64,
    /// Frames dropped so far because the engine was busy.
    pub dropped: u64,
    /// Messages refused so far by the rate limit.
    pub limited: u64,
    /// True while a take is recorded.
    pub recording: bool,
}

impl FrameReport {
    /// As JSON.
    pub fn to_json(&self) -> Value {
        json!({
            "type": "frame",
            "seq": self.seq,
            "t": number(self.t),
            "phase": self.phase,
            "motion": number(self.cue.0),
            "away": number(self.cue.1),
            "width": self.size.0,
            "height": self.size.1,
            "region": self.seen.region,
            "tip": self.seen.tip,
            "tip_followed": self.seen.followed,
            "ms": number(self.ms),
            "dropped": self.dropped,
            "limited": self.limited,
            "recording": self.recording,
        })
    }
}

/// A spotted gesture with the robot's answer.
pub fn event(e: &SpottedEvent, model: &Model, robot: &RobotAnswer, stats: LiveStats) -> Value {
    let scores: Vec<Value> = e.scores.iter().map(|(c, s)| json!([c, number(*s)])).collect();
    json!({
        "type": "event",
        "start": number(e.start),
        "end": number(e.end),
        "label": e.label,
        "reason": e.reason,
        "scores": scores,
        "lower_is_better": model.classifier.kind().lower_is_better(),
        "latency_ms": number(e.latency_ms),
        // The tracker's fingertip path over the gesture, 0..1 of the frame (tracked models).
        "path": e.path.as_ref().map(|p| &p.points),
        "robot": robot,
        "stats": stats,
    })
}

/// An error for this tab only.
pub fn error(message: &str) -> Value {
    json!({"type": "error", "message": message})
}
