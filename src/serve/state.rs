//! What every connection of one server shares, below both the routes ([`super::server`]) and
//! the tabs ([`super::session`]), so that neither needs the other's types.

use std::sync::atomic::AtomicUsize;

use super::files::UploadDir;
use super::limits::Limits;
use super::robot::Motions;
use super::store::ModelStore;
use crate::track::TrackerConfig;

/// What every connection shares.
pub struct Shared {
    /// The models.
    pub store: ModelStore,
    /// The robot's motions, computed once per gesture.
    pub motions: Motions,
    /// Sizes and rates.
    pub limits: Limits,
    /// The model a new tab starts with.
    pub default_model: String,
    /// The tracker of the Teach page's pointing takes.
    pub pointing_tracker: TrackerConfig,
    /// Tabs connected.
    pub connections: AtomicUsize,
    /// Uploads under way.
    pub uploads_running: AtomicUsize,
    /// Where uploads are written.
    pub uploads: UploadDir,
}
