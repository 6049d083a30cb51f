//! Recognition: a [`Recognizer`] is built once from a [`Model`] and recognises gestures one after
//! another, from inputs to decode (files, frame folders, streams, series files) or from frames
//! fed one at a time, keeping its planned feature extractor between them.
//!
//! ```no_run
//! use mudra::model::Model;
//! use mudra::recognize::Recognizer;
//!
//! let model = Model::load("gestures.json".as_ref())?;
//! let mut recognizer = Recognizer::new(model)?;
//! for take in ["take1.mp4", "take2.mp4"] {
//!     let r = recognizer.recognize(take)?;
//!     println!("{take}: {}", r.label.as_deref().unwrap_or("unknown gesture"));
//! }
//! # Ok::<(), mudra::Error>(())
//! ```

use std::time::Instant;

use serde::Serialize;

use crate::decision::{Decision, Prediction};
use crate::frame::RgbFrame;
use crate::model::Model;
use crate::pipeline::{Extracted, Planned};
use crate::track::{ShapeCue, Track};
use crate::{Error, Result};

/// One recognised gesture with its costs.
#[derive(Clone, Debug, Serialize)]
pub struct Recognition {
    /// The recognised class name, or `None` for an unknown gesture.
    pub label: Option<String>,
    pub prediction: Prediction,
    /// Why the pipeline's own evidence rejected the gesture (a tracked hand that is open and
    /// matches ambiguously), when it did.
    pub rejected_because: Option<String>,
    /// The tracked hand's shape, for tracking pipelines.
    pub hand: Option<ShapeCue>,
    /// The track the path came from, for tracking pipelines (not serialised: overlays draw it).
    #[serde(skip)]
    pub track: Option<Track>,
    pub decode_ms: f64,
    pub feature_ms: f64,
    pub classify_ms: f64,
}

impl Recognition {
    /// Decides on an extracted sample with `model` and times the classification.
    pub fn of(model: &Model, e: Extracted) -> Result<Recognition> {
        let t = Instant::now();
        let Decision { prediction, rejected_because } =
            model.decide_sequence(&e.sequence, e.hand.as_ref())?;
        let classify_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(Recognition {
            label: prediction.label.map(|l| model.classes[l].clone()),
            prediction,
            rejected_because,
            hand: e.hand,
            track: e.track,
            decode_ms: e.decode_ms,
            feature_ms: e.feature_ms,
            classify_ms,
        })
    }

    /// The classes of `model` from best to worst score, with their scores.
    pub fn ranked<'m>(&self, model: &'m Model) -> Vec<(&'m str, f64)> {
        let p = &self.prediction;
        let mut order: Vec<usize> = (0..model.classes.len().min(p.scores.len())).collect();
        order.sort_by(|&x, &y| {
            let (a, b) = (p.scores[x], p.scores[y]);
            if p.kind.lower_is_better() { a.total_cmp(&b) } else { b.total_cmp(&a) }
        });
        order.into_iter().map(|c| (model.classes[c].as_str(), p.scores[c])).collect()
    }

    /// One line saying what was recognised and, for an unknown gesture, why.
    pub fn verdict(&self, model: &Model) -> String {
        let p = &self.prediction;
        let nearest = &model.classes[p.best];
        match (&self.label, &self.rejected_because, p.threshold) {
            (Some(l), _, _) => l.clone(),
            (None, Some(why), _) => format!("unknown gesture (nearest: {nearest}; {why})"),
            (None, None, Some(t)) => format!(
                "unknown gesture (nearest: {nearest}, score {:.4} beyond its threshold {t:.4})",
                p.scores[p.best]
            ),
            (None, None, None) => format!("unknown gesture (nearest: {nearest})"),
        }
    }

    /// The recognition as one JSON object (every class's score by name; JSON has no infinities,
    /// so an impossible class scores null).
    pub fn to_json(&self, model: &Model) -> serde_json::Value {
        let number = |v: f64| {
            serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
        };
        let scores: serde_json::Map<String, serde_json::Value> =
            model.classes.iter().zip(&self.prediction.scores).map(|(c, s)| (c.clone(), number(*s))).collect();
        serde_json::json!({
            "label": self.label,
            "best": model.classes[self.prediction.best],
            "score_kind": self.prediction.kind,
            "scores": scores,
            "threshold": self.prediction.threshold,
            "rejected_because": self.rejected_because,
            "hand": self.hand,
            "features": model.pipeline.name(),
            "decode_ms": self.decode_ms,
            "feature_ms": self.feature_ms,
            "classify_ms": self.classify_ms,
        })
    }
}

/// A model ready to recognise, with its pipeline planned once.
pub struct Recognizer {
    model: Model,
    planned: Planned,
    /// The frames of the gesture being fed, with the time they took to arrive.
    gesture: Vec<RgbFrame>,
    feeding: Option<Instant>,
}

impl Recognizer {
    /// Checks the model's pipeline and plans it.
    pub fn new(model: Model) -> Result<Recognizer> {
        let planned = Planned::new(model.pipeline.clone())?;
        Ok(Recognizer { model, planned, gesture: Vec::new(), feeding: None })
    }

    /// The model it recognises with.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Recognises the gesture in `input`: a video file, frame folder, URL or camera for video
    /// models, a series text file for series models, either for fingertip models.
    pub fn recognize(&mut self, input: &str) -> Result<Recognition> {
        let extracted = self.planned.input(input)?;
        Recognition::of(&self.model, extracted)
    }

    /// Adds the next frame of the gesture being fed (any size, the same for all its frames).
    pub fn push_frame(&mut self, frame: RgbFrame) -> Result<()> {
        if let Some(first) = self.gesture.first()
            && (first.width, first.height) != (frame.width, frame.height)
        {
            return Err(Error::data(format!(
                "frame {} is {}x{}, the gesture's first frame {}x{}: feed one gesture at one size",
                self.gesture.len(),
                frame.width,
                frame.height,
                first.width,
                first.height
            )));
        }
        self.feeding.get_or_insert_with(Instant::now);
        self.gesture.push(frame);
        Ok(())
    }

    /// Frames fed since the last [`Recognizer::finish_gesture`] or [`Recognizer::clear`].
    pub fn frames_fed(&self) -> usize {
        self.gesture.len()
    }

    /// Recognises the frames fed so far as one gesture, filmed at `fps` frames a second, and
    /// starts the next gesture empty. The decoding time reported is the time from the first fed
    /// frame to this call.
    pub fn finish_gesture(&mut self, fps: f64) -> Result<Recognition> {
        let frames = std::mem::take(&mut self.gesture);
        let fed_ms = self.feeding.take().map_or(0.0, |t| t.elapsed().as_secs_f64() * 1e3);
        let extracted = self.planned.rgb_frames(&frames, fps, fed_ms)?;
        Recognition::of(&self.model, extracted)
    }

    /// Drops the frames fed so far.
    pub fn clear(&mut self) {
        self.gesture.clear();
        self.feeding = None;
    }
}
