//! The robot copying the person live, beside recognition: the three shared sign clips of
//! [`super::holistic::SIGN_CLIPS`], each after a second of rest, played at 30 frames a second in
//! real time by a reader thread (as `mudra live` reads a camera), recognised on the main thread
//! by an engine with a sign model made from those clips, while the reader hands every frame to
//! [`crate::live::copy`]. The figure is the added delay from a frame's arrival to the robot's
//! pose for it (waiting for the copying thread, the pose model, the copy), over the frames that
//! were copied; frames dropped because the copy was still busy are counted.

use std::sync::mpsc::sync_channel;
use std::time::{Duration, Instant};

use crate::classify::Labelled;
use crate::dataset::SampleData;
use crate::frame::RgbFrame;
use crate::live::copy::LiveCopy;
use crate::live::{Engine, Spotter};
use crate::model::{Model, TrainedOn};
use crate::robot::copy::CopyOptions;
use crate::source::{self, Input, SourceOptions};
use crate::track::holistic::HolisticModels;
use crate::{Error, Result};

/// The stream's frame rate.
pub const FPS: f64 = 30.0;

/// The figures.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct CopyBench {
    /// Frames played.
    pub frames: usize,
    /// Frames copied (a pose made for them).
    pub copied: usize,
    /// Frames dropped because the copying thread was busy.
    pub dropped: usize,
    /// Signs the engine reported meanwhile.
    pub events: usize,
    /// Delay from a frame's arrival to its pose, median (ms).
    pub delay_ms_median: f64,
    /// The same, 95th percentile (ms).
    pub delay_ms_p95: f64,
}

/// Runs the bench; `Ok(None)` without the body models.
pub fn copy_bench() -> Result<Option<CopyBench>> {
    if HolisticModels::locate().is_err() {
        return Ok(None);
    }
    let clips = super::holistic::sign_clips()?;
    let pipe = crate::presets::pipeline("sign", true)?;
    let (mut seqs, mut classes, mut stream) = (Vec::new(), Vec::new(), Vec::new());
    for (k, clip) in clips.iter().enumerate() {
        seqs.push(pipe.extract(&SampleData::Video(clip.clone()))?.sequence);
        classes.push(format!("sign{k}"));
        let frames: Vec<RgbFrame> =
            source::decode_all(&Input::File(clip.clone()), &SourceOptions::default())?;
        let rest = frames.first().ok_or_else(|| Error::data("a sign clip has no frames"))?.clone();
        stream.extend(std::iter::repeat_n(rest, FPS as usize));
        stream.extend(frames);
    }
    let last = stream[stream.len() - 1].clone();
    stream.extend(std::iter::repeat_n(last, FPS as usize));
    let labels: Vec<usize> = (0..seqs.len()).collect();
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let on = TrainedOn { dataset: "copy bench sign clips".into(), samples: seqs.len() };
    let model = Model::fit(pipe, &crate::presets::classifier("dtw")?, None, &data, on)?;
    let mut engine = Engine::new(model)?;

    let (copy, mut feed) = LiveCopy::spawn(CopyOptions::default())?;
    let n = stream.len();
    let (tx, rx) = sync_channel::<(RgbFrame, f64)>(8);
    let reader = std::thread::spawn(move || {
        let began = Instant::now();
        for (i, frame) in stream.into_iter().enumerate() {
            let t = i as f64 / FPS;
            if let Some(wait) = (began + Duration::from_secs_f64(t)).checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            feed.offer(&frame, t);
            // A full queue drops the frame for recognition, as `mudra live` does with a camera.
            let _ = tx.try_send((frame, t));
        }
    });
    let mut events = 0;
    for (frame, t) in rx {
        events += engine.push(&frame, t)?.len();
    }
    events += engine.finish()?.len();
    reader.join().map_err(|_| Error::data("the bench's reader thread panicked"))?;
    let r = copy.finish();
    if let Some(e) = r.error {
        return Err(Error::data(format!("copy bench: {e}")));
    }
    let delays: Vec<f64> = r.poses.iter().map(|p| p.delay_ms).collect();
    let (median, p95) = crate::util::stats::median_p95(&delays)
        .ok_or_else(|| Error::data("copy bench: no frame was copied"))?;
    Ok(Some(CopyBench {
        frames: n,
        copied: r.poses.len(),
        dropped: r.dropped,
        events,
        delay_ms_median: median,
        delay_ms_p95: p95,
    }))
}
