//! Helpers shared by the integration tests that need `../shared` or the ffmpeg program: each
//! skips (with a message) when what it needs is absent, and panics instead under CI's
//! `MUDRA_REQUIRE_SHARED=1` / `MUDRA_REQUIRE_FFMPEG=1`, so that CI never skips silently.

use std::path::{Path, PathBuf};

/// `../shared/<rel>` beside the crate; `None` (with a message) when absent, a panic when absent
/// and `MUDRA_REQUIRE_SHARED=1`.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")).join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("MUDRA_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("{} is missing and MUDRA_REQUIRE_SHARED=1", p.display());
    }
    eprintln!("skipping: {} not found", p.display());
    None
}

/// True when the `ffmpeg` program runs; false (with a message) when not, a panic when not and
/// `MUDRA_REQUIRE_FFMPEG=1`.
pub fn have_ffmpeg() -> bool {
    let ok = std::process::Command::new("ffmpeg").arg("-version").output().is_ok_and(|o| o.status.success());
    if !ok {
        if std::env::var("MUDRA_REQUIRE_FFMPEG").as_deref() == Ok("1") {
            panic!("ffmpeg is missing and MUDRA_REQUIRE_FFMPEG=1");
        }
        eprintln!("skipping: ffmpeg is not installed");
    }
    ok
}
