//! The messages between a page and the server: one typed enum each way over the WebSocket, and
//! one type per HTTP answer.
//!
//! The page sends frames as binary JPEG messages and commands as text, one JSON object each
//! ([`FromPage`], tagged by `"cmd"`). The server answers with text messages ([`ToPage`], tagged by
//! `"type"`): `hello` once and after every change of model, `frame` per processed frame (with the
//! moving region's box and fingertip), `event` per spotted gesture, `take` / `trained` / `saved`
//! for teaching, `error` for anything this tab did wrong. Over HTTP, `/api/models` answers with
//! a [`ModelList`], `/api/recognize` with a [`Recognised`], and a refusal with an [`HttpError`].
//!
//! The page scripts read exactly these fields: a test compares every field name the scripts
//! read and send with these types' serde names.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::robot::RobotAnswer;
use crate::live::{LiveStats, Phase, SpottedEvent};
use crate::track::{TrackMethod, TrackStatus};

/// What the page teaches: fixed while takes exist, since one model has one pipeline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TeachKind {
    /// Signs: the body and both hands (the holistic tracker, where its models are installed),
    /// else System A's whole-frame pipeline.
    #[default]
    Sign,
    /// Pointing gestures: the fingertip's tracked path, which the robot traces.
    Pointing,
}

/// A text message from the page: a command, tagged by `"cmd"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
pub enum FromPage {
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
    /// The robot copies the person's arms frame by frame (`on`), or stops.
    Copy {
        /// Copy from now on.
        on: bool,
    },
}

/// The `"cmd"` of every [`FromPage`] variant, for the error that names them.
const COMMANDS: [&str; 8] =
    ["model", "teach", "take_start", "take_end", "take_delete", "train", "save", "copy"];

impl FromPage {
    /// Reads one text message, or says what is wrong with it in words the page can show.
    pub fn parse(text: &str) -> Result<FromPage, String> {
        let known = COMMANDS.join(", ");
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| format!("a command must be one JSON object, such as {{\"cmd\":\"train\"}}: {e}"))?;
        let cmd = match value.get("cmd") {
            Some(serde_json::Value::String(c)) => c.clone(),
            _ => return Err(format!("a command needs a \"cmd\" field, one of {known}")),
        };
        if !COMMANDS.contains(&cmd.as_str()) {
            return Err(format!("{cmd:?} is not a command this server knows: the commands are {known}"));
        }
        let command: FromPage = serde_json::from_value(value.clone())
            .map_err(|e| format!("the {cmd} command is malformed: {e}"))?;
        // serde lets fields past a field-less variant through: they are refused here alike.
        let fields = serde_json::to_value(&command).map_err(|e| format!("the {cmd} command: {e}"))?;
        if let (Some(sent), Some(known)) = (value.as_object(), fields.as_object())
            && let Some(extra) = sent.keys().find(|k| !known.contains_key(*k))
        {
            return Err(format!("the {cmd} command is malformed: unknown field `{extra}`"));
        }
        Ok(command)
    }
}

/// A text message to the page, tagged by `"type"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ToPage {
    /// The greeting, and the answer to a change of model.
    Hello(Hello),
    /// What one frame did.
    Frame(FrameReport),
    /// A spotted gesture with the robot's answer.
    Event(EventReport),
    /// The takes kept, after a take, a deletion or a choice of what is taught.
    Take(Takes),
    /// A model trained on the takes, recognising from now on.
    Trained(Trained),
    /// The taught model saved.
    Saved {
        /// Its name in the store.
        name: String,
        /// Where the page downloads it.
        download: String,
    },
    /// An error for this tab only.
    Error {
        /// What went wrong and what to do.
        message: String,
    },
}

impl ToPage {
    /// An error for this tab.
    pub fn error(message: impl Into<String>) -> ToPage {
        ToPage::Error { message: message.into() }
    }

    /// As the text message sent.
    pub fn to_text(&self) -> String {
        // Every field is a string-keyed map, a number or a string: writing cannot fail, and if it
        // ever did the page is told so rather than sent nothing.
        serde_json::to_string(self).unwrap_or_else(|e| {
            format!("{{\"type\":\"error\",\"message\":\"the server could not write its answer: {e}\"}}")
                .replace('\n', " ")
        })
    }
}

/// The models offered and the one in use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// Every model name of the store.
    pub models: Vec<String>,
    /// The model this tab recognises with.
    pub model: String,
    /// Its classes (none when the store has no such model).
    pub classes: Vec<String>,
    /// True when the model follows a hand (its events carry a fingertip path).
    pub tracks_hand: bool,
    /// The HOAP-2 standing, [`super::robot::LANDMARKS`]' positions, metres.
    pub rest_pose: Vec<[f32; 3]>,
    /// True when the robot can copy the person's arms (the body models are installed).
    pub copies: bool,
    /// True while it does.
    pub copying: bool,
}

/// What one frame did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameReport {
    /// The frame's number among those received (dropped ones included), from 0.
    pub seq: u64,
    /// Stream time, s.
    pub t: f64,
    /// The engine's phase after it.
    pub phase: Phase,
    /// Motion cue: share of pixels changed from the previous frame.
    pub motion: f64,
    /// Motion cue: share of pixels away from the rest background.
    pub away: f64,
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// The moving region's box `[x0, y0, x1, y1]`, 0..1 of the frame.
    pub region: Option<[f64; 4]>,
    /// Its fingertip `[x, y]`, 0..1 of the frame (fingertip models).
    pub tip: Option<[f64; 2]>,
    /// True when `tip` is the followed hand landmarks' fingertip.
    pub tip_followed: bool,
    /// Time from the frame's arrival to this report, ms.
    pub ms: f64,
    /// Frames dropped so far because the engine was busy.
    pub dropped: u64,
    /// Messages refused so far by the rate limit.
    pub limited: u64,
    /// True while a take is recorded.
    pub recording: bool,
    /// The robot copying the person: its newest pose, when it copies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_pose: Option<RobotPose>,
}

