//! `mudra serve` in a real headless Chromium: a fake camera playing a synthetic sign, the Live
//! page must name every sign and the robot play it; a sign's video uploaded on the Files page
//! must be recognised; on the Teach page, takes made with the Record button and its countdown
//! (the looped camera marks each clip and the still pre-roll before it with white squares in its
//! corners) must teach gestures that each clip, played again, is then recognised as. Each saves a
//! screenshot (in the test's folder, and in `MUDRA_SCREENSHOTS=DIR` when set).
//!
//! Skips when chromium or ffmpeg is missing (the pointing test also without the shared data, and
//! tests less without the hand models), or fails under CI (`MUDRA_REQUIRE_CHROMIUM=1`,
//! `MUDRA_REQUIRE_FFMPEG=1`, `MUDRA_REQUIRE_SHARED=1`, `MUDRA_REQUIRE_MODELS=1`, or
//! `MUDRA_REQUIRE_ALL=1`): see [`common::require`].

mod common;
mod serve_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serve_common::cdp::Browser;
use serve_common::{demo_model_args, start};

/// Chromium and ffmpeg, or `None` when the test must skip (under CI it fails instead:
/// [`common::require`]).
fn tools() -> Option<PathBuf> {
    let browser = common::require::chromium()?;
    common::have_ffmpeg().then_some(browser)
}

