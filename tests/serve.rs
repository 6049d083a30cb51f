//! `mudra serve` without a browser: bad input from one client gets that client an error, and the
//! server keeps answering the others.

use crate::serve_common;

use std::path::PathBuf;
use std::time::Duration;

use serve_common::{Server, connect, connect_ok, demo_model_args, http, jpeg, next_of, start};
use tungstenite::Message;

const T: Duration = Duration::from_secs(20);

fn server() -> (tempfile::TempDir, Server) {
    let dir = tempfile::tempdir().expect("tempdir");
    let args = demo_model_args();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let s = start(dir.path(), &args);
    (dir, s)
}

/// A frame gets a frame report back.
fn answers(ws: &mut serve_common::Ws) -> bool {
    ws.send(Message::binary(jpeg(320, 240, 60, 10))).is_ok() && next_of(ws, "frame", T).is_some()
}

#[test]
fn a_frame_is_answered_with_the_engines_state() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    let hello = next_of(&mut ws, "hello", T).expect("hello");
    assert_eq!(hello["model"], "system-a");
    assert_eq!(hello["classes"].as_array().map(Vec::len), Some(5));
    ws.send(Message::binary(jpeg(320, 240, 60, 10))).unwrap();
    let f = next_of(&mut ws, "frame", T).expect("a frame report");
    assert_eq!(f["seq"], 0);
    assert_eq!(f["width"], 320);
    assert_eq!(f["phase"], "idle");
    // The first frame is the still scene: nothing differs from it.
    assert!(f["region"].is_null() && f["tip"].is_null(), "{f}");
    // The square moved: what differs (its old and new place) is boxed, within the frame; a
    // whole-frame model has no fingertip.
    ws.send(Message::binary(jpeg(320, 240, 60, 200))).unwrap();
    let f = next_of(&mut ws, "frame", T).expect("a frame report");
    let r: Vec<f64> = f["region"].as_array().expect("a box").iter().filter_map(|v| v.as_f64()).collect();
    assert!(r.len() == 4 && r[0] < r[2] && r[1] < r[3] && r.iter().all(|v| (0.0..=1.0).contains(v)), "{f}");
    assert!(r[0] < 0.1 && r[2] > 0.7 && r[1] > 0.25 && r[3] < 0.55, "both places of the square: {r:?}");
    assert!(f["tip"].is_null(), "{f}");
}

#[test]
fn a_non_jpeg_frame_gets_an_error_and_the_tab_goes_on() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    ws.send(Message::binary(b"GIF89a not a jpeg".to_vec())).unwrap();
    let e = next_of(&mut ws, "error", T).expect("an error");
    assert!(e["message"].as_str().unwrap().contains("JPEG"), "{e}");
    // A JPEG header with garbage after it.
    let mut broken = jpeg(64, 48, 30, 0);
    broken.truncate(40);
    ws.send(Message::binary(broken)).unwrap();
    let e = next_of(&mut ws, "error", T).expect("an error for a broken JPEG");
    assert!(e["message"].as_str().unwrap().contains("decode"), "{e}");
    assert!(answers(&mut ws), "the same tab still works");
}

