//! End to end on a video file: mudra's recognition (decode, resample, features, classify) against
//! `ffmpeg -i FILE -vf scale=150:140 -f null -`, the bare decoding a recogniser cannot avoid.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::util::stats::median;

use serde::Serialize;

use crate::classify::{ClassifierSpec, Labelled};
use crate::dataset::SampleData;
use crate::decision::DEFAULT_REJECTION_K;
use crate::model::{Model, TrainedOn};
use crate::pipeline::PipelineConfig;
use crate::source::ffmpeg::ffmpeg_program;
use crate::{Error, Result};

/// One file's figures, medians over `runs`.
#[derive(Clone, Debug, Serialize)]
pub struct VideoBench {
    pub file: String,
    pub features: String,
    /// mudra: decode + resample + features + Bhattacharyya classification, ms.
    pub mudra_ms: f64,
    /// `ffmpeg -i FILE -vf scale=150:140 -f null -`, ms.
    pub ffmpeg_ms: f64,
    /// mudra_ms / ffmpeg_ms (the target is at most 1.2).
    pub ratio: f64,
}

/// Times recognition of `file` with `pipeline` against ffmpeg's bare decode, `runs` times each.
pub fn video_end_to_end(file: &Path, pipeline: &PipelineConfig, runs: usize) -> Result<VideoBench> {
    let data = SampleData::Video(file.to_path_buf());
    let e = pipeline.extract(&data)?;
    // A model of 5 classes x 7 templates made from this gesture, so classification does real work.
    let classes: Vec<String> = (0..5).map(|c| format!("class{c}")).collect();
    let sequences: Vec<_> = (0..35).map(|_| e.sequence.clone()).collect();
    let labels: Vec<usize> = (0..35).map(|i| i / 7).collect();
    let training = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
    let trained_on = TrainedOn { dataset: "benchmark".into(), samples: sequences.len() };
    let spec = ClassifierSpec::Bhattacharyya(Default::default());
    let model = Model::fit(pipeline.clone(), &spec, Some(DEFAULT_REJECTION_K), &training, trained_on)?;
    let mut mudra = Vec::new();
    let mut ffmpeg = Vec::new();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let e = pipeline.extract(&data)?;
        model.decide_sequence(&e.sequence, None)?;
        mudra.push(t.elapsed().as_secs_f64() * 1e3);

        let t = Instant::now();
        let status = Command::new(ffmpeg_program())
            .args(["-v", "error", "-nostdin", "-i"])
            .arg(file)
            .args(["-vf", "scale=150:140", "-f", "null", "-"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map_err(|e| {
                Error::Ffmpeg(format!("cannot run ffmpeg ({e}): install it (apt-get install ffmpeg)"))
            })?;
        ffmpeg.push(t.elapsed().as_secs_f64() * 1e3);
        if !status.success() {
            return Err(Error::input(file, "ffmpeg could not decode it"));
        }
    }
    let (m, f) = (median(&mut mudra), median(&mut ffmpeg));
    Ok(VideoBench {
        file: file.display().to_string(),
        features: pipeline.name(),
        mudra_ms: m,
        ffmpeg_ms: f,
        ratio: m / f,
    })
}
