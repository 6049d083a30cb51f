//! The one-line status of `mudra live` on a terminal: frames a second, what the engine is doing,
//! frames dropped. Redrawn in place on stderr four times a second by its own thread; event lines
//! clear it first so that the two never mix.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use mudra::live::{Phase, PhaseWatch};

/// Serialises the status line (stderr) and the event lines (stdout) on one terminal.
pub(super) static TERMINAL: Mutex<()> = Mutex::new(());

/// True while a status line may be on screen.
static SHOWN: AtomicBool = AtomicBool::new(false);

/// The status line's thread.
pub struct Status {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<()>,
}

impl Status {
    /// Starts redrawing the status of `watch` (and the reader's `dropped` count).
    pub fn spawn(watch: PhaseWatch, dropped: Arc<AtomicU64>) -> Status {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::spawn(move || {
            let (mut then, mut frames_then) = (Instant::now(), watch.frames());
            let mut fps = 0.0;
            while !s.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(250));
                let (now, frames) = (Instant::now(), watch.frames());
                let dt = now.duration_since(then).as_secs_f64();
                if dt >= 1.0 {
                    fps = (frames - frames_then) as f64 / dt;
                    (then, frames_then) = (now, frames);
                }
                let phase = match watch.phase() {
                    Phase::Idle => "idle",
                    Phase::Moving => "moving",
                    Phase::Recognising => "recognising",
                };
                let line = format!(
                    "{fps:5.1} frames/s  {phase:<11}  {frames} frames, {} dropped",
                    dropped.load(Ordering::Relaxed)
                );
                let _lock = TERMINAL.lock().unwrap_or_else(|p| p.into_inner());
                let mut err = std::io::stderr().lock();
                let _ = write!(err, "\r\x1b[K{line}");
                let _ = err.flush();
                SHOWN.store(true, Ordering::Relaxed);
            }
        });
        Status { stop, thread }
    }

    /// Stops redrawing and clears the line.
    pub fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.thread.join();
        let _lock = TERMINAL.lock().unwrap_or_else(|p| p.into_inner());
        clear_line();
    }
}

/// Clears the status line, if one is shown (the caller holds [`TERMINAL`]).
pub fn clear_line() {
    if SHOWN.swap(false, Ordering::Relaxed) {
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\r\x1b[K");
        let _ = err.flush();
    }
}