fn mudra(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_mudra")).args(args).output().expect("mudra runs");
    assert!(out.status.success(), "mudra {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn ffmpeg(args: &[&str]) {
    let out = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y"])
        .args(args)
        .output()
        .expect("ffmpeg");
    assert!(out.status.success(), "ffmpeg {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Saves `png` as `dir/name` and under `MUDRA_SCREENSHOTS` when set.
fn keep_screenshot(png: &[u8], dir: &Path, name: &str) {
    std::fs::write(dir.join(name), png).expect("screenshot written");
    if let Some(d) = std::env::var_os("MUDRA_SCREENSHOTS") {
        let d = PathBuf::from(d);
        std::fs::create_dir_all(&d).expect("screenshot folder");
        std::fs::write(d.join(name), png).expect("screenshot written");
    }
    let img = image::load_from_memory(png).expect("a PNG");
    assert!(img.width() >= 800, "a real page screenshot");
}

/// Installed before the Teach page's own scripts (the page is reloaded with it): which corners of
/// the camera picture hold a white square (`window.marker()`: 1 top left, 2 top right, 4 bottom
/// left, 8 bottom right, summed; read in 10 x 10 patches clear of the red border the page draws
/// while recording, white where most pixels are), and the marker of every frame the page sends,
/// read when it is encoded (`window.sentMarkers`, by the server's frame number).
const MARKERS: &str = "(() => { \
    const white = (g, x, y) => { const d = g.getImageData(x, y, 10, 10).data; let n = 0; \
      for (let i = 0; i < d.length; i += 4) if (Math.min(d[i], d[i + 1], d[i + 2]) > 200) n += 1; return n > 50; }; \
    window.marker = () => { const c = document.getElementById('camera'); if (!c || !c.width) return -1; \
      const g = c.getContext('2d'), W = c.width, H = c.height; \
      return (white(g, 9, 9) ? 1 : 0) | (white(g, W - 19, 9) ? 2 : 0) | (white(g, 9, H - 19) ? 4 : 0) | \
        (white(g, W - 19, H - 19) ? 8 : 0); }; \
    let pending = -1; const sent = window.sentMarkers = []; \
    const toBlob = HTMLCanvasElement.prototype.toBlob; \
    HTMLCanvasElement.prototype.toBlob = function (...a) { if (this.id === 'camera') pending = window.marker(); \
      return toBlob.apply(this, a); }; \
    const send = WebSocket.prototype.send; \
    WebSocket.prototype.send = function (d) { if (d instanceof Blob) sent.push(pending); return send.call(this, d); }; \
  })();";

/// Once the Teach page runs: every event tagged with the clip it shows (`clip`: the marker most
/// of its frames carried, from the server's frame reports and `window.sentMarkers`), whether the
/// taught model made it (`taught`: it started after the page was told of the training), and what
/// the page shows once it has taken the event in; and `window.recordTakes(plan)`, which records
/// takes as a user does: for each `[preroll, clip, gesture, seconds]`, in the order the pre-roll
/// markers come, it types the gesture's name, picks the length, and presses Record as the
/// pre-roll's marker appears (after another clip's marker, not after a blank camera: the pre-roll
/// then starts), the page's own 3-second countdown then running into the gesture. Each take's
/// markers at its start and end go to `window.takeLog` (the marker changes, page time, to
/// `window.markerChanges`); `window.takesDone` when all are recorded.
const TEACH_HOOKS: &str = "(() => { \
    const $ = (id) => document.getElementById(id), state = window.mudra, sent = window.sentMarkers; \
    const frames = []; \
    const frame = Mudra.Sight.prototype.frame; \
    Mudra.Sight.prototype.frame = function (msg, st) { \
      frames.push([msg.t, sent[msg.seq]]); if (frames.length > 9000) frames.splice(0, 3000); \
      if (st.trained && st.trainedAt === undefined) st.trainedAt = msg.t; \
      return frame.call(this, msg, st); }; \
    const event = Mudra.Sight.prototype.event; \
    Mudra.Sight.prototype.event = function (msg) { \
      const e = state.events[state.events.length - 1]; \
      e.start = msg.start; e.end = msg.end; e.markers = {}; \
      for (const [t, m] of frames) if (t >= msg.start && t <= msg.end) e.markers[m] = (e.markers[m] || 0) + 1; \
      const most = Object.entries(e.markers).sort((a, b) => b[1] - a[1])[0]; \
      e.clip = most ? +most[0] : null; \
      e.taught = state.trainedAt !== undefined && msg.start > state.trainedAt; \
      setTimeout(() => { e.shown = $('last-label').textContent; e.note = $('robot-note').textContent; }, 0); \
      return event.call(this, msg); }; \
    const sleep = (ms) => new Promise((r) => setTimeout(r, ms)); \
    const changes = window.markerChanges = []; let last = null; \
    setInterval(() => { const m = window.marker(); if (m === last) return; last = m; \
      changes.push([Math.round(performance.now()), m]); if (changes.length > 60) changes.shift(); }, 10); \
    window.takeLog = []; \
    window.recordTakes = (plan) => { window.takesDone = false; (async () => { \
      const left = plan.slice(); \
      while (left.length) { \
        let seen = performance.now(), before = -1, m; \
        for (;;) { await sleep(10); m = window.marker(); \
          if (!left.some((p) => p[0] === m)) { before = m; continue; } \
          if (performance.now() - seen > 400 && before > 0) break; seen = performance.now(); } \
        const [pre, clip, gesture, seconds] = left.splice(left.findIndex((p) => p[0] === m), 1)[0]; \
        $('gesture').value = gesture; $('seconds').value = seconds; \
        const clicked = performance.now(); const log = { gesture, seconds, pre, clip, clicked: Math.round(clicked) }; \
        $('record').click(); \
        while (!state.recording) await sleep(10); \
        log.start = window.marker(); log.countdown = performance.now() - clicked; \
        while (state.recording) await sleep(10); \
        log.end = window.marker(); window.takeLog.push(log); } \
      window.takesDone = true; })(); return 1; }; \
  })();";

/// One browser test at a time: four Chromiums and servers at once on a small machine drop
/// enough frames to turn close calls into failures.
static ONE_BROWSER: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn the_live_page_shows_the_sign_the_camera_plays() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A stream of one System A sign, performers taking turns, rests between: the fake camera
    // loops it. Its performers are among the demo model's own eight (seed 1, as `demo_models`):
    // this test checks the page, not how far the model carries to other people.
    let mp4 = d.join("signs.mp4");
    let mp4s = mp4.to_string_lossy();
    mudra(&[
        "synth",
        "--continuous",
        "--out",
        &mp4s,
        "--protocol",
        "a",
        "--gestures",
        "ABOVE",
        "--minutes",
        "0.4",
        "--width",
        "320",
        "--height",
        "240",
        "--fps",
        "15",
        "--distractors",
        "0",
        "--rest",
        "1.5",
        "2.5",
        "--seed",
        "1",
    ]);
    let y4m = d.join("signs.y4m");
    ffmpeg(&["-i", &mp4s, "-pix_fmt", "yuv420p", &y4m.to_string_lossy()]);
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = start(d, &args);
    let url = format!("{}/", server.base);
    let mut b = Browser::start(&browser, &url, Some(&y4m), &d.join("profile"));
    b.wait_for(
        "window.mudra && window.mudra.frames > 10",
        Duration::from_secs(60),
        "JSON.stringify(window.mudra)",
    );
    // As many signs as the stream shows in one pass of the loop, each its own event.
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("signs.mp4.truth.json")).unwrap()).unwrap();
    let signs = truth["segments"].as_array().unwrap().len();
    assert!(signs >= 3, "{truth}");
    let summary = "JSON.stringify({events: window.mudra.events, robot: window.mudra.robot, \
                   errors: window.mudra.errors, dropped: window.mudra.dropped, frames: window.mudra.frames})";
    b.wait_for(&format!("window.mudra.events.length >= {signs}"), Duration::from_secs(150), summary);
    // The robot mid-gesture, and the overlay on the next movement when it starts soon enough.
    std::thread::sleep(Duration::from_millis(1200));
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(3)
        && b.eval("!!(window.mudra.seen && window.mudra.seen.region)") != true
    {
        std::thread::sleep(Duration::from_millis(50));
    }
    let png = b.screenshot();
    keep_screenshot(&png, d, "live.png");
    // The overlay had a moving region to draw while the signs were made (a whole-frame model
    // has no fingertip).
    let seen =
        b.eval("JSON.stringify([window.mudra.regions || 0, window.mudra.tips || 0, window.mudra.frames])");
    let seen: Vec<u64> = serde_json::from_str(seen.as_str().unwrap_or("[]")).unwrap_or_default();
    assert!(
        seen.len() == 3 && seen[0] > 5 && seen[0] < seen[2] && seen[1] == 0,
        "regions, tips, frames: {seen:?}"
    );
    // The robot plays the last sign through to its last frame.
    b.wait_for(
        "window.mudra.robot && !window.mudra.robot.playing && window.mudra.robot.frames > 5 && \
         window.mudra.robot.frame === window.mudra.robot.frames - 1",
        Duration::from_secs(30),
        summary,
    );
    let summary = b.eval(summary);
    eprintln!("live page: {summary}");
    let seen: serde_json::Value = serde_json::from_str(summary.as_str().unwrap()).unwrap();
    let events = seen["events"].as_array().unwrap();
    // Every sign shown is named ABOVE (no unknown gesture, no other sign), and the page shows it.
    for e in events {
        assert_eq!(e["label"], "ABOVE", "every sign shown is recognised: {summary}");
        assert_eq!(e["robot"], "moves", "the robot imitates every sign: {summary}");
    }
    assert_eq!(b.eval("document.getElementById('last-label').textContent"), "ABOVE");
    // The robot played ABOVE's motion once for each of them, drawing its frames as it went.
    let robot = &seen["robot"];
    assert_eq!(robot["gesture"], "ABOVE", "{summary}");
    let plays = robot["plays"].as_u64().unwrap_or(0);
    assert_eq!(plays, events.len() as u64, "a motion played for every sign: {summary}");
    assert!(robot["drawn"].as_u64().is_some_and(|n| n >= 5 * plays), "{summary}");
    assert!(
        b.eval("document.getElementById('robot-note').textContent").as_str()
            == Some("HOAP-2 imitating ABOVE"),
        "{summary}"
    );
    // Between the signs the robot copies the drawn signer's arms, frame by frame, wherever the
    // body models are installed.
    let copies = mudra::track::holistic::HolisticModels::locate().is_ok();
    let copying =
        b.eval("JSON.stringify([window.mudra.copying, window.mudra.robot.copied, window.mudra.copyMs])");
    let copying: serde_json::Value = serde_json::from_str(copying.as_str().unwrap()).unwrap();
    assert_eq!(copying[0], copies, "the page copies where the body models are: {copying}");
    if copies {
        assert!(copying[1].as_u64().is_some_and(|n| n > 20), "poses copied: {copying}");
        assert!(copying[2].as_f64().is_some_and(|ms| ms > 0.0 && ms < 500.0), "copy delay: {copying}");
    }
}

