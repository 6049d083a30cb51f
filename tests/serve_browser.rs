//! `mudra serve` in a real headless Chromium: a fake camera playing a synthetic sign, the Live
//! page must show its label; a sign's video uploaded on the Files page must be recognised.
//! Each saves a screenshot (in the test's folder, and in `MUDRA_SCREENSHOTS=DIR` when set).
//!
//! Skips when chromium or ffmpeg is missing, or fails under CI (`MUDRA_REQUIRE_CHROMIUM=1`,
//! `MUDRA_REQUIRE_FFMPEG=1`): see [`common::require`].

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

/// `window.takeOf(which, name)`: records one take of `name` while the camera shows marker
/// `which` (as `window.marker()` reads it), from its next appearance to its end.
const TAKE_OF: &str = "window.takeOf = (which, name) => new Promise((done) => { \
    let phase = 0; const t = setInterval(() => { const m = window.marker(); \
      if (phase === 0 && m !== which) phase = 1; \
      else if (phase === 1 && m === which) { phase = 2; window.mudra.recording = true; \
        window.mudraSend({cmd: 'take_start', gesture: name}); } \
      else if (phase === 2 && m !== which) { clearInterval(t); window.mudra.recording = false; \
        window.mudraSend({cmd: 'take_end'}); setTimeout(done, 300); } }, 20); });";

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
    b.wait_for(
        "window.mudra.events.some(e => e.label === 'ABOVE')",
        Duration::from_secs(120),
        "JSON.stringify({events: window.mudra.events, errors: window.mudra.errors, frames: window.mudra.frames})",
    );
    // The robot mid-gesture, and the overlay on the next movement when it starts soon enough.
    std::thread::sleep(Duration::from_millis(1200));
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(3)
        && b.eval("!!(window.mudra.seen && window.mudra.seen.region)") != true
    {
        std::thread::sleep(Duration::from_millis(50));
    }
    let shown = b.eval("document.getElementById('last-label').textContent");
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
    let summary = b.eval("JSON.stringify({events: window.mudra.events, dropped: window.mudra.dropped, frames: window.mudra.frames})");
    eprintln!("live page: {summary}");
    assert!(
        shown.as_str().is_some_and(|s| s == "ABOVE" || s == "unknown gesture"),
        "the page shows the last gesture: {shown}"
    );
    let events: serde_json::Value = serde_json::from_str(summary.as_str().unwrap()).unwrap();
    let ev = events["events"].as_array().unwrap();
    let right = ev.iter().filter(|e| e["label"] == "ABOVE").count();
    let wrong = ev.iter().filter(|e| e["label"].is_string() && e["label"] != "ABOVE").count();
    assert!(right > wrong, "more right labels than wrong ones: {summary}");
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

