//! Running a [`Spotter`] over a whole stream of frames and scoring what it spotted.

use std::time::Instant;

use serde::Serialize;

use super::spotting::{ScoreOptions, SpottingReport, score};
use crate::frame::PixelFormat;
use crate::live::{Segment, SpottedEvent, Spotter};
use crate::source::{self, Input, SourceOptions};
use crate::{Error, Result, RgbFrame};

/// How a stream went through the spotter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StreamRun {
    /// Frames pushed.
    pub frames: usize,
    /// Seconds spent inside the spotter (`push` and `finish`), decoding excluded.
    pub spotter_s: f64,
    /// Mean time the spotter took per frame, microseconds.
    pub frame_us_mean: f64,
    /// Stream seconds spotted per second of spotter time (above 1: faster than real time).
    pub realtime_factor: f64,
}

/// Pushes every frame of `frames` (each with its stream time in seconds) into `spotter`, ends
/// the stream, and scores the events against `truth`. The frame rate is read from the frame
/// times; see [`evaluate_stream_with`] to give it, and to see each event as it comes.
pub fn evaluate_stream(
    spotter: &mut dyn Spotter,
    frames: impl Iterator<Item = Result<(RgbFrame, f64)>>,
    truth: &[Segment],
) -> Result<SpottingReport> {
    evaluate_stream_with(spotter, frames, truth, None, &mut |_| {})
}

/// [`evaluate_stream`] with the frame rate given (`None`: `(frames - 1) / (last time - first
/// time)`), calling `on_event` for every event as it is emitted.
///
/// The stream is read as fast as it decodes, so each event's `latency_ms` is replaced by the
/// latency a viewer of the stream at its own rate would see: the stream time from the event's last
/// frame to the frame whose push emitted it, plus the wall-clock time of that push (for events
/// that only [`Spotter::finish`] gives, the last frame and the time `finish` took).
pub fn evaluate_stream_with(
    spotter: &mut dyn Spotter,
    frames: impl Iterator<Item = Result<(RgbFrame, f64)>>,
    truth: &[Segment],
    fps: Option<f64>,
    on_event: &mut dyn FnMut(&SpottedEvent),
) -> Result<SpottingReport> {
    let mut events = Vec::new();
    let (mut n, mut first, mut last) = (0usize, 0.0, 0.0);
    let mut busy = 0.0;
    let mut emit = |got: Vec<SpottedEvent>, t: f64, ms: f64, events: &mut Vec<SpottedEvent>| {
        for mut e in got {
            e.latency_ms = 1000.0 * (t - e.end).max(0.0) + ms;
            on_event(&e);
            events.push(e);
        }
    };
    for item in frames {
        let (frame, t) = item?;
        if !t.is_finite() || (n > 0 && t <= last) {
            return Err(Error::data(format!(
                "frame {n} has time {t} s, not after the previous frame's {last} s: frame times must increase"
            )));
        }
        if n == 0 {
            first = t;
        }
        let clock = Instant::now();
        let got = spotter.push(&frame, t)?;
        let took = clock.elapsed().as_secs_f64();
        busy += took;
        emit(got, t, 1000.0 * took, &mut events);
        n += 1;
        last = t;
    }
    if n == 0 {
        return Err(Error::data("the stream has no frames: nothing to spot"));
    }
    let clock = Instant::now();
    let got = spotter.finish()?;
    let took = clock.elapsed().as_secs_f64();
    busy += took;
    emit(got, last, 1000.0 * took, &mut events);

    let fps = match fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(Error::config(format!("fps = {f} must be a positive number"))),
        None if n >= 2 => (n - 1) as f64 / (last - first),
        None => return Err(Error::data("a stream of one frame has no frame rate: give the rate")),
    };
    let duration_s = last + 1.0 / fps;
    let mut report = score(&events, truth, &ScoreOptions::new(fps, duration_s))?;
    report.run = Some(StreamRun {
        frames: n,
        spotter_s: busy,
        frame_us_mean: 1e6 * busy / n as f64,
        realtime_factor: if busy > 0.0 { duration_s / busy } else { f64::MAX },
    });
    Ok(report)
}

/// The frames of a video or stream (any ffmpeg input, or an image folder) in RGB at its own
/// size, decoded one at a time, frame `k` at time `k / r` where `r` is the stream's own frame
/// rate, as `mudra live` stamps them (`fps` when the stream does not say its rate), so that a
/// scored replay sees the times live sees. A decoding failure is the last item.
pub fn video_frames(
    input: &Input,
    fps: f64,
) -> Result<impl Iterator<Item = Result<(RgbFrame, f64)>> + use<>> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::config(format!("fps = {fps} must be a positive number")));
    }
    let mut src = source::open(input, &SourceOptions { size: None, format: PixelFormat::Rgb })?;
    let fps = src.info().fps.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(fps);
    let (mut k, mut done) = (0usize, false);
    Ok(std::iter::from_fn(move || {
        if done {
            return None;
        }
        let mut f = RgbFrame::new(0, 0);
        match src.read_rgb(&mut f) {
            Ok(true) => {
                k += 1;
                Some(Ok((f, (k - 1) as f64 / fps)))
            }
            Ok(false) => {
                done = true;
                None
            }
            Err(e) => {
                done = true;
                Some(Err(e))
            }
        }
    }))
}
