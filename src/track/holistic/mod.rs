//! A body-and-hands tracker ("holistic"), as MediaPipe's Holistic graph (0.10.14) does it on
//! the CPU, with mudra's own inference (`learned`'s engine) and MediaPipe's models:
//!
//! 1. **Pose detection** (`pose_detect`), only while no body is tracked: the frame
//!    letterboxed to 224x224, 2254 SSD anchors, the first body's two alignment keypoints.
//! 2. **Pose landmarks** (`pose_landmarks`): the rotated body crop (`roi`) resampled to
//!    256x256, 33 landmarks refined by their heatmaps, with visibility and world landmarks; two
//!    auxiliary landmarks place the next frame's crop. A presence below 0.5 loses the body.
//! 3. **Hands from the pose**: each side's pose wrist, pinky and index points give a search
//!    region; the re-crop model (`recrop`) finds the hand's crop in it; the hand landmark model
//!    (`learned`'s, full size) gives its 21 landmarks. A found hand is then followed from its own
//!    landmarks while its wrist stays at the pose's, so the re-crop model runs only when a hand
//!    is lost; the pose names the side, so the hands never swap.
//!
//! [`track_frames`] turns a clip into a [`Track`](crate::track::Track) with
//! [`Track::body`](crate::track::Track::body) filled and the single-hand fields from the hand
//! that moves most. The models are not part of mudra: `scripts/fetch-models.sh` puts them in the
//! model cache ([`HolisticModels::locate`]).
//!
//! Coordinates are image pixels, pixel centres at integers, y growing downward.

mod clip;
mod hand_stage;
mod options;
mod pool;
pub(crate) mod pose_detect;
pub(crate) mod pose_landmarks;
mod pose_stage;
pub(crate) mod recrop;
pub(crate) mod roi;
mod tracker;

use std::path::{Path, PathBuf};

use super::ModelSize;
use super::learned::{FETCH_SCRIPT, landmark_model, models_dir, palm_model};
use crate::{Error, Result};

pub use clip::{dominant_side, track_frames};
pub use hand_stage::HolisticFrame;
pub use options::HolisticOptions;
pub use pool::with_pooled;
pub(crate) use pose_stage::PoseStage;
pub use tracker::{HolisticRuns, HolisticTracker};

/// File names of the holistic tracker's models in the cache.
pub const POSE_DETECTION_MODEL: &str = "pose_detection.tflite";
pub const POSE_LANDMARK_MODEL: &str = "pose_landmark_full.tflite";
pub const HAND_RECROP_MODEL: &str = "hand_recrop.tflite";

/// Where the holistic tracker's models are: MediaPipe Holistic's four, and the full palm
/// detector that looks for a hand the pose does not lead to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HolisticModels {
    pub pose_detection: PathBuf,
    pub pose_landmark: PathBuf,
    pub hand_recrop: PathBuf,
    pub hand_landmark: PathBuf,
    pub palm_detection: PathBuf,
}

impl HolisticModels {
    /// The models in `dir`, with the hand landmark model of size `hand` (MediaPipe's Holistic
    /// runs the full one), or an error naming the missing file and the script that fetches it.
    pub fn in_dir(dir: &Path, hand: ModelSize) -> Result<HolisticModels> {
        let models = HolisticModels {
            pose_detection: dir.join(POSE_DETECTION_MODEL),
            pose_landmark: dir.join(POSE_LANDMARK_MODEL),
            hand_recrop: dir.join(HAND_RECROP_MODEL),
            hand_landmark: dir.join(landmark_model(hand)),
            palm_detection: dir.join(palm_model(ModelSize::Full)),
        };
        for path in [
            &models.pose_detection,
            &models.pose_landmark,
            &models.hand_recrop,
            &models.hand_landmark,
            &models.palm_detection,
        ] {
            if !path.is_file() {
                return Err(Error::input(
                    path,
                    format!(
                        "the holistic tracker's model is missing; run {FETCH_SCRIPT} (it takes MediaPipe's \
                         pose and hand models from PyPI into {}; MUDRA_MODELS chooses another folder), \
                         or use a hand tracker (--tracker learned)",
                        dir.display()
                    ),
                ));
            }
        }
        Ok(models)
    }

    /// The models in [`models_dir`], with the full hand landmark model (MediaPipe's Holistic's).
    pub fn locate() -> Result<HolisticModels> {
        HolisticModels::locate_sized(ModelSize::Full)
    }

    /// The models in [`models_dir`], the hand landmark model of size `hand`.
    pub fn locate_sized(hand: ModelSize) -> Result<HolisticModels> {
        let dir = models_dir().ok_or_else(|| {
            Error::config(format!(
                "no model folder: set MUDRA_MODELS (or HOME) and run {FETCH_SCRIPT} to fill it"
            ))
        })?;
        HolisticModels::in_dir(&dir, hand)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_models_name_the_file_and_the_script_to_run() {
        let dir = tempfile::tempdir().unwrap();
        let err = HolisticModels::in_dir(dir.path(), ModelSize::Full).unwrap_err().to_string();
        assert!(err.contains(FETCH_SCRIPT) && err.contains(POSE_DETECTION_MODEL), "{err}");
        std::fs::write(dir.path().join(POSE_DETECTION_MODEL), b"").unwrap();
        let err = HolisticModels::in_dir(dir.path(), ModelSize::Full).unwrap_err().to_string();
        assert!(err.contains(POSE_LANDMARK_MODEL), "{err}");
    }
}
