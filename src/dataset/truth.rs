//! The truth file of a continuous stream: where each gesture and each non-gesture movement lies.
//! Below both the stream's makers (`synth::continuous`, `live::joined`) and its readers (`live`,
//! `evaluate::spotting`), which is why it is a dataset's part and not the live engine's.
//!
//! One versioned JSON document, written beside the video as `VIDEO.truth.json`:
//!
//! ```json
//! {
//!   "format": "mudra-truth",
//!   "version": 1,
//!   "fps": 15.0,
//!   "duration_s": 600.0,
//!   "segments": [
//!     {"start": 1.6, "end": 4.2, "label": "ABOVE"},
//!     {"start": 6.0, "end": 7.4, "label": null}
//!   ]
//! }
//! ```
//!
//! Times are seconds from the stream's first frame; `end` is the time of a segment's last frame.
//! A `label` of `null` marks a movement that is no gesture (fidgeting, a hand passing, an
//! `unclassified` clip); the gaps between segments are rests. A segment may name its `source`
//! (a joined stream's clip); readers that do not know it ignore it. Segments are sorted by start and do
//! not overlap. `duration_s` is the stream's length (frames / fps), so that the rest after the
//! last segment counts too.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// One stretch of a stream's truth: a gesture of a class, or a non-gesture movement
/// (`label: None`: fidgeting, a hand passing, an `unclassified` clip). Rests are the gaps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Start time in seconds from the stream's start.
    pub start: f64,
    /// End time in seconds.
    pub end: f64,
    /// The class, or `None` for a movement that is no gesture.
    pub label: Option<String>,
    /// Where it came from, when known (a joined stream's clip), so a miss can be looked at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// The `format` field of every truth file.
pub const TRUTH_FORMAT: &str = "mudra-truth";
/// The version this build reads and writes.
pub const TRUTH_VERSION: u32 = 1;

/// A stream's truth: its frame rate, length and segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Always [`TRUTH_FORMAT`].
    pub format: String,
    /// Always [`TRUTH_VERSION`] for files this build writes.
    pub version: u32,
    /// Frames per second of the stream.
    pub fps: f64,
    /// Length of the stream in seconds (frame count / fps).
    pub duration_s: f64,
    /// Gestures and non-gesture movements, sorted by start, not overlapping.
    pub segments: Vec<Segment>,
}

impl Truth {
    /// A truth of the current format and version; checked as [`Truth::validate`] does.
    pub fn new(fps: f64, duration_s: f64, segments: Vec<Segment>) -> Result<Truth> {
        let t = Truth { format: TRUTH_FORMAT.into(), version: TRUTH_VERSION, fps, duration_s, segments };
        t.validate().map_err(Error::data)?;
        Ok(t)
    }