#[test]
fn the_files_page_recognises_an_uploaded_sign() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let set = d.join("set");
    synth_clips(&set, "ARISE", "7", &[]);
    let video = first_clip(&set, "ARISE");
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = start(d, &args);
    let url = format!("{}/files", server.base);
    let mut b = Browser::start(&browser, &url, None, &d.join("profile"));
    b.wait_for(
        "document.getElementById('model').options.length > 0",
        Duration::from_secs(30),
        "document.body.innerText",
    );
    let doc = b.call("DOM.getDocument", serde_json::json!({}));
    let root = doc["root"]["nodeId"].clone();
    let node = b.call("DOM.querySelector", serde_json::json!({"nodeId": root, "selector": "#file"}));
    b.call(
        "DOM.setFileInputFiles",
        serde_json::json!({"nodeId": node["nodeId"], "files": [video.to_string_lossy()]}),
    );
    b.eval("document.getElementById('go').click()");
    b.wait_for(
        "window.mudra.result || window.mudra.error",
        Duration::from_secs(120),
        "JSON.stringify(window.mudra)",
    );
    std::thread::sleep(Duration::from_millis(1000));
    let png = b.screenshot();
    keep_screenshot(&png, d, "files.png");
    let label = b.eval("window.mudra.result && window.mudra.result.label");
    assert_eq!(label, "ARISE", "{}", b.eval("JSON.stringify(window.mudra.error)"));
    // A file that is no video: a clear error on the page.
    let junk = d.join("notes.mp4");
    std::fs::write(&junk, b"these are notes, not a video").unwrap();
    b.call(
        "DOM.setFileInputFiles",
        serde_json::json!({"nodeId": node["nodeId"], "files": [junk.to_string_lossy()]}),
    );
    b.eval("document.getElementById('go').click()");
    b.wait_for("window.mudra.error", Duration::from_secs(60), "JSON.stringify(window.mudra)");
    let err = b.eval("window.mudra.error");
    assert!(err.as_str().is_some_and(|e| e.contains("not a video")), "{err}");
}