/// The copying robot's pose for one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotPose {
    /// Stream time of the frame it copies, s.
    pub t: f64,
    /// True when a body was seen in that frame (else the robot holds, then goes back to standing).
    pub seen: bool,
    /// [`super::robot::LANDMARKS`]' positions, metres.
    pub points: Vec<[f32; 3]>,
    /// From the frame's arrival to this pose, ms.
    pub delay_ms: f64,
}

/// A spotted gesture with the robot's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventReport {
    /// Stream time of the gesture's first frame, s.
    pub start: f64,
    /// Stream time of its last frame, s.
    pub end: f64,
    /// The recognised class; `None`: unknown gesture.
    pub label: Option<String>,
    /// Why it is unknown, when it is.
    pub reason: Option<String>,
    /// Every class's score, best first; `None` where JSON has no number (an impossible class).
    pub scores: Vec<(String, Option<f64>)>,
    /// True when the scores are distances.
    pub lower_is_better: bool,
    /// From the gesture's last frame to the event, ms.
    pub latency_ms: f64,
    /// The tracker's fingertip path over the gesture, 0..1 of the frame (tracked models).
    pub path: Option<Vec<[f64; 2]>>,
    /// The body and hands the holistic tracker saw over a sign (sign models), for the page to
    /// draw.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<crate::live::SeenBody>,
    /// What the robot does.
    pub robot: RobotAnswer,
    /// The engine's counts so far.
    pub stats: LiveStats,
}

impl EventReport {
    /// The report of `e`, whose scores are distances when `lower_is_better`.
    pub fn new(e: &SpottedEvent, lower_is_better: bool, robot: RobotAnswer, stats: LiveStats) -> EventReport {
        EventReport {
            start: e.start,
            end: e.end,
            label: e.label.clone(),
            reason: e.reason.clone(),
            scores: e.scores.iter().map(|(c, s)| (c.clone(), finite(*s))).collect(),
            lower_is_better,
            latency_ms: e.latency_ms,
            path: e.path.as_ref().map(|p| p.points.clone()),
            body: e.body.clone(),
            robot,
            stats,
        }
    }
}

/// The takes kept so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Takes {
    /// What is taught.
    pub kind: TeachKind,
    /// Takes kept per gesture.
    pub takes: BTreeMap<String, usize>,
    /// The tracker that follows the hand in pointing takes (`None` for signs).
    pub tracker: Option<TrackMethod>,
    /// The take just kept, when one was.
    pub last: Option<TakeKept>,
}

/// A take just kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TakeKept {
    /// Its gesture.
    pub gesture: String,
    /// Its frames.
    pub frames: usize,
}

/// A model trained on the takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trained {
    /// Takes trained on per gesture.
    pub takes: BTreeMap<String, usize>,
    /// True when the model says "unknown" beyond the takes' spread (three takes a gesture or more).
    pub rejects: bool,
}

/// `GET /api/models`: the models offered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelList {
    /// Every model, by name.
    pub models: Vec<ModelEntry>,
    /// The one a page starts with.
    pub default: String,
}

/// One model offered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelEntry {
    /// Its name.
    pub name: String,
    /// Its classes.
    pub classes: Vec<String>,
}

/// An HTTP request refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HttpError {
    /// What went wrong and what to do.
    pub error: String,
}

/// `POST /api/recognize`: an uploaded video recognised, tracked, and the robot's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recognised {
    /// The recognised class; `None`: unknown gesture.
    pub label: Option<String>,
    /// One line saying what was recognised and, for an unknown gesture, why.
    pub verdict: String,
    /// Every class's score, best first; `None` where JSON has no number.
    pub ranked: Vec<(String, Option<f64>)>,
    /// True when the scores are distances.
    pub lower_is_better: bool,
    /// The model's pipeline, by name.
    pub features: String,
    /// Decoding time, ms.
    pub decode_ms: f64,
    /// Feature extraction time, ms.
    pub feature_ms: f64,
    /// Classification time, ms.
    pub classify_ms: f64,
    /// The hand's track, when tracking worked.
    pub track: Option<TrackView>,
    /// Why the video could not be tracked, when it could not.
    pub track_error: Option<String>,
    /// The overlay animation, a base64 GIF.
    pub overlay_gif: Option<String>,
    /// Why no overlay was drawn, when none was.
    pub overlay_error: Option<String>,
    /// What the robot does.
    pub robot: RobotAnswer,
    /// The HOAP-2 standing, for the page to draw first.
    pub rest_pose: Vec<[f32; 3]>,
}

/// The hand's track through an upload.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackView {
    /// How tracking went.
    pub status: TrackStatus,
    /// Frame width, pixels.
    pub width: usize,
    /// Frame height, pixels.
    pub height: usize,
    /// Frames a second.
    pub fps: f64,
    /// Per frame, the fingertip and the hand's box, pixels.
    pub frames: Vec<TrackedFrame>,
    /// The fingertip path, pixels.
    pub path: Vec<[f64; 2]>,
}

/// One frame of a [`TrackView`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackedFrame {
    /// The fingertip `[x, y]`.
    pub tip: Option<[f64; 2]>,
    /// The hand's box `[x0, y0, x1, y1]`.
    #[serde(rename = "box")]
    pub bbox: Option<[f64; 4]>,
    /// True when the frame's fingertip is on the path.
    pub in_path: bool,
}

/// `v`, or `None` where JSON has no number (infinities, NaN).
pub fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

#[cfg(test)]
#[path = "protocol_tests.rs"]
mod tests;
