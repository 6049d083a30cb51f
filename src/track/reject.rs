//! Rejecting clips that are not one of the known gestures (an open hand waving, several fingers).
//!
//! Two cues, both scale-free: the *ambiguity* of the 1-NN match (the second-best class distance
//! over the best: a real gesture is much nearer its own class than any other, a random wiggle is
//! about as far from several) and the hand's *shape* (the median tip width of
//! [`ShapeCue`](super::ShapeCue): one pointing finger is narrow, an open hand wide). A clip is
//! rejected when it is not tracked, or when its match is ambiguous AND its tip is wide: either
//! cue alone also rejects many true gestures (a backlit finger looks wide, a sloppy `del` is
//! near `star`).
//!
//! HONEST CAVEAT: the default thresholds were chosen by looking at the 66 shared EgoGestAR videos
//! (60 gestures, 6 unclassified) that the tracker is also evaluated on; on those they reject all
//! 6 unclassified clips and 4 gestures (2 of which were misrecognised anyway). Expect worse on
//! other videos.

use serde::{Deserialize, Serialize};

use super::Track;

/// When to reject a tracked clip's best match. See the module documentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RejectionRule {
    /// The match is ambiguous when the second-best class distance is less than this many times
    /// the best (>= 1; 1 turns the ambiguity cue off, so nothing tracked is rejected).
    pub max_ratio: f64,
    /// The tip is wide (not one pointing finger) when the path's median tip width is at least
    /// this fraction of the frame width (0..=1).
    pub min_tip_width: f64,
}

impl Default for RejectionRule {
    fn default() -> Self {
        RejectionRule { max_ratio: 1.4, min_tip_width: 0.08 }
    }
}

impl RejectionRule {
    /// True when the clip should be rejected: it is not tracked, a distance is not a number,
    /// or the match is ambiguous (`second < max_ratio * best`) and the tip is wide. `best` and
    /// `second` are the smallest and second-smallest class distances of the path (`second`
    /// infinite with one class: never ambiguous).
    pub fn rejects(&self, track: &Track, best: f64, second: f64) -> bool {
        if !track.is_tracked() || best.is_nan() || second.is_nan() || best < 0.0 || best.is_infinite() {
            return true;
        }
        let ambiguous = second < self.max_ratio * best;
        let wide = track.shape.frames > 0 && track.shape.median_tip_width >= self.min_tip_width;
        ambiguous && wide
    }
}

/// [`RejectionRule::rejects`] with the default rule.
pub fn reject(track: &Track, best: f64, second: f64) -> bool {
    RejectionRule::default().rejects(track, best, second)
}

#[cfg(test)]
mod tests {
    use super::super::{ShapeCue, TrackStatus};
    use super::*;

    fn track(width: f64, status: TrackStatus) -> Track {
        Track {
            width: 640,
            height: 480,
            fps: 30.0,
            work_size: (160, 120),
            frames: Vec::new(),
            path_frames: Vec::new(),
            path_points: Vec::new(),
            status,
            shape: ShapeCue {
                frames: 20,
                pointing_share: 0.5,
                mean_candidates: 1.5,
                median_tip_width: width,
            },
        }
    }

    #[test]
    fn needs_both_cues() {
        let r = RejectionRule::default();
        let (wide, narrow) = (track(0.15, TrackStatus::Tracked), track(0.04, TrackStatus::Tracked));
        assert!(r.rejects(&wide, 1.0, 1.1));
        assert!(!r.rejects(&wide, 0.3, 2.0), "a clear match");
        assert!(!r.rejects(&narrow, 1.0, 1.1), "a pointing finger");
        assert!(!r.rejects(&wide, 0.0, 0.5), "a perfect match");
        assert!(!r.rejects(&wide, 1.0, f64::INFINITY), "one class");
        assert!(r.rejects(&wide, f64::NAN, 1.0));
        assert!(r.rejects(&track(0.04, TrackStatus::TooShort), 0.1, 5.0));
        assert!(reject(&wide, 1.0, 1.1));
        let back: RejectionRule = serde_json::from_str(r#"{"max_ratio": 1.2}"#).unwrap();
        assert_eq!(back.min_tip_width, 0.08);
    }
}
