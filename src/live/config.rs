//! The live engine's settings: when a movement starts and ends, how long a gesture may last, and
//! how much of the stream around it the recogniser sees. Every time is in seconds of stream time
//! (so a file played at full speed spots exactly what it spots in real time) and every motion
//! level is a fraction of the working frame's pixels.

use serde::{Deserialize, Serialize};

use crate::pipeline::PipelineConfig;
use crate::{Error, Result};

/// How the engine spots gestures. [`LiveConfig::for_pipeline`] gives the defaults for a model's
/// kind of pipeline; every field can then be changed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LiveConfig {
    /// Width of the motion measure's working frame, pixels (8..=640); the height keeps the aspect.
    pub motion_width: usize,
    /// Motion is the change over this many seconds (the frame nearest that far back), so that
    /// the levels below mean the same at any frame rate (0..=1; 1/15 s is usual).
    pub motion_lag_s: f64,
    /// A working pixel has changed when its gray level moved by more than this (1..=255), after
    /// the frame's overall brightness change is taken out.
    pub pixel_threshold: f64,
    /// A movement starts when at least this share of the pixels changed since the last frame ...
    pub start_motion: f64,
    /// ... in this many consecutive frames (1..=30): a single-frame flash is no movement.
    pub start_frames: usize,
    /// A movement goes on while at least this share changes (hysteresis: at most `start_motion`).
    pub stop_motion: f64,
    /// The movement has ended after this long below `stop_motion`.
    pub quiet_s: f64,
    /// Whole-frame gestures end in the rest pose: the movement ends only once the frame is back
    /// near the rest background learned before it ([`LiveConfig::rest_share`]), so that a hold in
    /// the middle of a sign does not cut it in two. Off for tracked hands (a head-worn camera
    /// has no rest frame).
    pub rest_check: bool,
    /// Back at rest: the share of pixels away from the rest background is at most this fraction
    /// of the largest share seen during the movement (0..=1) ...
    pub rest_share: f64,
    /// ... or the scene has been still this long whatever it shows (a gesture that ends elsewhere,
    /// a light switched on); the rest background is then learned anew.
    pub hold_max_s: f64,
    /// Sign models: a movement still for `quiet_s` but not back at the rest background also ends
    /// when the body tracker's pose has both wrists at or below this line, shoulder widths below
    /// the shoulders (the signer's hands rest: `live::body_rest`); `None` waits `hold_max_s`.
    pub body_rest_line: Option<f64>,
    /// The rest background follows the idle scene with this time constant (seconds).
    pub background_s: f64,
    /// A frame where at least this share changed since the previous frame is a cut (another
    /// scene): it ends a movement under way, the frames before it are not shown to the
    /// recogniser of the next one, and the rest background starts again from it.
    pub cut_motion: f64,
    /// Movements shorter than this are ignored (a twitch, a flicker).
    pub min_s: f64,
    /// A movement longer than this is reported as an unknown gesture and not recognised.
    pub max_s: f64,
    /// After an event, a movement starting within this time is taken as the same gesture's tail
    /// and ignored.
    pub refractory_s: f64,
    /// The recogniser also sees this much of the still stream before the movement ...
    pub preroll_s: f64,
    /// ... and this much after it (at most what has arrived when the end is decided: `quiet_s`).
    pub postroll_s: f64,
    /// An event starts this much before the movement's first moving frame: a gesture's slow
    /// first moment (a minimum-jerk start) changes too few pixels to pass `stop_motion`. Only
    /// the reported start moves; the recogniser's frames are the pre-roll's.
    pub lead_s: f64,
    /// An event ends this much after the movement's last moving frame (its slow last moment).
    pub lag_s: f64,
}

impl Default for LiveConfig {
    /// The whole-frame defaults (the seeds' signs: bursts between rest poses).
    fn default() -> Self {
        LiveConfig {
            motion_width: 40,
            motion_lag_s: 1.0 / 15.0,
            pixel_threshold: 25.0,
            // Chosen, with lead_s and lag_s, on a synthetic System A stream of unseen performers
            // (seed 1): 0.006 / 0.003 missed small signs (AFRAID) entirely.
            start_motion: 0.004,
            start_frames: 2,
            stop_motion: 0.002,
            quiet_s: 0.15,
            rest_check: true,
            rest_share: 0.3,
            hold_max_s: 1.2,
            body_rest_line: None,
            background_s: 0.3,
            // Chosen on EgoGestAR videos 1-5 joined (seed 1): where one clip gave way to another
            // 0.47 or more of the pixels changed in 52 of 54 cuts, a moving head-worn camera or
            // hand at most 0.30.
            cut_motion: 0.4,
            min_s: 0.4,
            max_s: 8.0,
            refractory_s: 0.2,
            preroll_s: 0.25,
            postroll_s: 0.25,
            lead_s: 0.2,
            lag_s: 0.067,
        }
    }
}

