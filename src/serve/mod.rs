//! `mudra serve`: a local web page where a person sees gestures recognised live from the webcam,
//! uploads videos, teaches gestures, and watches the HOAP-2 imitate them.
//!
//! One idea a file:
//!
//! - `server`: the routes, start-up and shutdown (axum on tokio);
//! - `session`: one WebSocket per tab, its messages checked and handed on;
//! - `state`: what every connection shares (below both `server` and `session`);
//! - `worker`: the tab's live [`crate::live::Engine`] on a thread of its own, fed JPEG frames
//!   over a bounded channel (frames it cannot keep up with are dropped and counted);
//! - `protocol`: the JSON messages both ways, one typed enum each way, and the HTTP answers;
//! - `limits`: the Origin check, sizes, rates;
//! - [`store`]: the models offered, the demo's by default, saved by safe names;
//! - `robot`: a recognised label's HOAP-2 motion as points for the page to draw;
//! - `teach`: takes recorded from the camera and a model trained on them;
//! - `files`: uploads written atomically, recognised, tracked, removed;
//! - `assets`: the pages (HTML, CSS, plain JavaScript) built into the binary.

pub(crate) mod assets;
pub(crate) mod copying;
pub(crate) mod files;
pub(crate) mod limits;
pub(crate) mod protocol;
pub(crate) mod robot;
pub(crate) mod server;
pub(crate) mod session;
pub(crate) mod state;
pub mod store;
pub(crate) mod teach;
pub(crate) mod worker;

pub use limits::Limits;
pub use server::{ServeConfig, run};
pub use store::ModelStore;
