//! The Files page's work: an uploaded video written atomically into the server's own temporary
//! folder, recognised with a model, tracked for the overlay, and removed again.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;

use super::protocol::{Recognised, TrackView, TrackedFrame, finite};
use super::robot::{Motions, RobotAnswer};
use crate::classify::Classifier;
use crate::live::event::SeenPath;
use crate::model::Model;
use crate::recognize::Recognizer;
use crate::source::Input;
use crate::track::overlay::{OverlayOptions, write_overlay_video};
use crate::track::{TrackerConfig, track_video};
use crate::{Error, Result};

/// The folder uploads go to, removed with everything in it when dropped.
pub struct UploadDir {
    dir: PathBuf,
    next: AtomicU64,
}

impl UploadDir {
    /// A fresh folder under the system's temporary folder, only for this server.
    pub fn create() -> Result<UploadDir> {
        let base = std::env::temp_dir();
        for k in 0..100u32 {
            let dir = base.join(format!("mudra-serve-{}-{k}", std::process::id()));
            match std::fs::create_dir(&dir) {
                Ok(()) => return Ok(UploadDir { dir, next: AtomicU64::new(0) }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Error::io(&dir, e)),
            }
        }
        Err(Error::config("cannot create a folder for uploads in the temporary folder"))
    }

    /// Writes `bytes` as a new upload (atomically); the file is removed when the guard drops.
    pub fn write(&self, bytes: &[u8]) -> Result<Upload> {
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        let path = self.dir.join(format!("upload-{n}.video"));
        crate::util::atomic_write(&path, bytes)?;
        Ok(Upload { path })
    }
}

impl Drop for UploadDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// One uploaded file, removed when dropped.
pub struct Upload {
    path: PathBuf,
}

impl Upload {
    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Upload {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        let _ = std::fs::remove_file(self.path.with_extension("gif"));
    }
}

/// Recognises the uploaded video with `model` and tracks the hand through it for the overlay:
/// the recognition, the tracker's per-frame boxes and fingertips, the overlay animation as a
/// base64 GIF, and the robot's answer from `motions` (tracing the fingertip path, when the hand was
/// followed, for a gesture the lexicon lacks).
pub fn recognise_upload(upload: &Upload, model: &Model, motions: &Motions) -> Result<Recognised> {
    let spec = upload.path().to_string_lossy().into_owned();
    let mut recognizer = Recognizer::new(model.clone())?;
    let rec = recognizer.recognize(&spec).map_err(|e| {
        Error::data(format!("the upload is not a video mudra can read (ffmpeg could not decode it): {e}"))
    })?;
    let input = Input::File(upload.path().to_path_buf());
    let mut answer = Recognised {
        label: rec.label.clone(),
        verdict: rec.verdict(model),
        ranked: rec.ranked(model).into_iter().map(|(c, s)| (c.to_string(), finite(s))).collect(),
        lower_is_better: model.classifier.kind().lower_is_better(),
        features: model.pipeline.name(),
        decode_ms: rec.decode_ms,
        feature_ms: rec.feature_ms,
        classify_ms: rec.classify_ms,
        track: None,
        track_error: None,
        overlay_gif: None,
        overlay_error: None,
        robot: RobotAnswer::Still,
        rest_pose: motions.rest_pose(),
    };
    // A tracking model's recogniser has tracked the video already, with the model's own tracker
    // (possibly the learned one): draw that track. A whole-frame model's overlay shows the
    // classical tracker's view.
    let track = match rec.track {
        Some(track) => Ok(track),
        None => track_video(&input, &TrackerConfig::default()),
    };
    let mut seen = None;
    match track {
        Ok(track) => {
            if track.is_tracked() {
                seen = SeenPath::of(&track);
            }
            let gif = upload.path().with_extension("gif");
            let overlay = write_overlay_video(&input, &track, &gif, &OverlayOptions::default())
                .and_then(|_| std::fs::read(&gif).map_err(|e| Error::io(&gif, e)));
            answer.track = Some(TrackView {
                status: track.status,
                width: track.width,
                height: track.height,
                fps: track.fps,
                frames: track
                    .frames
                    .iter()
                    .map(|f| TrackedFrame { tip: f.fingertip, bbox: f.bbox, in_path: f.in_path })
                    .collect(),
                path: track.path_points,
            });
            match overlay {
                Ok(bytes) => answer.overlay_gif = Some(BASE64.encode(bytes)),
                Err(e) => answer.overlay_error = Some(e.to_string()),
            }
        }
        Err(e) => answer.track_error = Some(e.to_string()),
    }
    answer.robot = motions.answer(answer.label.as_deref(), seen.as_ref(), &model.motions);
    Ok(answer)
}
