//! The holistic tracker's cost a frame, and MediaPipe Holistic's, the tracker it is compared with,
//! timed on the same ArSL clips in the same run: `../shared/tools/holistic_series.py` under the
//! Python that `scripts/fetch-models.sh` set up (see [`super::peer`] for why in one run).

use std::path::{Path, PathBuf};

use super::peer::{mediapipe_python, run_tool};
use crate::source::{self, Input, SourceOptions};
use crate::track::holistic::HolisticModels;
use crate::track::{ModelSize, TrackMethod, TrackerConfig, track_clip};
use crate::{Error, Result};

/// Passes over the clips for mudra's figure (median reported).
const RUNS: usize = 3;

/// mudra's holistic tracker on `clips`, its hand landmark model of size `hand` (the default is
/// the lite one; MediaPipe's Holistic runs the full one): median milliseconds a frame of
/// tracking (decoding left out, as the peer's figure leaves it out) over `RUNS` (3) passes, and
/// the frames. `Ok(None)` without the model files.
pub fn mudra_timing(clips: &[PathBuf], hand: ModelSize) -> Result<Option<(usize, f64)>> {
    if HolisticModels::locate_sized(hand).is_err() {
        return Ok(None);
    }
    let cfg =
        TrackerConfig { method: TrackMethod::Holistic, landmark_model: hand, ..TrackerConfig::default() };
    let mut decoded = Vec::with_capacity(clips.len());
    for clip in clips {
        let input = Input::File(clip.clone());
        let fps = source::probe(&input)?.fps.unwrap_or(15.0);
        let frames: Vec<crate::frame::RgbFrame> = source::decode_all(&input, &SourceOptions::default())?;
        decoded.push((clip, fps, frames));
    }
    let frames: usize = decoded.iter().map(|(_, _, f)| f.len()).sum();
    if frames == 0 {
        return Err(Error::data("the sign clips have no frames"));
    }
    // One untimed pass loads the models; then whole passes, each clip tracked afresh.
    let mut per_frame = Vec::with_capacity(RUNS);
    for pass in 0..=RUNS {
        let mut spent = 0.0;
        for (clip, fps, f) in &decoded {
            let size = f.first().map_or((0, 0), |f| (f.width, f.height));
            let tracked = track_clip((*clip).clone(), f.clone(), size, *fps, 0.0, &cfg, None)?;
            spent += tracked.track_ms;
        }
        if pass > 0 {
            per_frame.push(spent / frames as f64);
        }
    }
    Ok(Some((frames, crate::util::stats::median(&mut per_frame))))
}

/// The peer tool, beside the repository.
const TOOL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/tools/holistic_series.py");

/// The shared sign clips the holistic figures are timed on: a left-handed signer, a signer in a
/// face mask, a two-handed sign, under the names `index.tsv` gives them.
pub const ARSL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/arsl");
pub const SIGN_CLIPS: [&str; 3] =
    ["G01_hi/user01_R01.mp4", "G05_university/user06_R01.mp4", "G08_sleep/user08_R01.mp4"];

/// The sign clips of [`SIGN_CLIPS`], or an error naming the one that is missing.
pub fn sign_clips() -> Result<Vec<PathBuf>> {
    SIGN_CLIPS
        .iter()
        .map(|c| {
            let p = Path::new(ARSL).join(c);
            if p.is_file() { Ok(p) } else { Err(Error::input(&p, "is absent (the shared ArSL clips)")) }
        })
        .collect()
}

/// MediaPipe Holistic's time a frame on `clips`, milliseconds, as the tool prints it
/// (`Holistic.process` alone, model complexity 1, video mode), and the frames it saw.
pub fn holistic_timing(clips: &[PathBuf]) -> Result<(usize, f64)> {
    let python = mediapipe_python()
        .ok_or_else(|| Error::MissingProgram("no MediaPipe (run scripts/fetch-models.sh)".into()))?;
    if !Path::new(TOOL).is_file() {
        return Err(Error::input(TOOL, "is absent"));
    }
    let dir = std::env::temp_dir().join(format!("mudra-holistic-peer-{}", std::process::id()));
    let result = time_in(&python, &dir, clips);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// [`holistic_timing`] in a scratch folder `dir`: the clips copied into a one-class tree.
fn time_in(python: &Path, dir: &Path, clips: &[PathBuf]) -> Result<(usize, f64)> {
    let class = dir.join("videos/signs");
    std::fs::create_dir_all(&class).map_err(|e| Error::io(&class, e))?;
    for (i, clip) in clips.iter().enumerate() {
        let copy = class.join(format!("{i}.mp4"));
        std::fs::copy(clip, &copy).map_err(|e| Error::io(&copy, e))?;
    }
    parse_report(&run_tool(python, TOOL, &dir.join("videos"), &dir.join("series"))?)
}

/// The tool's last line: `holistic: N clips, F frames, X ms a frame`.
fn parse_report(stdout: &str) -> Result<(usize, f64)> {
    let bad = || Error::data(format!("{TOOL} printed no timing (its output: {:?})", stdout.trim()));
    let line = stdout.lines().rev().find(|l| l.starts_with("holistic:")).ok_or_else(bad)?;
    let words: Vec<&str> = line.split_whitespace().collect();
    let before = |word: &str| {
        words.iter().position(|w| w.trim_end_matches(',') == word).and_then(|i| i.checked_sub(1))
    };
    let frames = before("frames").and_then(|i| words[i].parse::<usize>().ok()).ok_or_else(bad)?;
    let ms = before("ms").and_then(|i| words[i].parse::<f64>().ok()).ok_or_else(bad)?;
    if frames == 0 || !ms.is_finite() || ms <= 0.0 {
        return Err(bad());
    }
    Ok((frames, ms))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_is_the_holistic_line() {
        let out = "some log\nholistic: 3 clips, 141 frames, 41.27 ms a frame\n";
        assert_eq!(parse_report(out).unwrap(), (141, 41.27));
        for bad in ["", "holistic: 0 clips, 0 frames, 0.00 ms a frame", "holistic: broken"] {
            assert!(parse_report(bad).is_err(), "{bad:?}");
        }
    }
}
