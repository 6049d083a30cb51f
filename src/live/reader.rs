//! Frames from a file, camera or stream, read on their own thread and handed over through a
//! bounded channel, each stamped with its stream time (its frame number over the source's rate).
//!
//! A file can be played at its own rate ([`ReaderConfig::pace`]) or as fast as it decodes. When
//! the consumer falls behind, a live source must not wait (a camera does not) and must not pile
//! frames up either: with [`ReaderConfig::drop_when_full`] a frame that finds the channel full is
//! dropped and counted; a file read as fast as it decodes waits instead. Either way at most
//! `capacity` frames are in flight, and the consumer hands buffers back for reuse.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::frame::{PixelFormat, RgbFrame};
use crate::source::{self, FrameSource, Input, SourceOptions, VideoInfo};
use crate::{Error, Result};

/// How frames are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReaderConfig {
    /// Frames in flight between the reader and the consumer (at least 1).
    pub capacity: usize,
    /// Deliver each frame at its stream time (a file played as it was filmed).
    pub pace: bool,
    /// Drop a frame that finds the channel full (live sources) instead of waiting for room.
    pub drop_when_full: bool,
    /// Decode at this size (ffmpeg scales); `None` keeps the source's.
    pub size: Option<(usize, usize)>,
    /// The frame rate when the source states none (image folders).
    pub default_fps: f64,
}

impl Default for ReaderConfig {
    fn default() -> Self {
        ReaderConfig { capacity: 8, pace: false, drop_when_full: true, size: None, default_fps: 30.0 }
    }
}

/// Shown every frame on the reader thread ([`LiveInput::open_tapped`]), with its stream time.
pub type FrameTap = Box<dyn FnMut(&RgbFrame, f64) + Send>;

/// One frame with its place in the stream.
#[derive(Debug)]
pub struct StampedFrame {
    pub frame: RgbFrame,
    /// Stream time, seconds: `index / fps`.
    pub t: f64,
    /// Frame number in the source, counting dropped frames.
    pub index: u64,
}

/// What [`LiveInput::next`] found.
#[derive(Debug)]
pub enum Next {
    /// The next frame.
    Frame(StampedFrame),
    /// Nothing arrived within the timeout.
    Waiting,
    /// The source ended cleanly.
    Ended,
    /// The source failed (ffmpeg died, the stream broke); the frames before arrived.
    Failed(Error),
}

enum Msg {
    Frame(StampedFrame),
    End(Option<Error>),
}

/// A source being read on its own thread.
pub struct LiveInput {
    rx: Receiver<Msg>,
    free: SyncSender<RgbFrame>,
    info: VideoInfo,
    fps: f64,
    dropped: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    ended: bool,
}

impl LiveInput {
    /// Opens `input` and starts reading it. Errors that stop it before the first frame (no such
    /// file, no camera, no ffmpeg) come back here.
    pub fn open(input: &Input, cfg: &ReaderConfig) -> Result<LiveInput> {
        LiveInput::open_tapped(input, cfg, None)
    }

    /// [`LiveInput::open`], with `tap` shown every frame on the reader thread as soon as it is
    /// read (before the channel, so that a consumer busy recognising holds it up not at all):
    /// the robot copying the person ([`super::copy::CopyFeed`]) takes its frames there.
    pub fn open_tapped(input: &Input, cfg: &ReaderConfig, tap: Option<FrameTap>) -> Result<LiveInput> {
        check_camera(input)?;
        let (input, size) = (input.clone(), cfg.size);
        // Colour: the tracked models' hand model needs it.
        let open = move || source::open(&input, &SourceOptions { size, format: PixelFormat::Rgb });
        LiveInput::start_tapped(cfg, open, tap)
    }

    /// Starts reading the source `open` makes, on the reader thread (sources need not be `Send`).
    pub fn start<F>(cfg: &ReaderConfig, open: F) -> Result<LiveInput>
    where
        F: FnOnce() -> Result<Box<dyn FrameSource>> + Send + 'static,
    {
        LiveInput::start_tapped(cfg, open, None)
    }

