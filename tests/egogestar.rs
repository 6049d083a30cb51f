//! The cross-modal workflow on the shared EgoGestAR data, through the command line: a fingertip
//! model trained on trajectory files recognises videos, and rejects an open hand waving with the
//! reason; the hand sheet shows what the hand features see; a missing ffprobe stops an
//! evaluation instead of reporting 0%.

use crate::common;

use std::process::Command;

use common::{egogestar_with_ffmpeg, mudra, shared};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn trained_on_trajectories_recognises_and_rejects_videos() {
    let Some(dir) = egogestar_with_ffmpeg() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("fingertip.json");
    let train = dir.join("trajectories/train");
    let o = mudra(&[
        "train",
        train.to_str().unwrap(),
        "--features",
        "fingertip",
        "--classifier",
        "dtw",
        "--tracker",
        "classical",
        "-o",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "train: {}", text(&o.stderr));

    let recognise = |video: &str| -> serde_json::Value {
        let v = dir.join("videos").join(video);
        let o = mudra(&["recognize", model.to_str().unwrap(), v.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "recognize {video}: {}", text(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let up = recognise("up/2.mp4");
    assert_eq!(up["label"], "up", "{up}");
    assert!(up["rejected_because"].is_null());
    assert!(up["hand"]["frames"].as_u64().unwrap() >= 6);

    // An open hand waving: nearest some class, but ambiguous and wide, so rejected with a reason.
    let wave = recognise("unclassified/5.mp4");
    assert!(wave["label"].is_null(), "{wave}");
    let why = wave["rejected_because"].as_str().unwrap();
    assert!(why.contains("ambiguous") && why.contains("open"), "{why}");
    assert!(wave["hand"]["median_tip_width"].as_f64().unwrap() >= 0.08);

    // The same in text.
    let v = dir.join("videos/unclassified/5.mp4");
    let o = mudra(&["recognize", model.to_str().unwrap(), v.to_str().unwrap()]);
    let out = text(&o.stdout);
    assert!(out.starts_with("unknown gesture (nearest: "), "{out}");
    assert!(out.contains("hand: "), "{out}");

    // A black video and a one-frame video: a clear error naming the file, no panic.
    for (name, args) in [
        ("black.mp4", ["-f", "lavfi", "-i", "color=black:s=320x240:r=30", "-t", "1"]),
        ("one.mp4", ["-f", "lavfi", "-i", "testsrc=s=320x240:r=30", "-frames:v", "1"]),
    ] {
        let v = tmp.path().join(name);
        let made =
            Command::new("ffmpeg").args(["-loglevel", "error", "-y"]).args(args).arg(&v).status().unwrap();
        assert!(made.success());
        let o = mudra(&["recognize", model.to_str().unwrap(), v.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert!(!o.status.success() && err.contains(name) && !err.contains("panicked"), "{err}");
        assert!(err.contains("no moving hand") || err.contains("single frame"), "{err}");
    }
}

#[test]
fn hand_sheet_is_a_png_of_the_path_frames() {
    let Some(dir) = egogestar_with_ffmpeg() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let sheet = tmp.path().join("hand.png");
    let v = dir.join("videos/circlecc/2.mp4");
    let o = mudra(&[
        "track",
        v.to_str().unwrap(),
        "--tracker",
        "classical",
        "--hand-sheet",
        sheet.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "track: {}", text(&o.stderr));
    let img = image::open(&sheet).unwrap().to_luma8();
    // Windows of 48 pixels (0.4 of 120 rows) plus a 2-pixel gutter, 10 to a row.
    assert_eq!(img.width(), 10 * 50);
    assert_eq!(img.height() % 50, 0);
    // Some hand (bright) and some masked-out black in the first window.
    let first: Vec<u8> =
        (1..49).flat_map(|y| (1..49).map(move |x| (x, y))).map(|(x, y)| img.get_pixel(x, y)[0]).collect();
    assert!(first.contains(&0) && first.iter().any(|&p| p > 60));
}

#[test]
fn track_reads_its_settings_under_the_name_the_other_commands_give_them() {
    let Some(dir) = egogestar_with_ffmpeg() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tracker.json");
    std::fs::write(&cfg, r#"{"method": "classical", "work_width": 120}"#).unwrap();
    let v = dir.join("videos/circlecc/2.mp4");
    for flag in ["--config", "--tracker-config"] {
        let o = mudra(&["track", v.to_str().unwrap(), flag, cfg.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "track {flag}: {}", text(&o.stderr));
        let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(json["work_size"], serde_json::json!([120, 90]), "track {flag}");
    }
}

#[test]
fn a_missing_ffprobe_stops_the_evaluation() {
    let Some(dir) = shared("data/egogestar") else { return };
    let o = Command::new(env!("CARGO_BIN_EXE_mudra"))
        .args([
            "evaluate",
            "--train",
            dir.join("trajectories/train").to_str().unwrap(),
            "--test",
            dir.join("videos").to_str().unwrap(),
            "--features",
            "fingertip",
            "--classifier",
            "dtw",
        ])
        .env("MUDRA_FFPROBE", "/nonexistent/ffprobe")
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert!(!o.status.success(), "{}", text(&o.stdout));
    assert!(err.contains("was not found") && err.contains("install ffmpeg"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
