//! What the integration tests share: the requirements of [`require`] (ffmpeg, the shared data,
//! the models, chromium: each skips with a logged line, or fails under CI's `MUDRA_REQUIRE_*`),
//! and running the `mudra` binary of this build.

// Every test file includes this module and uses only some of it.
#![allow(dead_code, unused_imports)]

pub mod require;

use std::path::PathBuf;
use std::process::{Command, Output};

pub use require::{Need, ffmpeg as have_ffmpeg, shared};

/// The JSON file `<shared>/<rel>`, parsed; `None` as [`shared`] when absent, a panic when it is
/// there but unreadable or not JSON.
pub fn shared_json(rel: &str) -> Option<serde_json::Value> {
    let p = shared(rel)?;
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    Some(serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not valid JSON: {e}", p.display())))
}

/// Runs the `mudra` binary of this build with `args`.
pub fn mudra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mudra")).args(args).output().expect("mudra runs")
}

/// The `mudra` binary's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The `mudra` binary's standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `<shared>/data/egogestar` when it and ffmpeg are both there (see [`shared`], [`have_ffmpeg`]).
pub fn egogestar_with_ffmpeg() -> Option<PathBuf> {
    let dir = shared("data/egogestar")?;
    have_ffmpeg().then_some(dir)
}
