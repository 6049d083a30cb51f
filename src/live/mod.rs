//! Live recognition: gestures spotted in an unsegmented stream of frames as they happen.
//!
//! [`event`] holds what the stream engine emits. A stream's truth (its [`Segment`]s and the
//! [`Truth`] file that holds them) lives below every stage in [`crate::dataset::truth`], so that
//! the engine, the synthetic streams, the command line and the spotting metrics agree on one
//! shape; it is re-exported here as [`truth`]. `joined` plays a folder of clips as one stream
//! with its truth (synthetic continuous streams are in [`crate::synth::continuous`]).
//!
//! [`Engine`] is the streaming engine: push frames one at a time ([`Spotter::push`]), get a
//! [`SpottedEvent`] for every gesture once it has ended. Inside, one idea a file:
//!
//! - `config`: when movements start and end, durations, pre- and post-roll ([`LiveConfig`]);
//! - `intake`: each frame shrunk once, for the recogniser and for the motion cue;
//! - `motion`: the per-frame cue (frame difference, distance from a running rest background);
//! - `glimpse`: what each frame shows, for drawing (the region away from the rest background
//!   and its topmost point);
//! - `segmenter`: the start/end state machine with hysteresis and a refractory time;
//! - `buffer`: the bounded, recycling store of recent frames;
//! - `follow`: the learned or hybrid tracker following a movement's frames as they arrive;
//! - `engine`: all of it, and the model's pipeline and decision stage on each movement
//!   (`tracked`: a tracked-hand model's path and decision);
//! - [`copy`]: the HOAP-2 copying the person's arms frame by frame, on a thread of its own;
//! - [`mimic`]: the HOAP-2 motion file (and playback) of each recognised gesture, on a worker;
//! - `reader`: frames from a file, camera or stream on a thread, paced or as fast as they
//!   decode, dropped and counted when the consumer falls behind;
//! - `watch`: the engine's phase for a status line on another thread.

pub(crate) mod body_rest;
pub(crate) mod buffer;
pub(crate) mod config;
pub mod copy;
pub(crate) mod engine;
pub mod event;
pub(crate) mod follow;
pub(crate) mod glimpse;
pub(crate) mod intake;
pub(crate) mod joined;
pub mod mimic;
pub(crate) mod motion;
pub(crate) mod reader;
pub(crate) mod segmenter;
mod tracked;
pub use crate::dataset::truth;
pub(crate) mod watch;

pub use crate::dataset::truth::Truth;
pub use config::LiveConfig;
pub use engine::{Engine, LiveStats};
pub use event::{SeenBody, SeenBodyFrame, Segment, SpottedEvent, Spotter};
pub use glimpse::Seen;
pub use joined::{JoinOptions, Joined};
pub use reader::{LiveInput, Next, ReaderConfig, StampedFrame};
pub use segmenter::Phase;
pub use watch::PhaseWatch;
