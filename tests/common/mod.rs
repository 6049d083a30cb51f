//! The one set of skip helpers of the integration tests, for those that need `../shared` or the
//! ffmpeg programs: each skips (with a message) when what it needs is absent, and panics instead
//! under CI's `MUDRA_REQUIRE_SHARED=1` / `MUDRA_REQUIRE_FFMPEG=1`, so that CI never skips
//! silently. `MUDRA_SHARED_DIR` points the tests at a shared folder elsewhere (for a worktree that
//! does not sit beside it).

// Every test file includes this module and uses only some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The shared data folder: `MUDRA_SHARED_DIR`, or `../shared` beside the crate.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("MUDRA_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")).to_path_buf())
}

/// `<shared>/<rel>` ([`shared_dir`]); `None` (with a message) when absent, a panic when absent
/// and `MUDRA_REQUIRE_SHARED=1`.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = shared_dir().join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("MUDRA_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("{} is missing and MUDRA_REQUIRE_SHARED=1", p.display());
    }
    eprintln!("skipping: {} not found", p.display());
    None
}

/// The JSON file `<shared>/<rel>`, parsed; `None` as [`shared`] when absent, a panic when it is
/// there but unreadable or not JSON.
pub fn shared_json(rel: &str) -> Option<serde_json::Value> {
    let p = shared(rel)?;
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    Some(serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not valid JSON: {e}", p.display())))
}

/// True when the `ffmpeg` and `ffprobe` programs run; false (with a message) when not, a panic
/// when not and `MUDRA_REQUIRE_FFMPEG=1`.
pub fn have_ffmpeg() -> bool {
    let runs =
        |p: &str| std::process::Command::new(p).arg("-version").output().is_ok_and(|o| o.status.success());
    let ok = runs("ffmpeg") && runs("ffprobe");
    if !ok {
        if std::env::var("MUDRA_REQUIRE_FFMPEG").as_deref() == Ok("1") {
            panic!("ffmpeg or ffprobe is missing and MUDRA_REQUIRE_FFMPEG=1");
        }
        eprintln!("skipping: ffmpeg or ffprobe is not installed");
    }
    ok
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