    /// Checks the rate, the length and every segment; the message says which value is wrong.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(format!("fps = {} must be in (0, 1000]", self.fps));
        }
        if !(self.duration_s.is_finite() && self.duration_s >= 0.0) {
            return Err(format!("duration_s = {} must be a length in seconds, 0 or more", self.duration_s));
        }
        let mut prev_end = f64::NEG_INFINITY;
        for (i, s) in self.segments.iter().enumerate() {
            if !(s.start.is_finite() && s.end.is_finite() && s.start >= 0.0 && s.end >= s.start) {
                return Err(format!(
                    "segment {i}: start {} and end {} must satisfy 0 <= start <= end",
                    s.start, s.end
                ));
            }
            if s.start < prev_end {
                return Err(format!(
                    "segment {i} starts at {} before the previous one ends ({prev_end}): sort the segments and do not overlap them",
                    s.start
                ));
            }
            // Half a frame of slack: the last segment may end on the last frame.
            if s.end > self.duration_s + 0.5 / self.fps {
                return Err(format!(
                    "segment {i} ends at {} after the stream ({} s)",
                    s.end, self.duration_s
                ));
            }
            if s.label.as_deref().is_some_and(|l| l.trim().is_empty()) {
                return Err(format!("segment {i}: a label must not be empty (use null for a non-gesture)"));
            }
            prev_end = s.end;
        }
        Ok(())
    }

    /// Reads and checks a truth file. Errors name the file and say what is wrong: not JSON (with
    /// line and column), another format or version, or a bad value.
    pub fn load(path: &Path) -> Result<Truth> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Truth::parse(&text, path)
    }

    /// Parses a truth document; `path` only names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Truth> {
        let bad = |m: String| Error::input(path, m);
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            bad(format!("is not a truth file: broken JSON at line {}, column {}: {e}", e.line(), e.column()))
        })?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(TRUTH_FORMAT) => {}
            Some(other) => {
                return Err(bad(format!("is a {other:?} file, not a {TRUTH_FORMAT:?} truth file")));
            }
            None => {
                return Err(bad(format!("has no \"format\": \"{TRUTH_FORMAT}\" field: not a truth file")));
            }
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == TRUTH_VERSION as u64 => {}
            Some(v) => {
                return Err(bad(format!(
                    "is truth format version {v}; this build reads version {TRUTH_VERSION}"
                )));
            }
            None => return Err(bad("has no numeric \"version\" field".into())),
        }
        let truth: Truth =
            serde_json::from_value(value).map_err(|e| bad(format!("is not a valid truth file: {e}")))?;
        truth.validate().map_err(bad)?;
        Ok(truth)
    }

    /// Writes the truth atomically (pretty JSON): a reader never sees half a file.
    pub fn save(&self, path: &Path) -> Result<()> {
        self.validate().map_err(|m| Error::input(path, m))?;
        let mut text = serde_json::to_string_pretty(self).map_err(|e| Error::data(e.to_string()))?;
        text.push('\n');
        crate::util::atomic_write(path, text.as_bytes())
    }
}

/// The truth file that goes with a video: `VIDEO.truth.json` beside it.
pub fn truth_path_for(video: &Path) -> PathBuf {
    let mut name = video.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".truth.json");
    video.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(start: f64, end: f64, label: Option<&str>) -> Segment {
        Segment { start, end, label: label.map(str::to_string), source: None }
    }

    #[test]
    fn round_trips_through_a_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("s.mp4.truth.json");
        let t = Truth::new(15.0, 10.0, vec![seg(1.0, 2.5, Some("ABOVE")), seg(3.0, 4.0, None)]).unwrap();
        t.save(&p).unwrap();
        assert_eq!(Truth::load(&p).unwrap(), t);
        assert_eq!(truth_path_for(Path::new("a/s.mp4")), Path::new("a/s.mp4.truth.json"));
    }

    #[test]
    fn bad_files_say_what_is_wrong() {
        let p = Path::new("x.truth.json");
        let e = |s: &str| Truth::parse(s, p).unwrap_err().to_string();
        assert!(e("{").contains("line 1"), "{}", e("{"));
        assert!(e(r#"{"format":"mudra-model","version":2}"#).contains("not a \"mudra-truth\""));
        assert!(e(r#"{"format":"mudra-truth","version":7}"#).contains("version 7"));
        assert!(e(r#"{"format":"mudra-truth","version":1,"fps":15}"#).contains("not a valid truth file"));
        let overlap = r#"{"format":"mudra-truth","version":1,"fps":15,"duration_s":9,
            "segments":[{"start":1,"end":3,"label":"A"},{"start":2,"end":4,"label":null}]}"#;
        assert!(e(overlap).contains("segment 1"), "{}", e(overlap));
        let past = r#"{"format":"mudra-truth","version":1,"fps":15,"duration_s":2,
            "segments":[{"start":1,"end":3,"label":"A"}]}"#;
        assert!(e(past).contains("after the stream"));
        assert!(Truth::new(0.0, 1.0, vec![]).is_err());
        assert!(Truth::new(10.0, 1.0, vec![seg(0.5, 0.2, None)]).is_err());
    }
}