    fn start_tapped<F>(cfg: &ReaderConfig, open: F, mut tap: Option<FrameTap>) -> Result<LiveInput>
    where
        F: FnOnce() -> Result<Box<dyn FrameSource>> + Send + 'static,
    {
        let capacity = cfg.capacity.max(1);
        let (tx, rx) = sync_channel::<Msg>(capacity);
        let (free, recycled) = sync_channel::<RgbFrame>(capacity + 2);
        let (opened_tx, opened) = sync_channel::<Result<VideoInfo>>(1);
        let dropped = Arc::new(AtomicU64::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let (d, s, cfg) = (dropped.clone(), stop.clone(), *cfg);
        let thread = std::thread::Builder::new()
            .name("mudra-reader".into())
            .spawn(move || {
                let mut src = match open() {
                    Ok(src) => src,
                    Err(e) => {
                        let _ = opened_tx.send(Err(e));
                        return;
                    }
                };
                let _ = opened_tx.send(Ok(src.info()));
                let end = read_loop(src.as_mut(), &cfg, &tx, &recycled, &d, &s, &mut tap);
                let _ = tx.send(Msg::End(end.err()));
            })
            .map_err(|e| Error::data(format!("cannot start the reader thread: {e}")))?;
        let info = match opened.recv() {
            Ok(Ok(info)) => info,
            Ok(Err(e)) => {
                let _ = thread.join();
                return Err(e);
            }
            Err(_) => return Err(Error::data("the reader thread ended before opening the source")),
        };
        let fps = stream_fps(&info, cfg.default_fps);
        Ok(LiveInput { rx, free, info, fps, dropped, stop, thread: Some(thread), ended: false })
    }

    /// Size and rate of the frames delivered.
    pub fn info(&self) -> VideoInfo {
        self.info
    }

    /// The frame rate the stream times are counted at.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Frames dropped because the consumer was behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// The dropped-frame count itself, for another thread to read (a status line).
    pub fn dropped_counter(&self) -> Arc<AtomicU64> {
        self.dropped.clone()
    }

    /// The next frame, waiting at most `timeout`.
    pub fn next(&mut self, timeout: Duration) -> Next {
        if self.ended {
            return Next::Ended;
        }
        match self.rx.recv_timeout(timeout) {
            Ok(Msg::Frame(f)) => Next::Frame(f),
            Ok(Msg::End(e)) => {
                self.ended = true;
                if let Some(t) = self.thread.take() {
                    let _ = t.join();
                }
                e.map_or(Next::Ended, Next::Failed)
            }
            Err(RecvTimeoutError::Timeout) => Next::Waiting,
            Err(RecvTimeoutError::Disconnected) => {
                self.ended = true;
                Next::Failed(Error::data("the reader thread stopped without saying why"))
            }
        }
    }

    /// Hands a frame buffer back for the reader to fill again.
    pub fn recycle(&self, frame: RgbFrame) {
        let _ = self.free.try_send(frame);
    }

    /// Asks the reader to stop and waits for it (at most `wait`; a source blocked in a read is
    /// left to end on its own).
    pub fn stop(&mut self, wait: Duration) {
        self.stop.store(true, Ordering::Relaxed);
        let until = Instant::now() + wait;
        while !self.ended {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return;
            }
            match self.next(left.min(Duration::from_millis(50))) {
                Next::Frame(f) => self.recycle(f.frame),
                Next::Waiting => {}
                Next::Ended | Next::Failed(_) => {}
            }
        }
    }
}

