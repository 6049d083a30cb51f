//! The HOAP-2 copying the person live, beside recognition: each frame offered (through a
//! [`CopyFeed`], which the reader thread holds so that recognition never holds a frame up) goes
//! to a thread of its own that finds the body (the holistic tracker's pose alone, followed from
//! frame to frame) and turns its arms into the robot's pose ([`crate::robot::copy::Copier`]). A
//! frame offered while the thread is still busy with the previous one is dropped (counted), so
//! the robot's pose is never more than a frame behind.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

use crate::frame::RgbFrame;
use crate::robot::copy::{COPY_HOLD_S, Copier, CopyOptions, CopyStep};
use crate::robot::motion::{Clip, JointKeyframe};
use crate::robot::retarget::{Retargeted, ceil_ms, max_delta, neutral_pose};
use crate::track::holistic::{HolisticModels, HolisticOptions, PoseStage};
use crate::{Error, Result};

/// The robot's pose for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CopiedPose {
    /// The copy of the frame.
    pub step: CopyStep,
    /// True when a body was found in the frame.
    pub seen: bool,
    /// From the frame's offer to its pose (ms): waiting for the thread, the pose model, the copy.
    pub delay_ms: f64,
}

/// What the copying thread did.
#[derive(Clone, Debug, Default)]
pub struct CopyReport {
    /// The poses not polled before, in order.
    pub poses: Vec<CopiedPose>,
    /// Frames dropped because the thread was busy.
    pub dropped: usize,
    /// Why the thread stopped early, if it did.
    pub error: Option<String>,
}

/// The copying thread's results.
pub struct LiveCopy {
    rx: Receiver<CopiedPose>,
    thread: Option<JoinHandle<Option<String>>>,
    dropped: Arc<AtomicUsize>,
}

/// Where frames are offered to the copying thread; dropping it ends the thread's input.
pub struct CopyFeed {
    tx: Option<SyncSender<(RgbFrame, f64, Instant)>>,
    dropped: Arc<AtomicUsize>,
}

impl CopyFeed {
    /// Offers the frame taken at `t` (s), arrived now; dropped when the thread is busy.
    pub fn offer(&mut self, frame: &RgbFrame, t: f64) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send((frame.clone(), t, Instant::now())) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => self.tx = None,
        }
    }

    /// As a reader tap ([`super::reader::LiveInput::open_tapped`]).
    pub fn into_tap(mut self) -> super::reader::FrameTap {
        Box::new(move |frame, t| self.offer(frame, t))
    }
}

impl LiveCopy {
    /// Starts the thread with the body models installed by `scripts/fetch-models.sh`; frames
    /// go in through the feed.
    pub fn spawn(opts: CopyOptions) -> Result<(LiveCopy, CopyFeed)> {
        let models = HolisticModels::locate()?;
        let mut copier = Copier::new(opts)?;
        let mut tracker = PoseStage::new(&models, &HolisticOptions::default())?;
        // One frame waits while one is worked on: a second arriving meanwhile is dropped.
        let (tx, frames) = sync_channel::<(RgbFrame, f64, Instant)>(1);
        let (out, rx) = sync_channel::<CopiedPose>(1024);
        let thread = std::thread::Builder::new()
            .name("mudra-copy".into())
            .spawn(move || {
                for (frame, t, offered) in frames {
                    let body = match tracker.process_pose(&frame) {
                        Ok(b) => b,
                        Err(e) => return Some(format!("the body tracker failed: {e}")),
                    };
                    let seen = body.has_pose();
                    let step = match copier.push(t, seen.then_some(&body)) {
                        Ok(s) => s,
                        Err(e) => return Some(e.to_string()),
                    };
                    let delay_ms = offered.elapsed().as_secs_f64() * 1000.0;
                    if out.send(CopiedPose { step, seen, delay_ms }).is_err() {
                        return None;
                    }
                }
                None
            })
            .map_err(|e| Error::data(format!("cannot start the copying thread: {e}")))?;
        let dropped = Arc::new(AtomicUsize::new(0));
        let feed = CopyFeed { tx: Some(tx), dropped: dropped.clone() };
        Ok((LiveCopy { rx, thread: Some(thread), dropped }, feed))
    }

    /// The poses made since the last call, in order (a long session keeps what it needs of
    /// them; [`LiveCopy::finish`] gives those not polled).
    pub fn poll(&mut self) -> Vec<CopiedPose> {
        self.rx.try_iter().collect()
    }

    /// Waits for the frames offered (the feed must be gone) and reports the poses not polled.
    pub fn finish(mut self) -> CopyReport {
        let error = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(e)) => e,
            Some(Err(_)) => Some("the copying thread panicked".into()),
            None => None,
        };
        CopyReport { poses: self.poll(), dropped: self.dropped.load(Ordering::Relaxed), error }
    }
}

/// The session's copy as one motion: neutral for [`COPY_HOLD_S`], every pose at its stream
/// time (from the first), back to `neutral` at the copier's return speed, and a hold. `None`
/// without poses.
pub fn session_motion(name: &str, poses: &[CopiedPose], opts: &CopyOptions) -> Result<Option<Retargeted>> {
    let Some(first) = poses.first() else { return Ok(None) };
    opts.check()?;
    let neutral = neutral_pose(opts.stance);
    let t0 = first.step.t;
    let mut keyframes = vec![JointKeyframe { time_s: 0.0, angles: neutral }];
    for p in poses {
        let t = ceil_ms(COPY_HOLD_S + p.step.t - t0);
        if t > keyframes[keyframes.len() - 1].time_s {
            keyframes.push(JointKeyframe { time_s: t, angles: p.step.angles });
        }
    }
    // Back to neutral in straight lines at the return speed.
    let last = keyframes[keyframes.len() - 1];
    let far = max_delta(&last.angles, &neutral);
    if far > 0.0 {
        keyframes
            .push(JointKeyframe { time_s: last.time_s + ceil_ms(far / opts.return_speed), angles: neutral });
    }
    let end = keyframes[keyframes.len() - 1].time_s;
    keyframes.push(JointKeyframe { time_s: end + COPY_HOLD_S, angles: neutral });
    let clip = Clip::linear(name, keyframes)?;
    Ok(Some(Retargeted { clip, clamped: Vec::new(), slowed_segments: 0, time_scale: 1.0 }))
}