/// The corners' white squares of a marker (as `window.marker()` reads them), drawn while
/// `enable` holds.
fn squares(marker: u32, enable: &str) -> String {
    [(1, "7", "7"), (2, "iw-21", "7"), (4, "7", "ih-21"), (8, "iw-21", "ih-21")]
        .iter()
        .filter(|(bit, ..)| marker & bit != 0)
        .map(|(_, x, y)| format!(",drawbox=x={x}:y={y}:w=14:h=14:color=white:t=fill:enable='{enable}'"))
        .collect()
}

/// One stretch of the fake camera's loop: `clip` after `pre` s of its first frame (the pre-roll,
/// marked `pre_marker`), then `post` s of its last frame; the clip and its end marked `marker`.
struct Stretch {
    clip: PathBuf,
    pre_marker: u32,
    marker: u32,
    pre: f64,
    post: f64,
}

/// The stretches one after the other at 320 x 240 (`fps`), as the y4m a fake camera loops. The
/// four corners are black in every frame, so the markers read alike on any background (and the
/// squares look alike to the position-free orientation histograms).
fn camera_loop(stretches: &[Stretch], fps: u32, y4m: &Path) {
    let mut args: Vec<String> = Vec::new();
    let mut graph = String::new();
    let corners = ["0:0", "iw-28:0", "0:ih-28", "iw-28:ih-28"]
        .map(|xy| {
            let (x, y) = xy.split_once(':').unwrap();
            format!(",drawbox=x={x}:y={y}:w=28:h=28:color=black:t=fill")
        })
        .concat();
    for (i, s) in stretches.iter().enumerate() {
        args.extend(["-i".into(), s.clip.to_string_lossy().into_owned()]);
        let (pre, post) = (s.pre, s.post);
        graph += &format!(
            "[{i}:v]fps={fps},scale=320:240,setsar=1,\
             tpad=start_duration={pre}:start_mode=clone:stop_duration={post}:stop_mode=clone{corners}{}{}[s{i}];",
            squares(s.pre_marker, &format!("lt(t,{pre})")),
            squares(s.marker, &format!("gte(t,{pre})")),
        );
    }
    graph += &(0..stretches.len()).map(|i| format!("[s{i}]")).collect::<String>();
    graph += &format!("concat=n={}:v=1[v]", stretches.len());
    args.extend(["-filter_complex".into(), graph, "-map".into(), "[v]".into()]);
    args.extend(["-pix_fmt".into(), "yuv420p".into(), y4m.to_string_lossy().into_owned()]);
    ffmpeg(&args.iter().map(String::as_str).collect::<Vec<_>>());
}

