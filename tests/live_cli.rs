//! `mudra live` on a stream file built here (five held-out synthetic signs joined by pauses, as
//! MP4): one JSON line per gesture and the HOAP-2's motion files; and its faults, each with its
//! exit status: ffmpeg dying part-way, no camera, Ctrl-C, a consumer slower than the source, a
//! corrupt stretch of video.

use crate::common;
use crate::streams;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use mudra::live::{SpottedEvent, Truth};

use common::{have_ffmpeg, mudra, stderr, stdout};

const SIZE: (usize, usize) = (320, 240);
const FPS: f64 = 15.0;

/// The model file and the stream's MP4 bytes with its truth, made once.
fn fixture() -> &'static (String, Vec<u8>, Truth) {
    static F: OnceLock<(String, Vec<u8>, Truth)> = OnceLock::new();
    F.get_or_init(|| {
        let (model, held) = streams::system_a();
        let tmp = tempfile::tempdir().unwrap();
        let mp4 = tmp.path().join("stream.mp4");
        let truth = streams::write_signs_mp4(&mp4, &held[..5], SIZE, FPS, 1.0);
        (serde_json::to_string(model).unwrap(), std::fs::read(&mp4).unwrap(), truth)
    })
}

/// Writes the model and the stream into `dir`.
fn files(dir: &Path) -> (PathBuf, PathBuf, &'static Truth) {
    let (model, mp4, truth) = fixture();
    let (m, s) = (dir.join("model.json"), dir.join("stream.mp4"));
    std::fs::write(&m, model).unwrap();
    std::fs::write(&s, mp4).unwrap();
    (m, s, truth)
}

fn events(out: &str) -> Vec<SpottedEvent> {
    out.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}"))).collect()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn one_json_line_a_gesture_and_the_robot_answers() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (model, stream, truth) = files(tmp.path());
    let robot = tmp.path().join("robot");
    let o = mudra(&["live", p(&model), p(&stream), "--fast", "--json", "--mimic", p(&robot)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let found = events(&stdout(&o));
    assert_eq!(found.len(), truth.segments.len(), "{found:#?}");
    let r = streams::score(&found, truth);
    assert!(r.matched >= 4 && r.wrong.is_empty() && r.false_alarms == 0, "{}", streams::summary(&r));
    for e in found.iter().filter(|e| e.label.is_some()) {
        assert!(robot.join(format!("{}.csv", e.label.as_ref().unwrap())).is_file(), "{e:?}");
    }
    let err = stderr(&o);
    assert!(err.contains("input ended") && err.contains("5 gestures"), "{err}");
    // In text, one line a gesture.
    let o = mudra(&["live", p(&model), p(&stream), "--fast"]);
    let out = stdout(&o);
    assert_eq!(out.lines().count(), truth.segments.len(), "{out}");
    assert!(out.contains(truth.segments[0].label.as_deref().unwrap()), "{out}");
}

#[test]
fn ffmpeg_dying_part_way_keeps_the_events_and_exits_3() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (model, stream, truth) = files(tmp.path());
    // ffmpeg's output cut off in the middle of a frame, 60% into the stream.
    let frames = (truth.segments.last().unwrap().end * FPS) as usize;
    let bytes = frames * 6 / 10 * SIZE.0 * SIZE.1 * 3 + 1000;
    let wrapper = tmp.path().join("ffmpeg");
    std::fs::write(&wrapper, format!("#!/bin/sh\nffmpeg \"$@\" | head -c {bytes}\n")).unwrap();
    Command::new("chmod").arg("+x").arg(&wrapper).status().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mudra"))
        .args(["live", p(&model), p(&stream), "--fast", "--json"])
        .env("MUDRA_FFMPEG", &wrapper)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("input failed") && err.contains("middle of a frame"), "{err}");
    let found = events(&stdout(&o));
    assert!(!found.is_empty() && found.len() < truth.segments.len(), "{found:#?}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn no_camera_says_what_to_pass_instead() {
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("model.json");
    std::fs::write(&model, &fixture().0).unwrap();
    let mut inputs = vec!["v4l2:/dev/video-mudra-none"];
    if !Path::new("/dev/video0").exists() {
        inputs.push("");
    }
    for input in inputs {
        let mut args = vec!["live", p(&model)];
        if !input.is_empty() {
            args.push(input);
        }
        let o = mudra(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains("no camera") && err.contains("video file"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn webots_that_cannot_be_driven_says_what_to_do_before_reading_anything() {
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("model.json");
    std::fs::write(&model, &fixture().0).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mudra"))
        .args(["live", p(&model), "no-such-take.mp4", "--webots"])
        .env_remove("WEBOTS_CONTROLLER_URL")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    // A build without the feature says how to build one; a build with it, what to set.
    let why = if cfg!(feature = "webots") { "WEBOTS_CONTROLLER_URL is not set" } else { "--features webots" };
    assert!(err.contains(why) && !err.contains("no-such-take"), "{err}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_with_a_clean_summary() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (model, stream, truth) = files(tmp.path());
    // Played at its own rate, interrupted after the first sign has ended.
    let child = Command::new(env!("CARGO_BIN_EXE_mudra"))
        .args(["live", p(&model), p(&stream), "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs_f64(truth.segments[0].end + 1.2));
    // SAFETY: signalling a child process this test started and has not reaped.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let t = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(t.elapsed() < Duration::from_secs(5), "took {:?} to stop", t.elapsed());
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("stopped (Ctrl-C)") && err.contains("frames"), "{err}");
    let found = events(&stdout(&o));
    assert!(!found.is_empty() && found.len() < truth.segments.len(), "{found:#?}");
    // Played in real time, the latency counts the wait for the end: still well under a second.
    assert!(found.iter().all(|e| e.latency_ms < 1000.0), "{found:#?}");
}

#[test]
fn a_consumer_slower_than_the_source_drops_and_counts_frames() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("model.json");
    std::fs::write(&model, &fixture().0).unwrap();
    // A live source far faster than the engine: large frames, generated as fast as they can be.
    let o =
        mudra(&["live", p(&model), "lavfi:color=c=gray:size=640x480:rate=600:duration=1", "--queue", "1"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let count = |what: &str| -> u64 {
        let i = err.find(what).unwrap_or_else(|| panic!("no '{what}' in {err}"));
        err[..i].split_whitespace().last().unwrap().trim_start_matches('(').parse().unwrap()
    };
    let (frames, dropped) = (count(" frames in"), count(" dropped"));
    assert!(dropped > 0, "{err}");
    assert_eq!(frames + dropped, 600, "{err}");
}

#[test]
fn a_corrupt_stretch_is_passed_over() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (model, stream, truth) = files(tmp.path());
    let mut bytes = std::fs::read(&stream).unwrap();
    let n = bytes.len();
    for (i, b) in bytes[n * 45 / 100..n * 50 / 100].iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(151) ^ 0x5a;
    }
    std::fs::write(&stream, &bytes).unwrap();
    let o = mudra(&["live", p(&model), p(&stream), "--fast", "--json"]);
    let err = stderr(&o);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{err}");
    assert!(err.contains("frames in") && !err.contains("panicked"), "{err}");
    let found = events(&stdout(&o));
    let r = streams::score(&found, truth);
    // The signs before and after the damage are still found (those in it may come out wrong).
    let first = &truth.segments[0];
    assert!(found.iter().any(|e| e.label == first.label && e.end <= first.end + 0.5), "{found:#?}");
    assert!(found.iter().any(|e| e.start > truth.segments[3].start - 0.5), "{found:#?}");
    assert!(r.matched >= 2 && r.false_alarms == 0, "{}", streams::summary(&r));
}
