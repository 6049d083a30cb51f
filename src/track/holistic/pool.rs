//! Planned holistic trackers kept for the next clip (planning four models takes far longer than
//! tracking a short clip): a process-wide list, as `learned`'s pool, so that a batch plans at
//! most one per thread.

use std::sync::Mutex;

use super::{HolisticModels, HolisticOptions, HolisticTracker};
use crate::Result;
use crate::track::ModelSize;

type Planned = ((HolisticModels, HolisticOptions), HolisticTracker);

static POOL: Mutex<Vec<Planned>> = Mutex::new(Vec::new());

/// Runs `f` with a holistic tracker for the models in the cache (the hand landmark model of size
/// `hand`) and `opts`, reset for a new clip: one taken
/// from the pool, or planned now when every pooled one is in use. It goes back to the pool
/// afterwards (also when `f` fails).
pub fn with_pooled<T>(
    hand: ModelSize,
    opts: HolisticOptions,
    f: impl FnOnce(&mut HolisticTracker) -> Result<T>,
) -> Result<T> {
    let key = (HolisticModels::locate_sized(hand)?, opts);
    let taken = {
        let mut pool = POOL.lock().unwrap_or_else(|e| e.into_inner());
        pool.iter().position(|(k, _)| *k == key).map(|i| pool.swap_remove(i).1)
    };
    let mut tracker = match taken {
        Some(t) => t,
        None => HolisticTracker::new(&key.0, opts)?,
    };
    tracker.reset();
    let out = f(&mut tracker);
    POOL.lock().unwrap_or_else(|e| e.into_inner()).push((key, tracker));
    out
}