impl LiveConfig {
    /// The defaults for a model's pipeline: whole-frame models end movements in the rest pose;
    /// tracked-hand models (fingertip paths, hand histograms, hand shapes) end them when the hand has been
    /// still or gone a little longer, and show the tracker the movement itself.
    pub fn for_pipeline(pipeline: &PipelineConfig) -> LiveConfig {
        if pipeline.tracker().is_none() {
            return LiveConfig::default();
        }
        let tracked = LiveConfig {
            rest_check: false,
            // The levels the EgoGestAR figures were measured with (not re-tuned).
            start_motion: 0.006,
            stop_motion: 0.003,
            // A pointing hand drawing slowly moves a fraction of a working pixel a frame:
            // measured over 0.2 s it shows. Chosen on EgoGestAR videos 1-5 joined (seed 1):
            // event F1 0.59 at 1/15 s, 0.83 at 0.2 s, 0.80 at 0.33 s (classical tracker).
            motion_lag_s: 0.2,
            quiet_s: 0.3,
            preroll_s: 0.1,
            postroll_s: 0.0,
            // Not calibrated for tracked hands: the events are the moving stretch.
            lead_s: 0.0,
            lag_s: 0.0,
            min_s: 0.5,
            max_s: 10.0,
            ..LiveConfig::default()
        };
        match pipeline {
            PipelineConfig::Sign { features, .. } => LiveConfig::for_signs(tracked, features.rest),
            _ => tracked,
        }
    }

    /// Sign models' settings from the tracked-hand ones: a sign holds still in its middle with
    /// the hands raised (ArSL's `university`: 0.8 s) and ends with them brought down, so a
    /// movement ends back at rest (the whole frame's, or the pose's below the sign feature's
    /// rest line `rest`), a hold away from it only after `hold_max_s`. Chosen on the ArSL streams
    /// of signers user01, user03, user05 (docs/MEASUREMENTS.md), reported on the others': the
    /// pose's line anywhere in 0.6..=1.0 and `quiet_s` in 0.15..=0.45 scored the same; without
    /// the pose a hold of 1.2 s was needed and each sign's event came 1.9 s after its end.
    fn for_signs(tracked: LiveConfig, rest: f64) -> LiveConfig {
        LiveConfig { rest_check: true, body_rest_line: Some(rest), hold_max_s: 2.0, ..tracked }
    }