/// The pre-roll before each take: more than the page's 3-second countdown, so that a take begun
/// as the pre-roll appears starts while the camera is still, before the gesture.
const PRE_ROLL: f64 = 3.5;

/// The Teach page at `url` with the fake camera playing `y4m`, reloaded with [`MARKERS`] and
/// then given [`TEACH_HOOKS`].
fn open_teach(browser: &Path, url: &str, y4m: &Path, profile: &Path) -> Browser {
    let mut br = Browser::start(browser, url, Some(y4m), profile);
    br.call("Page.enable", serde_json::json!({}));
    br.call("Page.addScriptToEvaluateOnNewDocument", serde_json::json!({"source": MARKERS}));
    br.call("Page.navigate", serde_json::json!({"url": url}));
    br.wait_for(
        "window.sentMarkers && window.mudra && window.mudra.record && \
         document.getElementById('status').textContent === 'connected'",
        Duration::from_secs(60),
        "document.body.innerText",
    );
    br.eval(TEACH_HOOKS);
    br
}

/// Records the takes of `plan` (`(pre-roll marker, marker of the clip it leads into, gesture,
/// seconds)`, in the order the camera plays them) with the Record button, waits for the server
/// to keep them, and checks that each take ran from its pre-roll into its own clip.
fn record_takes(br: &mut Browser, plan: &[(u32, u32, &str, &str)]) {
    let js: Vec<String> = plan.iter().map(|(p, c, g, s)| format!("[{p}, {c}, '{g}', '{s}']")).collect();
    br.eval(&format!("window.recordTakes([{}])", js.join(", ")));
    let mut wanted: std::collections::BTreeMap<&str, usize> = Default::default();
    for (.., g, _) in plan {
        *wanted.entry(g).or_default() += 1;
    }
    let counts: Vec<String> =
        wanted.iter().map(|(g, n)| format!("(window.mudra.takes['{g}'] || 0) >= {n}")).collect();
    br.wait_for(
        &format!(
            "(window.takesDone && {}) || window.mudra.errors.some(e => e.includes('take'))",
            counts.join(" && ")
        ),
        Duration::from_secs(150),
        "JSON.stringify({takes: window.mudra.takes, log: window.takeLog, changes: window.markerChanges, \
         errors: window.mudra.errors})",
    );
    let errors = br.eval("JSON.stringify(window.mudra.errors.filter(e => e.includes('take')))");
    assert_eq!(errors, "[]", "every take is kept");
    let log = br.eval("JSON.stringify(window.takeLog)");
    let log: Vec<serde_json::Value> = serde_json::from_str(log.as_str().unwrap()).unwrap();
    let changes = br.eval("JSON.stringify(window.markerChanges)");
    eprintln!("takes: {log:?}\nmarker changes (page ms, marker): {changes}");
    assert_eq!(log.len(), plan.len(), "{log:?}");
    for take in &log {
        let gesture = &take["gesture"];
        // The page's countdown ran its three seconds.
        assert!(take["countdown"].as_f64().is_some_and(|ms| ms >= 2900.0), "{log:?}");
        // Begun still in the pre-roll, ended in the clip it led into (its end's stillness).
        assert_eq!(take["start"], take["pre"], "a take of {gesture} begins in its pre-roll: {log:?}");
        assert_eq!(take["end"], take["clip"], "a take of {gesture} ends in its clip: {log:?}");
    }
}

/// Waits until the taught model has answered each clip of `expected` (marker, label), then
/// checks that every event the taught model made while one of them played carries its label;
/// returns those events.
fn taught_events(br: &mut Browser, expected: &[(u32, &str)], timeout: Duration) -> Vec<serde_json::Value> {
    let each: Vec<String> = expected
        .iter()
        .map(|(m, _)| format!("window.mudra.events.some(e => e.taught && e.clip === {m})"))
        .collect();
    br.wait_for(
        &each.join(" && "),
        timeout,
        "JSON.stringify({taught: window.mudra.events.filter(e => e.taught), errors: window.mudra.errors})",
    );
    let all = br.eval("JSON.stringify(window.mudra.events.filter(e => e.taught))");
    let all: Vec<serde_json::Value> = serde_json::from_str(all.as_str().unwrap()).unwrap();
    eprintln!("taught model's events: {all:?}");
    let mut marked = Vec::new();
    for e in &all {
        let Some(&(_, label)) = expected.iter().find(|(m, _)| e["clip"] == *m) else { continue };
        assert_eq!(e["label"], label, "while the clip of {label} played (every taught event: {all:?})");
        marked.push(e.clone());
    }
    marked
}

