//! The one way a test requires something from outside the crate: the ffmpeg programs, the shared
//! data folder, the hand models, or chromium. It uses only `std`, so that both the integration
//! tests (`tests/common`) and the library's own tests (`src/lib.rs`, under `cfg(test)`) include
//! this one file.
//!
//! When a requirement is missing, the test skips: it says so on stderr and appends a line naming
//! the test and the requirement to the file `MUDRA_SKIP_LOG` names, when set (`.ci/run` fails on
//! any line there, since the harness hides a passing test's stderr). Under CI the test fails
//! instead, with a message naming what is missing and how to get it: `MUDRA_REQUIRE_ALL=1`
//! requires everything, `MUDRA_REQUIRE_FFMPEG=1`, `MUDRA_REQUIRE_SHARED=1`,
//! `MUDRA_REQUIRE_MODELS=1` and `MUDRA_REQUIRE_CHROMIUM=1` one each.

// Each includer uses only some of it.
#![allow(dead_code)]

use std::fmt::Display;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Something a test needs that the crate does not carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Need {
    /// The `ffmpeg` and `ffprobe` programs.
    Ffmpeg,
    /// The shared data folder (`../shared`, or `MUDRA_SHARED_DIR`).
    Shared,
    /// MediaPipe's hand models and their references, in the model cache.
    Models,
    /// A chromium (or Chrome) browser.
    Chromium,
}

/// The switch that requires everything.
pub const REQUIRE_ALL: &str = "MUDRA_REQUIRE_ALL";
/// The file each skip appends a line to.
pub const SKIP_LOG: &str = "MUDRA_SKIP_LOG";

impl Need {
    /// The variable that requires this one alone.
    pub fn var(self) -> &'static str {
        match self {
            Need::Ffmpeg => "MUDRA_REQUIRE_FFMPEG",
            Need::Shared => "MUDRA_REQUIRE_SHARED",
            Need::Models => "MUDRA_REQUIRE_MODELS",
            Need::Chromium => "MUDRA_REQUIRE_CHROMIUM",
        }
    }

    fn what(self) -> &'static str {
        match self {
            Need::Ffmpeg => "ffmpeg",
            Need::Shared => "the shared data",
            Need::Models => "the hand-model cache",
            Need::Chromium => "chromium",
        }
    }

    fn how(self) -> &'static str {
        match self {
            Need::Ffmpeg => "install ffmpeg (apt-get install ffmpeg), which brings ffprobe",
            Need::Shared => {
                "put the shared folder beside the crate as ../shared, or name it in MUDRA_SHARED_DIR"
            }
            Need::Models => "run scripts/fetch-models.sh (MUDRA_MODELS chooses the cache folder)",
            Need::Chromium => "install chromium (apt-get install chromium)",
        }
    }

    /// True when a missing `self` must fail the test.
    pub fn required(self) -> bool {
        let on = |v: &str| std::env::var(v).is_ok_and(|v| v == "1");
        on(self.var()) || on(REQUIRE_ALL)
    }
}

/// `need` is missing (`detail` says what was looked for): a panic naming it when it is required,
/// else a skip, said on stderr and logged in `MUDRA_SKIP_LOG`. Also for a test that goes on
/// without it and so tests less (its log line says so as well).
pub fn missing(need: Need, detail: impl Display) {
    let test = std::thread::current().name().unwrap_or("a test").to_string();
    if need.required() {
        panic!(
            "{test}: {} is missing ({detail}) and {} or {REQUIRE_ALL} is 1: {}",
            need.what(),
            need.var(),
            need.how()
        );
    }
    let line = format!("skipped {test}: {} is missing ({detail}); to run it, {}", need.what(), need.how());
    eprintln!("{line}");
    if let Some(log) = std::env::var_os(SKIP_LOG).filter(|p| !p.is_empty()) {
        // One write of one line in append mode: lines of tests running at once do not mix.
        let file = std::fs::OpenOptions::new().create(true).append(true).open(&log);
        let written = file.and_then(|mut f| f.write_all(format!("{line}\n").as_bytes()));
        if let Err(e) = written {
            panic!("{test}: the skip log {} cannot be written: {e}", Path::new(&log).display());
        }
    }
}

/// The value of `found`, or `None` after [`missing`] with its error.
pub fn found<T, E: Display>(need: Need, found: Result<T, E>) -> Option<T> {
    match found {
        Ok(v) => Some(v),
        Err(e) => {
            missing(need, e);
            None
        }
    }
}

/// The shared data folder: `MUDRA_SHARED_DIR`, or `../shared` beside the crate.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("MUDRA_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")).to_path_buf())
}

/// `<shared>/<rel>`, or `None` after [`missing`].
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = shared_dir().join(rel);
    if p.exists() {
        return Some(p);
    }
    missing(Need::Shared, format_args!("no {}", p.display()));
    None
}

/// True when the `ffmpeg` and `ffprobe` programs run; false after [`missing`].
pub fn ffmpeg() -> bool {
    let runs = |p: &str| Command::new(p).arg("-version").output().is_ok_and(|o| o.status.success());
    let absent: Vec<&str> = ["ffmpeg", "ffprobe"].into_iter().filter(|p| !runs(p)).collect();
    if absent.is_empty() {
        return true;
    }
    missing(Need::Ffmpeg, format_args!("{} does not run", absent.join(" and ")));
    false
}

/// The chromium program, or `None` after [`missing`].
pub fn chromium() -> Option<PathBuf> {
    let names = ["chromium", "chromium-browser", "google-chrome"];
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = std::env::split_paths(&path).flat_map(|d| names.map(|n| d.join(n))).find(|p| p.is_file());
    if found.is_none() {
        missing(Need::Chromium, format_args!("none of {} on PATH", names.join(", ")));
    }
    found
}
