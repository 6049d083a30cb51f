//! The live engine's cost beyond decoding, and its memory over a long stream: a generated
//! 640x480, 30 fps stream (synthetic signs between still rests, cycled) pushed at full speed into
//! an [`Engine`] with a fingertip model, so that every movement is tracked and recognised: by
//! the classical tracker (no model files), or by the hybrid, which follows each movement with
//! the hand models as its frames arrive (they find the drawn signer's hand in about half of a
//! sign's frames and search for it with the palm detector in the others).
//!
//! The time is the pushing thread's CPU time (the engine runs on that thread), so that other
//! work on the machine does not inflate it; memory is the process's resident set at the start
//! (after the first ten seconds of stream) and at the end. An hour of stream
//! (`mudra bench --live-seconds 3600`) is the documented figure; the default is a minute.

use crate::classify::Labelled;
use crate::frame::RgbFrame;
use crate::lexicon::Lexicon;
use crate::live::{Engine, Spotter};
use crate::model::{Model, TrainedOn};
use crate::sequence::Sequence;
use crate::synth::{FrameRenderer, Performer, RenderConfig, SampleVariation, render_clip};
use crate::track::TrackMethod;
use crate::{Error, Result};

/// The live figures.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct LiveBench {
    /// Stream seconds pushed.
    pub stream_s: f64,
    /// Frames pushed.
    pub frames: u64,
    /// Events the engine emitted.
    pub events: u64,
    /// Mean CPU microseconds per frame (shrinking, motion cue, spotting, tracking, recognition).
    pub frame_us: f64,
    /// Share of one core a 30 fps stream takes at that cost.
    pub core_share_30fps: f64,
    /// Resident memory after the first ten seconds of stream, MB (`None` off Linux).
    pub rss_mb_start: Option<f64>,
    /// Resident memory at the end, MB.
    pub rss_mb_end: Option<f64>,
}

/// Checks a stream length for [`live_bench`] (callers check it before other timings, so that a
/// wrong value fails at once).
pub fn check_seconds(stream_s: f64) -> Result<()> {
    if !(stream_s.is_finite() && stream_s >= 10.0) {
        return Err(Error::config(format!("live bench: {stream_s} s of stream; give at least 10")));
    }
    Ok(())
}

/// Pushes `stream_s` seconds of the generated stream (at least 10) into an engine whose
/// fingertip model tracks with `method`, and measures.
pub fn live_bench(stream_s: f64, method: TrackMethod) -> Result<LiveBench> {
    check_seconds(stream_s)?;
    let (cycle, fps) = (cycle_frames()?, 30.0);
    let mut engine = Engine::new(fingertip_model(method)?)?;
    let total = (stream_s * fps) as u64;
    let mut frame = RgbFrame::new(640, 480);
    let (mut cpu_s, mut events, mut rss_start) = (0.0, 0u64, None);
    for i in 0..total {
        upscale2(&cycle[(i % cycle.len() as u64) as usize], &mut frame);
        let c0 = thread_cpu_s();
        events += engine.push(&frame, i as f64 / fps)?.len() as u64;
        cpu_s += thread_cpu_s() - c0;
        if i + 1 == (10.0 * fps) as u64 {
            rss_start = rss_mb();
        }
    }
    events += engine.finish()?.len() as u64;
    let frame_us = cpu_s * 1e6 / total as f64;
    Ok(LiveBench {
        stream_s,
        frames: total,
        events,
        frame_us,
        core_share_30fps: frame_us / (1e6 / fps),
        rss_mb_start: rss_start,
        rss_mb_end: rss_mb(),
    })
}

/// One cycle of the stream at 320x240 (upscaled when pushed): 1.5 s of rest, then a sign.
fn cycle_frames() -> Result<Vec<RgbFrame>> {
    let lex = Lexicon::builtin();
    let g = lex.get("ABOVE").ok_or_else(|| Error::data("the lexicon has no ABOVE"))?;
    let clip = render_clip(
        g,
        &Performer::new(0, 0),
        &SampleVariation::new(0, "ABOVE", 0, 0),
        &RenderConfig::new(640, 480, 30.0),
    )?;
    let mut r = FrameRenderer::new(320, 240)?;
    let mut frames = Vec::new();
    for i in 0..clip.frame_count() {
        let mut f = RgbFrame::new(320, 240);
        r.render_rgb(&clip, i, &mut f)?;
        frames.push(f);
    }
    let rest = frames[0].clone();
    let mut cycle = vec![rest; 45];
    cycle.extend(frames);
    Ok(cycle)
}

/// A fingertip model of three made-up paths (a line up, a line right, a circle), tracking with
/// `method`: its cost, not its answers, is what is measured.
fn fingertip_model(method: TrackMethod) -> Result<Model> {
    let mut pipe = crate::presets::pipeline("fingertip", true)?;
    if let Some(t) = pipe.tracker_mut() {
        t.method = method;
    }
    let crate::pipeline::PipelineConfig::Fingertip { features, .. } = &pipe else {
        return Err(Error::config("the fingertip preset is not a fingertip pipeline"));
    };
    let path = |f: &dyn Fn(f64) -> (f64, f64)| {
        Sequence::from_vec(
            2,
            (0..40)
                .flat_map(|k| {
                    let (x, y) = f(k as f64 / 39.0);
                    [x, y]
                })
                .collect(),
        )
    };
    let mut seqs = Vec::new();
    for j in 0..4 {
        let d = j as f64 * 3.0;
        seqs.push(features.apply(&path(&|s| (320.0 + d, 400.0 - 300.0 * s))?)?);
        seqs.push(features.apply(&path(&|s| (100.0 + 400.0 * s, 240.0 + d))?)?);
        seqs.push(features.apply(&path(&|s| {
            let a = std::f64::consts::TAU * s;
            (320.0 + (100.0 + d) * a.cos(), 240.0 + 100.0 * a.sin())
        })?)?);
    }
    let classes = ["up".to_string(), "right".to_string(), "circle".to_string()];
    let labels: Vec<usize> = (0..seqs.len()).map(|i| i % 3).collect();
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let on = TrainedOn { dataset: "live bench paths".into(), samples: seqs.len() };
    Model::fit(pipe, &crate::presets::classifier("dtw")?, Some(3.0), &data, on)
}

/// `src` (w x h) doubled into `dst` (2w x 2h), nearest neighbour.
fn upscale2(src: &RgbFrame, dst: &mut RgbFrame) {
    let (w, h) = (src.width, src.height);
    for y in 0..2 * h {
        let row = &src.data[(y / 2) * w * 3..(y / 2 + 1) * w * 3];
        let out = &mut dst.data[y * 2 * w * 3..(y + 1) * 2 * w * 3];
        for (x, p) in row.chunks_exact(3).enumerate() {
            out[6 * x..6 * x + 3].copy_from_slice(p);
            out[6 * x + 3..6 * x + 6].copy_from_slice(p);
        }
    }
}

/// CPU seconds of the calling thread (wall seconds where that clock is missing).
fn thread_cpu_s() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: a valid clock id and a pointer to a live timespec.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    use std::sync::OnceLock;
    static START: OnceLock<std::time::Instant> = OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
}

/// The process's resident memory in MB, from `/proc/self/status` (Linux).
fn rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}
