//! The Files page's work: an uploaded video written atomically into the server's own temporary
//! folder, recognised with a model, tracked for the overlay, and removed again.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde_json::{Value, json};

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

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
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
/// the recognition (as `mudra recognize --json` prints it), the tracker's per-frame boxes and
/// fingertips, and the overlay animation as a base64 GIF; with the fingertip path when the hand
/// was followed (what the robot traces for a gesture the lexicon lacks).
pub fn recognise_upload(upload: &Upload, model: &Model) -> Result<(Value, Option<SeenPath>)> {
    let spec = upload.path().to_string_lossy().into_owned();
    let mut recognizer = Recognizer::new(model.clone())?;
    let rec = recognizer.recognize(&spec).map_err(|e| {
        Error::data(format!("the upload is not a video mudra can read (ffmpeg could not decode it): {e}"))
    })?;
    let mut answer = rec.to_json(model);
    answer["verdict"] = json!(rec.verdict(model));
    answer["ranked"] =
        rec.ranked(model).into_iter().map(|(c, s)| json!([c, super::protocol::number(s)])).collect();
    let input = Input::File(upload.path().to_path_buf());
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
            answer["track"] = json!({
                "status": track.status,
                "width": track.width,
                "height": track.height,
                "fps": track.fps,
                "frames": track.frames.iter().map(|f| json!({"tip": f.fingertip, "box": f.bbox, "in_path": f.in_path})).collect::<Vec<_>>(),
                "path": track.path_points,
            });
            match overlay {
                Ok(bytes) => answer["overlay_gif"] = json!(base64(&bytes)),
                Err(e) => answer["overlay_error"] = json!(e.to_string()),
            }
        }
        Err(e) => answer["track_error"] = json!(e.to_string()),
    }
    Ok((answer, seen))
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_matches_the_rfc_examples() {
        for (raw, enc) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foobar", "Zm9vYmFy")] {
            assert_eq!(super::base64(raw.as_bytes()), enc);
        }
    }
}