#[test]
fn the_teach_page_learns_two_gestures_and_recognises_them() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let set = d.join("set");
    synth_clips(&set, "ABOVE,ARISE", "3", &["--width", "320", "--height", "240"]);
    // The fake camera loops ABOVE, taught as HELLO, and ARISE, taught as THANKS, each after its
    // pre-roll: ABOVE's marked with a square in the bottom left corner and the clip in the top
    // left (markers 4 and 1), ARISE's bottom right and top right (8 and 2).
    let stretch = |g: &str, pre_marker, marker| Stretch {
        clip: first_clip(&set, g),
        pre_marker,
        marker,
        pre: PRE_ROLL,
        post: 1.5,
    };
    let y4m = d.join("two.y4m");
    camera_loop(&[stretch("ABOVE", 4, 1), stretch("ARISE", 8, 2)], 15, &y4m);
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = start(d, &args);
    let url = format!("{}/teach", server.base);
    let mut br = open_teach(&browser, &url, &y4m, &d.join("profile"));
    // Two takes of each (the 2.8 s clips in 4 s takes), as a user makes them.
    let plan = [(4, 1, "HELLO", "4"), (8, 2, "THANKS", "4"), (4, 1, "HELLO", "4"), (8, 2, "THANKS", "4")];
    record_takes(&mut br, &plan);
    br.eval("document.getElementById('train').click()");
    br.wait_for("window.mudra.trained", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    // Each clip, played again, is answered with its own label, never an unknown gesture.
    let marked = taught_events(&mut br, &[(1, "HELLO"), (2, "THANKS")], Duration::from_secs(90));
    // Taught with the body tracker, a sign keeps its own motion and the robot signs it back; taught
    // from whole frames it has none, and the robot stays still.
    let body = mudra::track::holistic::HolisticModels::locate().is_ok();
    let kind = if body { "moves" } else { "not_in_lexicon" };
    assert!(marked.iter().all(|e| e["robot"] == kind), "a taught sign: the robot answers {kind}: {marked:?}");
    if body {
        let note = br.eval("document.getElementById('robot-note').textContent");
        assert!(note.as_str().is_some_and(|n| n.contains("as the takes taught it")), "{note}");
    }
    br.eval("document.getElementById('save').click()");
    br.wait_for("window.mudra.saved", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    std::thread::sleep(Duration::from_millis(500));
    let png = br.screenshot();
    keep_screenshot(&png, d, "teach.png");
    assert!(server.models_dir.join("taught.json").exists(), "the model is saved in the models folder");
}

#[test]
fn the_teach_page_learns_pointing_gestures_and_the_robot_traces_them() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let Some(ego) = common::egogestar_with_ffmpeg() else { return };
    // The server's default tracker follows the hand, and the page names it: the hybrid where
    // the hand models are (required under CI), else the classical one.
    let sizes = mudra::track::TrackerConfig::default().hand_models();
    let models = common::require::found(common::Need::Models, mudra::track::learned::Models::locate(sizes));
    let tracker = if models.is_some() { "hybrid" } else { "classical" };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Two takes each of `up` and `down` drawn with a fingertip, each after its pre-roll (`up`'s
    // marked bottom left, both bottom corners for the shorter up/2, its clip top left: markers 4,
    // 12 and 1; `down`'s bottom right and top right: 8 and 2), then a third `up`, held out,
    // marked in both top corners (3) with a short stillness before it. The held-out `up` is
    // up/10, not up/3: at the page's 320 x 240 the hand landmarks see one finger alone in under
    // half of up/3's frames, so the hand rule refuses it (at full size it passes: the unit tests
    // in src/serve/teach.rs recognise it through the live engine); up/4-10 pass with margin.
    let clip = |rel: &str| ego.join(format!("videos/{rel}.mp4"));
    let take = |rel: &str, pre_marker, marker| Stretch {
        clip: clip(rel),
        pre_marker,
        marker,
        pre: PRE_ROLL,
        post: 1.5,
    };
    let stretches = [
        take("up/1", 4, 1),
        take("down/1", 8, 2),
        take("up/2", 12, 1),
        take("down/2", 8, 2),
        Stretch { clip: clip("up/10"), pre_marker: 3, marker: 3, pre: 1.0, post: 1.5 },
    ];
    let y4m = d.join("pointing.y4m");
    camera_loop(&stretches, 30, &y4m);
    let margs = demo_model_args();
    let margs: Vec<&str> = margs.iter().map(String::as_str).collect();
    let server = start(d, &margs);
    let url = format!("{}/teach", server.base);
    let mut br = open_teach(&browser, &url, &y4m, &d.join("profile"));
    // Pointing gestures are chosen as a user would, before the first take.
    br.eval("const r = document.querySelector('input[name=kind][value=pointing]'); r.click(); 1");
    br.wait_for("window.mudra.kind === 'pointing'", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    // The clips of 2.7-2.9 s in 4 s takes, up/2 (1.4 s) in a 2.5 s one.
    let plan = [(4, 1, "up", "4"), (8, 2, "down", "4"), (12, 1, "up", "2.5"), (8, 2, "down", "4")];
    record_takes(&mut br, &plan);
    // Fixed once takes exist.
    assert_eq!(br.eval("document.getElementById('kind').disabled"), true);
    assert_eq!(br.eval("window.mudra.tracker"), tracker);
    let note = br.eval("document.getElementById('kind-note').textContent");
    assert!(
        note.as_str().is_some_and(|n| n.contains(&format!("The {tracker} tracker follows the hand"))),
        "{note}"
    );
    br.eval("document.getElementById('train').click()");
    br.wait_for("window.mudra.trained", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    // The held-out `up` is recognised as `up` (every event the taught model makes while it
    // plays), shown, and traced by the robot.
    let marked = taught_events(&mut br, &[(3, "up")], Duration::from_secs(120));
    for e in &marked {
        assert_eq!(e["robot"], "traces", "{e}");
        assert_eq!(e["shown"], "up", "the page shows the label: {e}");
        assert!(e["note"].as_str().is_some_and(|n| n.contains("traces the seen fingertip path")), "{e}");
    }
    // Recognising with the fingertip model, the page drew a fingertip on the moving hand.
    let tips = br.eval("window.mudra.tips || 0");
    assert!(tips.as_u64().is_some_and(|n| n > 5), "frames with a fingertip drawn: {tips}");
    // With the hybrid, the fingertip drawn during a gesture is the followed landmarks'.
    let followed = br.eval("window.mudra.followedTips || 0");
    if tracker == "hybrid" {
        assert!(followed.as_u64().is_some_and(|n| n > 5), "frames with the landmarks' fingertip: {followed}");
    } else {
        assert_eq!(followed, 0);
    }
    // The robot mid-trace.
    std::thread::sleep(Duration::from_millis(1000));
    let png = br.screenshot();
    keep_screenshot(&png, d, "teach-pointing.png");
    br.eval("document.getElementById('name').value = 'pointing'; document.getElementById('save').click()");
    br.wait_for("window.mudra.saved", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    let model =
        mudra::model::Model::load(&server.models_dir.join("pointing.json")).expect("the usual model file");
    assert!(model.pipeline.is_fingertip(), "a fingertip model: {}", model.pipeline.name());
}

/// One synthetic System A sample of each of `gestures` (comma-separated) as MP4, under
/// `set/<GESTURE>/`, rendered with `seed` and any `extra` options of `mudra synth`.
fn synth_clips(set: &Path, gestures: &str, seed: &str, extra: &[&str]) {
    let out = set.to_string_lossy();
    let mut args = vec![
        "synth",
        "--out",
        &out,
        "--protocol",
        "a",
        "--gestures",
        gestures,
        "--samples",
        "1",
        "--performers",
        "1",
        "--format",
        "mp4",
        "--seed",
        seed,
    ];
    args.extend_from_slice(extra);
    mudra(&args);
}

/// The first clip `synth_clips` wrote for `gesture`.
fn first_clip(set: &Path, gesture: &str) -> PathBuf {
    std::fs::read_dir(set.join(gesture))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .next()
        .expect("a video")
}
