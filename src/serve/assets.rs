//! The pages, built into the binary: no CDN, no npm, nothing fetched at run time.

/// The Live page.
pub const LIVE: &str = include_str!("assets/live.html");
/// The Files page.
pub const FILES: &str = include_str!("assets/files.html");
/// The Teach page.
pub const TEACH: &str = include_str!("assets/teach.html");

/// The stylesheet and scripts under `/assets/`, by file name: (content type, body).
pub fn get(file: &str) -> Option<(&'static str, &'static str)> {
    const JS: &str = "text/javascript; charset=utf-8";
    Some(match file {
        "mudra.css" => ("text/css; charset=utf-8", include_str!("assets/mudra.css")),
        "common.js" => (JS, include_str!("assets/common.js")),
        "live.js" => (JS, include_str!("assets/live.js")),
        "files.js" => (JS, include_str!("assets/files.js")),
        "teach.js" => (JS, include_str!("assets/teach.js")),
        _ => return None,
    })
}