#[test]
fn the_teach_page_learns_two_gestures_and_recognises_them() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let set = d.join("set");
    synth_clips(&set, "ABOVE,ARISE", "3", &["--width", "320", "--height", "240"]);
    let first = |g: &str| first_clip(&set, g);
    let (a, b) = (first("ABOVE"), first("ARISE"));
    // One gesture after the other, each with a second of stillness around it, looped by the fake
    // camera. A white square in the top left corner marks the first gesture's stretch, one in
    // the top right the second's, so the page knows which is playing (the squares look alike to
    // the position-free orientation histograms).
    let y4m = d.join("two.y4m");
    let pad = "tpad=start_duration=1:start_mode=clone:stop_duration=1:stop_mode=clone";
    let graph = format!(
        "[0:v]{pad},drawbox=x=0:y=0:w=14:h=14:color=white:t=fill[a];\
         [1:v]{pad},drawbox=x=iw-14:y=0:w=14:h=14:color=white:t=fill[b];[a][b]concat=n=2:v=1[v]"
    );
    ffmpeg(&[
        "-i",
        &a.to_string_lossy(),
        "-i",
        &b.to_string_lossy(),
        "-filter_complex",
        &graph,
        "-map",
        "[v]",
        "-pix_fmt",
        "yuv420p",
        &y4m.to_string_lossy(),
    ]);
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = start(d, &args);
    let url = format!("{}/teach", server.base);
    let mut br = Browser::start(&browser, &url, Some(&y4m), &d.join("profile"));
    br.wait_for("window.mudra && window.mudra.record", Duration::from_secs(30), "document.body.innerText");
    // Which gesture the camera shows now: 1 (top left square), 2 (top right) or 0 (read inside
    // the squares, clear of the red border the page draws while recording; green channel).
    br.eval(&format!(
        "window.marker = () => {{ const g = document.getElementById('camera').getContext('2d'); \
         const l = g.getImageData(11, 11, 1, 1).data[1], r = g.getImageData(308, 11, 1, 1).data[1]; \
         return l > 200 && r < 150 ? 1 : r > 200 && l < 150 ? 2 : 0; }}; {TAKE_OF} 1"
    ));
    for k in 0..2 {
        br.eval("window.takeOf(1, 'HELLO')");
        br.eval("window.takeOf(2, 'THANKS')");
        br.wait_for(
            &format!("(window.mudra.takes.HELLO || 0) > {k} && (window.mudra.takes.THANKS || 0) > {k}"),
            Duration::from_secs(60),
            "JSON.stringify(window.mudra)",
        );
    }
    br.eval("document.getElementById('train').click()");
    br.wait_for("window.mudra.trained", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    br.wait_for(
        "window.mudra.events.some(e => e.label === 'HELLO') && window.mudra.events.some(e => e.label === 'THANKS')",
        Duration::from_secs(90),
        "JSON.stringify(window.mudra)",
    );
    br.eval("document.getElementById('save').click()");
    br.wait_for("window.mudra.saved", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    std::thread::sleep(Duration::from_millis(500));
    let png = br.screenshot();
    keep_screenshot(&png, d, "teach.png");
    assert!(server.models_dir.join("taught.json").exists(), "the model is saved in the models folder");
    let summary = br.eval("JSON.stringify(window.mudra.events)");
    eprintln!("teach page events: {summary}");
}

#[test]
fn the_teach_page_learns_pointing_gestures_and_the_robot_traces_them() {
    let Some(browser) = tools() else { return };
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let Some(ego) = common::egogestar_with_ffmpeg() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Two takes each of `up` and `down` drawn with a fingertip, then a third `up` to recognise,
    // each with stillness around it, looped by the fake camera. A white square in a black corner
    // marks the takes: top left `up`, top right `down`, none the third `up` (the corners are
    // black in every clip, so the markers read alike on any background and stay still in a take).
    let clips = [("up/1", 1), ("down/1", 2), ("up/2", 1), ("down/2", 2), ("up/3", 0)];
    let mut args: Vec<String> = Vec::new();
    let mut graph = String::new();
    for (i, (clip, marker)) in clips.iter().enumerate() {
        args.extend(["-i".into(), ego.join(format!("videos/{clip}.mp4")).to_string_lossy().into_owned()]);
        // The third `up` stays still long enough for its event to arrive before the loop
        // starts again.
        let stop = if *marker == 0 { 3 } else { 1 };
        let square = match marker {
            1 => ",drawbox=x=7:y=7:w=14:h=14:color=white:t=fill",
            2 => ",drawbox=x=iw-21:y=7:w=14:h=14:color=white:t=fill",
            _ => "",
        };
        graph += &format!(
            "[{i}:v]fps=30,scale=320:240,setsar=1,\
             tpad=start_duration=1:start_mode=clone:stop_duration={stop}:stop_mode=clone,\
             drawbox=x=0:y=0:w=28:h=28:color=black:t=fill,drawbox=x=iw-28:y=0:w=28:h=28:color=black:t=fill\
             {square}[s{i}];"
        );
    }
    graph += &(0..clips.len()).map(|i| format!("[s{i}]")).collect::<String>();
    graph += &format!("concat=n={}:v=1[v]", clips.len());
    let y4m = d.join("pointing.y4m");
    args.extend(["-filter_complex".into(), graph, "-map".into(), "[v]".into()]);
    args.extend(["-pix_fmt".into(), "yuv420p".into(), y4m.to_string_lossy().into_owned()]);
    ffmpeg(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let margs = demo_model_args();
    let margs: Vec<&str> = margs.iter().map(String::as_str).collect();
    let server = start(d, &margs);
    let url = format!("{}/teach", server.base);
    let mut br = Browser::start(&browser, &url, Some(&y4m), &d.join("profile"));
    br.wait_for(
        "window.mudra && window.mudra.record && document.getElementById('status').textContent === 'connected'",
        Duration::from_secs(30),
        "document.body.innerText",
    );
    // Pointing gestures are chosen as a user would, before the first take.
    br.eval("const r = document.querySelector('input[name=kind][value=pointing]'); r.checked = true; r.onchange(); 1");
    br.wait_for("window.mudra.kind === 'pointing'", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    // Which clip the camera shows (as in the sign test), and every event tagged with it and with
    // what the page shows once it has taken the event in.
    br.eval(&format!(
        "window.marker = () => {{ const g = document.getElementById('camera').getContext('2d'); \
         const l = g.getImageData(14, 14, 1, 1).data[1], r = g.getImageData(305, 14, 1, 1).data[1]; \
         return l > 200 && r < 80 ? 1 : r > 200 && l < 80 ? 2 : l < 80 && r < 80 ? 0 : -1; }}; \
         const events = window.mudra.events, push = events.push.bind(events); \
         events.push = (e) => {{ e.marker = window.marker(); setTimeout(() => {{ \
           e.shown = document.getElementById('last-label').textContent; \
           e.note = document.getElementById('robot-note').textContent; }}, 0); return push(e); }}; \
         {TAKE_OF} 1"
    ));
    for k in 0..2 {
        br.eval("window.takeOf(1, 'up')");
        br.eval("window.takeOf(2, 'down')");
        br.wait_for(
            &format!(
                "((window.mudra.takes.up || 0) > {k} && (window.mudra.takes.down || 0) > {k}) || \
                 window.mudra.errors.some(e => e.includes('take'))"
            ),
            Duration::from_secs(90),
            "JSON.stringify(window.mudra)",
        );
        let errors = br.eval("JSON.stringify(window.mudra.errors.filter(e => e.includes('take')))");
        assert_eq!(errors, "[]", "every take keeps a followed hand");
    }
    // Fixed once takes exist.
    assert_eq!(br.eval("document.getElementById('kind').disabled"), true);
    // Followed by the server's default tracker, which the page names.
    let sizes = mudra::track::TrackerConfig::default().hand_models();
    let tracker = if mudra::track::learned::Models::locate(sizes).is_ok() { "hybrid" } else { "classical" };
    assert_eq!(br.eval("window.mudra.tracker"), tracker);
    let note = br.eval("document.getElementById('kind-note').textContent");
    assert!(
        note.as_str().is_some_and(|n| n.contains(&format!("The {tracker} tracker follows the hand"))),
        "{note}"
    );
    br.eval("document.getElementById('train').click()");
    br.wait_for("window.mudra.trained", Duration::from_secs(30), "JSON.stringify(window.mudra)");
    // The camera then loops the takes and up/3. With two takes a gesture, up/3 is often refused
    // as ambiguous between up and down (a closer call on a loaded machine, where frames drop),
    // so the test asks for a recognised, traced `up` on any pass; the unit tests in
    // src/serve/teach.rs check up/3 itself through the live engine, without a browser.
    br.wait_for(
        "window.mudra.events.some(e => e.label === 'up' && e.robot === 'traces' && e.note)",
        Duration::from_secs(120),
        "JSON.stringify({events: window.mudra.events, errors: window.mudra.errors})",
    );
    let third =
        br.eval("JSON.stringify(window.mudra.events.find(e => e.label === 'up' && e.robot === 'traces'))");
    let third: serde_json::Value = serde_json::from_str(third.as_str().unwrap()).unwrap();
    assert_eq!(third["shown"], "up", "the page shows the label: {third}");
    assert!(third["note"].as_str().is_some_and(|n| n.contains("traces the seen fingertip path")), "{third}");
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
    let summary = br.eval("JSON.stringify(window.mudra.events)");
    eprintln!("teach page pointing events: {summary}");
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