impl Drop for LiveInput {
    fn drop(&mut self) {
        // The thread sees the flag, or a closed channel, at its next frame and ends; dropping
        // its source stops ffmpeg.
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn stream_fps(info: &VideoInfo, default: f64) -> f64 {
    match info.fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        _ if default.is_finite() && default > 0.0 => default,
        _ => 30.0,
    }
}

fn read_loop(
    src: &mut dyn FrameSource,
    cfg: &ReaderConfig,
    tx: &SyncSender<Msg>,
    recycled: &Receiver<RgbFrame>,
    dropped: &AtomicU64,
    stop: &AtomicBool,
    tap: &mut Option<FrameTap>,
) -> Result<()> {
    let info = src.info();
    let fps = stream_fps(&info, cfg.default_fps);
    let began = Instant::now();
    let mut spare: Option<RgbFrame> = None;
    for index in 0u64.. {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let mut frame = spare
            .take()
            .or_else(|| recycled.try_recv().ok())
            .unwrap_or_else(|| RgbFrame::new(info.width, info.height));
        if !src.read_rgb(&mut frame)? {
            return Ok(());
        }
        let t = index as f64 / fps;
        if cfg.pace {
            let due = began + Duration::from_secs_f64(t);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        if let Some(tap) = tap.as_mut() {
            tap(&frame, t);
        }
        let msg = Msg::Frame(StampedFrame { frame, t, index });
        if cfg.drop_when_full {
            match tx.try_send(msg) {
                Ok(()) => {}
                Err(TrySendError::Full(Msg::Frame(f))) => {
                    dropped.fetch_add(1, Ordering::Relaxed);
                    spare = Some(f.frame);
                }
                Err(_) => return Ok(()),
            }
        } else if tx.send(msg).is_err() {
            return Ok(());
        }
    }
    Ok(())
}

/// A V4L2 device that does not exist is the commonest live failure: say what to pass instead.
fn check_camera(input: &Input) -> Result<()> {
    let Input::Stream { url, format: Some(f) } = input else { return Ok(()) };
    if (f == "v4l2" || f == "video4linux2") && !Path::new(url).exists() {
        return Err(Error::input(
            url,
            "no camera there: plug one in, or pass another input, e.g. a video file \
             (`mudra live MODEL clip.mp4`), another device (`v4l2:/dev/video1`) or a stream URL",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GrayFrame;

    /// A source of `n` numbered 4x2 frames, `delay` apart.
    struct Counting {
        n: u64,
        next: u64,
        delay: Duration,
        fail_at: Option<u64>,
    }

    impl FrameSource for Counting {
        fn info(&self) -> VideoInfo {
            VideoInfo { width: 4, height: 2, fps: Some(100.0), frame_count: None }
        }
        fn read_gray(&mut self, _: &mut GrayFrame) -> Result<bool> {
            unreachable!("the reader reads colour")
        }
        fn read_rgb(&mut self, f: &mut RgbFrame) -> Result<bool> {
            if self.fail_at == Some(self.next) {
                return Err(Error::data("broken pipe"));
            }
            if self.next == self.n {
                return Ok(false);
            }
            std::thread::sleep(self.delay);
            f.data.fill(self.next as u8);
            self.next += 1;
            Ok(true)
        }
        fn skip(&mut self) -> Result<bool> {
            Ok(false)
        }
    }

    fn counting(
        n: u64,
        delay_ms: u64,
        fail_at: Option<u64>,
    ) -> impl FnOnce() -> Result<Box<dyn FrameSource>> {
        move || Ok(Box::new(Counting { n, next: 0, delay: Duration::from_millis(delay_ms), fail_at }) as _)
    }

    fn drain(input: &mut LiveInput, per_frame: Duration) -> (Vec<u64>, Next) {
        let mut seen = Vec::new();
        loop {
            match input.next(Duration::from_secs(5)) {
                Next::Frame(f) => {
                    assert!((f.t - f.index as f64 / 100.0).abs() < 1e-12);
                    seen.push(f.index);
                    std::thread::sleep(per_frame);
                    input.recycle(f.frame);
                }
                Next::Waiting => panic!("no frame in 5 s"),
                end => return (seen, end),
            }
        }
    }

    #[test]
    fn a_slow_consumer_drops_and_counts_frames_without_buffering() {
        let cfg = ReaderConfig { capacity: 2, ..ReaderConfig::default() };
        let mut input = LiveInput::start(&cfg, counting(60, 1, None)).unwrap();
        let (seen, end) = drain(&mut input, Duration::from_millis(10));
        assert!(matches!(end, Next::Ended), "{end:?}");
        assert!(input.dropped() > 0, "nothing dropped");
        assert_eq!(seen.len() as u64 + input.dropped(), 60);
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
        // Waiting instead of dropping: every frame arrives.
        let cfg = ReaderConfig { capacity: 2, drop_when_full: false, ..ReaderConfig::default() };
        let mut input = LiveInput::start(&cfg, counting(30, 0, None)).unwrap();
        let (seen, _) = drain(&mut input, Duration::from_millis(2));
        assert_eq!(seen, (0..30).collect::<Vec<_>>());
        assert_eq!(input.dropped(), 0);
    }

    #[test]
    fn a_failure_comes_after_the_frames_before_it_and_pacing_keeps_time() {
        let cfg = ReaderConfig { drop_when_full: false, ..ReaderConfig::default() };
        let mut input = LiveInput::start(&cfg, counting(50, 0, Some(5))).unwrap();
        let (seen, end) = drain(&mut input, Duration::ZERO);
        assert_eq!(seen, vec![0, 1, 2, 3, 4]);
        assert!(matches!(end, Next::Failed(Error::Data(ref m)) if m == "broken pipe"), "{end:?}");

        let cfg = ReaderConfig { pace: true, ..ReaderConfig::default() };
        let t = Instant::now();
        let mut input = LiveInput::start(&cfg, counting(21, 0, None)).unwrap();
        let (seen, _) = drain(&mut input, Duration::ZERO);
        assert_eq!(seen.len(), 21);
        assert!(t.elapsed() >= Duration::from_millis(195), "{:?}", t.elapsed());
    }

    #[test]
    fn no_camera_says_what_to_pass() {
        let e = LiveInput::open(&Input::parse("v4l2:/dev/video-none"), &ReaderConfig::default())
            .err()
            .expect("no such camera");
        let m = e.to_string();
        assert!(m.contains("/dev/video-none") && m.contains("no camera") && m.contains("video file"), "{m}");
        let mut input = LiveInput::start(&ReaderConfig::default(), counting(1_000_000, 1, None)).unwrap();
        input.stop(Duration::from_secs(2));
        assert!(matches!(input.next(Duration::ZERO), Next::Ended));
    }
}