#[test]
fn a_50_mb_message_is_refused_and_others_are_served() {
    let (_d, s) = server();
    let mut other = connect_ok(&s);
    let mut ws = connect_ok(&s);
    next_of(&mut ws, "hello", T).unwrap();
    let _ = ws.send(Message::binary(vec![0xFFu8; 50 << 20]));
    // The server refuses it without buffering it: an error, then the connection closes.
    let mut saw_error = false;
    loop {
        match ws.read() {
            Ok(Message::Text(t)) if t.contains("\"error\"") => saw_error = true,
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    assert!(saw_error, "the tab is told why");
    assert!(answers(&mut other), "another tab is still served");
}

#[test]
fn a_wrong_or_missing_origin_is_refused() {
    let (_d, s) = server();
    assert_eq!(connect(&s, Some("http://evil.example"), "").err(), Some(403));
    assert_eq!(connect(&s, None, "").err(), Some(403));
    let own = format!("http://{}", s.host);
    assert!(connect(&s, Some(&own), "").is_ok());
    let (status, _) = http(&s, "POST", "/api/recognize", &[("Origin", "http://evil.example")], b"x");
    assert_eq!(status, 403);
}

#[test]
fn a_model_name_with_dotdot_is_refused() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    next_of(&mut ws, "hello", T).unwrap();
    ws.send(Message::text(r#"{"cmd":"save","name":"../escaped"}"#)).unwrap();
    let e = next_of(&mut ws, "error", T).expect("an error");
    assert!(e["message"].as_str().unwrap().contains("not allowed"), "{e}");
    ws.send(Message::text(r#"{"cmd":"model","name":"../../etc/passwd"}"#)).unwrap();
    assert!(next_of(&mut ws, "error", T).is_some());
    let (status, body) = http(&s, "GET", "/api/models/..%2F..%2Fetc%2Fpasswd", &[], b"");
    assert!(status == 400 || status == 404, "{status} {body}");
    let (status, body) = http(&s, "GET", "/api/models/system-a.json", &[], b"");
    assert_eq!(status, 200);
    assert!(body.contains("mudra-model"));
    assert!(!s.models_dir.parent().unwrap().join("escaped.json").exists());
    assert!(answers(&mut ws));
}

#[test]
fn a_malformed_command_gets_an_error_for_that_tab() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    // Each refusal says what is wrong: not JSON, an unknown command (naming the known ones), a
    // known one with a field missing or too many.
    let said = |ws: &mut serve_common::Ws, text: &str| -> String {
        ws.send(Message::text(text)).unwrap();
        let e = next_of(ws, "error", T).unwrap_or_else(|| panic!("no error for {text}"));
        e["message"].as_str().expect("a message").to_string()
    };
    let e = said(&mut ws, "{not json");
    assert!(e.contains("one JSON object"), "{e}");
    let e = said(&mut ws, r#"{"cmd":"launch_missiles"}"#);
    assert!(e.contains("launch_missiles") && e.contains("take_start"), "{e}");
    let e = said(&mut ws, r#"{"cmd":"take_delete","gesture":"up"}"#);
    assert!(e.contains("take_delete command is malformed") && e.contains("index"), "{e}");
    let e = said(&mut ws, r#"{"cmd":"train","now":true}"#);
    assert!(e.contains("train command is malformed") && e.contains("now"), "{e}");
    assert!(answers(&mut ws));
}

#[test]
fn an_upload_that_is_not_a_video_gets_a_clear_error() {
    const NOT_A_VIDEO: &[u8] = b"this is not a video at all";
    // This test's uploads in any server's upload folder. Other tests of this binary run servers
    // and upload at the same time, and a killed earlier run may have left a folder: only files
    // holding these bytes that were not there before count.
    let ours = || -> Vec<PathBuf> {
        std::fs::read_dir(std::env::temp_dir())
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("mudra-serve-")))
            .flat_map(|d| std::fs::read_dir(d).into_iter().flatten().filter_map(|e| e.ok().map(|e| e.path())))
            .filter(|p| p.to_string_lossy().contains("upload-"))
            .filter(|p| std::fs::read(p).is_ok_and(|b| b == NOT_A_VIDEO))
            .collect()
    };
    let before = ours();
    let (_d, s) = server();
    let own = format!("http://{}", s.host);
    let (status, body) = http(&s, "POST", "/api/recognize", &[("Origin", &own)], NOT_A_VIDEO);
    assert_eq!(status, 422, "{body}");
    assert!(body.contains("not a video"), "{body}");
    let (status, body) = http(&s, "POST", "/api/recognize", &[("Origin", &own)], b"");
    assert_eq!(status, 400, "{body}");
    let left: Vec<PathBuf> = ours().into_iter().filter(|p| !before.contains(p)).collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_tab_closed_mid_gesture_leaves_the_others_served() {
    let (_d, s) = server();
    let mut other = connect_ok(&s);
    next_of(&mut other, "hello", T).unwrap();
    let mut ws = connect_ok(&s);
    next_of(&mut ws, "hello", T).unwrap();
    // Rest, then a moving square: a movement under way.
    for i in 0..40 {
        let x = if i < 15 { 10 } else { 10 + (i - 15) * 8 };
        ws.send(Message::binary(jpeg(320, 240, 60, x))).unwrap();
        std::thread::sleep(Duration::from_millis(33));
    }
    // Gone without a close frame.
    drop(ws);
    assert!(answers(&mut other));
    assert!(answers(&mut other));
    // And a new tab is served too.
    let mut again = connect_ok(&s);
    assert!(answers(&mut again));
}

#[test]
fn frames_sent_faster_than_the_engine_are_dropped_and_counted() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    next_of(&mut ws, "hello", T).unwrap();
    let big = jpeg(1280, 960, 90, 100);
    for _ in 0..50 {
        ws.send(Message::binary(big.clone())).unwrap();
    }
    let mut last = None;
    let mut reports = 0;
    while let Some(f) = next_of(&mut ws, "frame", Duration::from_secs(3)) {
        reports += 1;
        last = Some(f);
    }
    let last = last.expect("frame reports");
    let dropped = last["dropped"].as_u64().unwrap() + last["limited"].as_u64().unwrap();
    assert!(reports < 50, "all 50 frames were processed");
    assert_eq!(reports as u64 + dropped, 50, "every frame is either answered or counted: {last}");
}

#[test]
fn a_pointing_take_without_a_followed_hand_is_refused_for_that_tab() {
    let (_d, s) = server();
    let mut ws = connect_ok(&s);
    next_of(&mut ws, "hello", T).unwrap();
    ws.send(Message::text(r#"{"cmd":"teach","kind":"dance"}"#)).unwrap();
    assert!(next_of(&mut ws, "error", T).is_some());
    ws.send(Message::text(r#"{"cmd":"teach","kind":"pointing"}"#)).unwrap();
    let v = next_of(&mut ws, "take", T).expect("the choice acknowledged");
    assert_eq!(v["kind"], "pointing");
    // A still gray picture: no hand to follow.
    ws.send(Message::text(r#"{"cmd":"take_start","gesture":"up"}"#)).unwrap();
    for _ in 0..12 {
        ws.send(Message::binary(jpeg(320, 240, 60, 10))).unwrap();
        next_of(&mut ws, "frame", T).expect("a frame report");
    }
    ws.send(Message::text(r#"{"cmd":"take_end"}"#)).unwrap();
    let e = next_of(&mut ws, "error", T).expect("an error");
    assert!(e["message"].as_str().unwrap().contains("the hand was not followed in this take"), "{e}");
    // Nothing was kept, so the choice may change again; the tab goes on.
    ws.send(Message::text(r#"{"cmd":"teach","kind":"sign"}"#)).unwrap();
    assert_eq!(next_of(&mut ws, "take", T).expect("acknowledged")["takes"], serde_json::json!({}));
    assert!(answers(&mut ws));
}
