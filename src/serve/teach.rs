//! Teaching from the page: takes of named gestures recorded from the camera, each turned into
//! the features of System A's pipeline (30 frames, orientation histograms) as it ends, then a
//! model trained on them.

use std::collections::BTreeMap;

use serde_json::{Value, json};

use crate::classify::Labelled;
use crate::decision::DEFAULT_REJECTION_K;
use crate::frame::{GrayFrame, RgbFrame};
use crate::model::{Model, TrainedOn};
use crate::pipeline::{PipelineConfig, Planned};
use crate::sequence::Sequence;
use crate::source::rgb_to_gray;
use crate::{Error, Result};

/// Longest take, frames (8 s at 30 frames a second).
pub const MAX_TAKE_FRAMES: usize = 240;
/// Fewest frames in a take.
pub const MIN_TAKE_FRAMES: usize = 8;
/// Most takes of one gesture, and most gestures.
pub const MAX_TAKES: usize = 20;

/// The takes recorded so far and the model trained on them.
#[derive(Default)]
pub struct Teacher {
    takes: BTreeMap<String, Vec<Sequence>>,
    current: Option<(String, Vec<GrayFrame>)>,
    trained: Option<Model>,
    planned: Option<Planned>,
}

fn pipeline() -> Result<PipelineConfig> {
    Ok(PipelineConfig::Video {
        preprocess: Default::default(),
        features: crate::presets::video_feature("orientation")?,
    })
}

impl Teacher {
    /// True while a take is recorded.
    pub fn recording(&self) -> bool {
        self.current.is_some()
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
        self.current = Some((gesture.to_string(), Vec::new()));
        Ok(())
    }

    /// Adds a frame to the take under way (kept gray; frames past the longest take are ignored).
    pub fn push(&mut self, frame: RgbFrame, _t: f64) -> Result<()> {
        let Some((_, frames)) = self.current.as_mut() else { return Ok(()) };
        if let Some(first) = frames.first()
            && (first.width, first.height) != (frame.width, frame.height)
        {
            return Err(Error::data("the camera's frame size changed during the take: record it again"));
        }
        if frames.len() < MAX_TAKE_FRAMES {
            let mut g = GrayFrame::new(frame.width, frame.height);
            rgb_to_gray(&frame.data, &mut g.data);
            frames.push(g);
        }
        Ok(())
    }

    /// Ends the take under way and keeps its features; answers with every gesture's take count.
    pub fn end(&mut self) -> Result<Value> {
        let Some((gesture, frames)) = self.current.take() else {
            return Err(Error::data("no take is being recorded"));
        };
        if frames.len() < MIN_TAKE_FRAMES {
            return Err(Error::data(format!(
                "the take of {gesture} has {} frames, fewer than {MIN_TAKE_FRAMES}: record it again",
                frames.len()
            )));
        }
        let planned = match self.planned.as_mut() {
            Some(p) => p,
            None => self.planned.insert(Planned::new(pipeline()?)?),
        };
        let seq = planned.gray_frames(&frames, 0.0)?.sequence;
        self.takes.entry(gesture.clone()).or_default().push(seq);
        Ok(self.summary("take", Some((&gesture, frames.len()))))
    }

    /// Forgets take `index` of `gesture`.
    pub fn delete(&mut self, gesture: &str, index: usize) -> Result<Value> {
        let takes = self
            .takes
            .get_mut(gesture)
            .filter(|t| index < t.len())
            .ok_or_else(|| Error::data(format!("{gesture} has no take {}", index + 1)))?;
        takes.remove(index);
        if takes.is_empty() {
            self.takes.remove(gesture);
        }
        Ok(self.summary("take", None))
    }

    /// Trains on the takes: 1-NN DTW on the orientation histograms, rejecting beyond the
    /// takes' own spread where there are enough takes to measure it.
    pub fn train(&mut self) -> Result<(Model, Value)> {
        if self.takes.len() < 2 {
            return Err(Error::data("teach at least two gestures (one take each or more) before training"));
        }
        let classes: Vec<String> = self.takes.keys().cloned().collect();
        let mut sequences = Vec::new();
        let mut labels = Vec::new();
        for (c, takes) in self.takes.values().enumerate() {
            sequences.extend(takes.iter().cloned());
            labels.extend(std::iter::repeat_n(c, takes.len()));
        }
        let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
        let spec = crate::presets::classifier("dtw")?;
        let trained_on = TrainedOn { dataset: "taught in the browser".into(), samples: sequences.len() };
        let enough = self.takes.values().all(|t| t.len() >= 3);
        let k = enough.then_some(DEFAULT_REJECTION_K);
        let model = Model::fit(pipeline()?, &spec, k, &data, trained_on)?;
        self.trained = Some(model.clone());
        let mut v = self.summary("trained", None);
        v["rejects"] = json!(enough);
        Ok((model, v))
    }

    /// The last model trained.
    pub fn trained(&self) -> Option<&Model> {
        self.trained.as_ref()
    }

    fn summary(&self, kind: &str, last: Option<(&str, usize)>) -> Value {
        let counts: BTreeMap<&str, usize> = self.takes.iter().map(|(g, t)| (g.as_str(), t.len())).collect();
        json!({
            "type": kind,
            "takes": counts,
            "last": last.map(|(g, n)| json!({"gesture": g, "frames": n})),
        })
    }
}