    /// Checks every setting; the message names the bad one and its range.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, range: &str, v: String| {
            Err(Error::config(format!("live: {name} is {v}; it must be {range}")))
        };
        if !(8..=640).contains(&self.motion_width) {
            return bad("motion_width", "8..=640 pixels (40 is usual)", self.motion_width.to_string());
        }
        if !(1..=30).contains(&self.start_frames) {
            return bad("start_frames", "1..=30 (2 is usual)", self.start_frames.to_string());
        }
        for (name, v, lo, hi) in [
            ("motion_lag_s", self.motion_lag_s, 0.0, 1.0),
            ("pixel_threshold", self.pixel_threshold, 1.0, 255.0),
            ("start_motion", self.start_motion, 1e-6, 1.0),
            ("stop_motion", self.stop_motion, 0.0, 1.0),
            ("quiet_s", self.quiet_s, 0.0, 60.0),
            ("rest_share", self.rest_share, 0.0, 1.0),
            ("hold_max_s", self.hold_max_s, 0.0, 600.0),
            ("background_s", self.background_s, 0.0, 600.0),
            ("cut_motion", self.cut_motion, 0.0, 1.0),
            ("min_s", self.min_s, 0.0, 600.0),
            ("max_s", self.max_s, 0.01, 600.0),
            ("refractory_s", self.refractory_s, 0.0, 600.0),
            ("preroll_s", self.preroll_s, 0.0, 10.0),
            ("postroll_s", self.postroll_s, 0.0, 10.0),
            ("lead_s", self.lead_s, 0.0, 2.0),
            ("lag_s", self.lag_s, 0.0, 2.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return bad(name, &format!("a number in [{lo}, {hi}]"), v.to_string());
            }
        }
        if self.stop_motion > self.start_motion {
            return bad(
                "stop_motion",
                &format!("at most start_motion ({}): the hysteresis needs stop <= start", self.start_motion),
                self.stop_motion.to_string(),
            );
        }
        if let Some(line) = self.body_rest_line.filter(|l| !(l.is_finite() && *l > 0.0 && *l <= 5.0)) {
            return bad("body_rest_line", "a number in (0, 5] shoulder widths, or null", line.to_string());
        }
        if self.min_s >= self.max_s {
            return bad("min_s", &format!("below max_s ({})", self.max_s), self.min_s.to_string());
        }
        Ok(())
    }

    /// `self` with the settings that the JSON object in `path` names replaced (the others keep
    /// their values, so a file can change one field of a pipeline's defaults), checked.
    pub fn with_file(&self, path: &std::path::Path) -> Result<LiveConfig> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let bad = |m: String| Error::config(format!("live settings {}: {m}", path.display()));
        let given: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let serde_json::Value::Object(given) = given else {
            return Err(bad("expected a JSON object of settings, e.g. {\"quiet_s\": 0.2}".into()));
        };
        let mut merged = serde_json::to_value(self).map_err(|e| bad(e.to_string()))?;
        if let serde_json::Value::Object(m) = &mut merged {
            m.extend(given);
        }
        let cfg: LiveConfig = serde_json::from_value(merged).map_err(|e| bad(e.to_string()))?;
        cfg.validate().map_err(|e| bad(e.to_string()))?;
        Ok(cfg)
    }

    /// Most frames a gesture's buffer holds at `fps` frames a second: the longest movement with
    /// its pre- and post-roll, so that memory stays bounded whatever the stream does.
    pub fn max_frames(&self, fps: f64) -> usize {
        let fps = if fps.is_finite() && fps > 0.0 { fps.min(240.0) } else { 30.0 };
        ((self.max_s + self.preroll_s + self.postroll_s.max(self.quiet_s)) * fps).ceil() as usize + 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        LiveConfig::default().validate().unwrap();
        let tracked = LiveConfig::for_pipeline(&crate::presets::pipeline("fingertip", true).unwrap());
        tracked.validate().unwrap();
        assert!(!tracked.rest_check);
        for (cfg, name) in [
            (LiveConfig { stop_motion: 0.5, ..LiveConfig::default() }, "stop_motion"),
            (LiveConfig { min_s: 9.0, ..LiveConfig::default() }, "min_s"),
            (LiveConfig { quiet_s: f64::NAN, ..LiveConfig::default() }, "quiet_s"),
            (LiveConfig { motion_width: 2, ..LiveConfig::default() }, "motion_width"),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        assert!(LiveConfig::default().max_frames(30.0) >= 240);
    }

    #[test]
    fn sign_models_end_at_rest_and_the_other_pipelines_keep_theirs() {
        let fingertip = LiveConfig::for_pipeline(&crate::presets::pipeline("fingertip", true).unwrap());
        let sign = LiveConfig::for_pipeline(&crate::presets::pipeline("sign", true).unwrap());
        sign.validate().unwrap();
        assert_eq!(
            sign,
            LiveConfig { rest_check: true, body_rest_line: Some(0.85), hold_max_s: 2.0, ..fingertip.clone() }
        );
        // The sign feature's own rest line is the pose's.
        let mut lower = crate::presets::pipeline("sign", true).unwrap();
        if let PipelineConfig::Sign { features, .. } = &mut lower {
            features.rest = 1.1;
        }
        assert_eq!(LiveConfig::for_pipeline(&lower).body_rest_line, Some(1.1));
        for name in ["fingertip", "handshape", "hand-orientation", "orientation"] {
            let cfg = LiveConfig::for_pipeline(&crate::presets::pipeline(name, true).unwrap());
            assert_eq!(cfg.body_rest_line, None, "{name}");
        }
        assert!(!fingertip.rest_check && fingertip.hold_max_s == LiveConfig::default().hold_max_s);
        let bad = LiveConfig { body_rest_line: Some(0.0), ..sign };
        assert!(bad.validate().unwrap_err().to_string().contains("body_rest_line"));
    }

    #[test]
    fn a_settings_file_changes_only_what_it_names() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("live.json");
        let base = LiveConfig::for_pipeline(&crate::presets::pipeline("fingertip", true).unwrap());
        std::fs::write(&path, r#"{"quiet_s": 0.2}"#).unwrap();
        let cfg = base.with_file(&path).unwrap();
        assert_eq!(cfg, LiveConfig { quiet_s: 0.2, ..base.clone() });
        for (text, says) in [
            (r#"{"quiet": 0.2}"#, "unknown field"),
            (r#"{"quiet_s": -1}"#, "quiet_s"),
            ("[1]", "JSON object"),
            ("{", "EOF"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = base.with_file(&path).unwrap_err().to_string();
            assert!(e.contains(says) && e.contains("live.json"), "{text}: {e}");
        }
        assert_eq!(LiveConfig::default().max_frames(f64::NAN), LiveConfig::default().max_frames(30.0));
    }
}
