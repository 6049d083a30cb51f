//! Planned learned trackers kept for the next clip: planning both models takes far longer than
//! tracking a short clip, and a batch (training, evaluation) tracks many clips on several threads.
//!
//! The pool is a process-wide list, not a thread-local cache: tract's own thread-local scratch
//! space may be gone when a thread-local destructor runs at thread exit, and dropping a plan then
//! aborts the process. The pool's trackers are never dropped at exit.

use std::sync::Mutex;

use super::{LearnedOptions, LearnedTracker, Models};
use crate::Result;
use crate::track::HandModels;

static POOL: Mutex<Vec<(Models, LearnedTracker)>> = Mutex::new(Vec::new());

/// Runs `f` with a learned tracker for the models of `sizes` in [`super::models_dir`], reset for
/// a new clip:
/// one taken from the pool, or planned now when every pooled one is in use. It goes back to the
/// pool afterwards (also when `f` fails), so a batch plans at most one per thread.
pub fn with_pooled<T>(sizes: HandModels, f: impl FnOnce(&mut LearnedTracker) -> Result<T>) -> Result<T> {
    let models = Models::locate(sizes)?;
    let taken = {
        let mut pool = POOL.lock().unwrap_or_else(|e| e.into_inner());
        pool.iter().position(|(m, _)| *m == models).map(|i| pool.swap_remove(i).1)
    };
    let mut tracker = match taken {
        Some(t) => t,
        None => LearnedTracker::new(&models, LearnedOptions::default())?,
    };
    tracker.reset();
    let out = f(&mut tracker);
    POOL.lock().unwrap_or_else(|e| e.into_inner()).push((models, tracker));
    out
}
