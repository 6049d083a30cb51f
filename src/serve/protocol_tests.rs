//! The protocol's types against themselves (every message round-trips) and against the page
//! scripts (every field a script reads or sends is one the types have, so a rename on either
//! side fails here).

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::*;
use crate::serve::assets;
use crate::serve::robot::RobotMotion;

fn motion(gesture: &str, note: Option<&str>) -> RobotMotion {
    let pose = vec![[0.0, 0.1, 0.2]; 16];
    RobotMotion {
        gesture: gesture.into(),
        dt: 0.05,
        frames: vec![pose.clone(), pose],
        note: note.map(Into::into),
    }
}

/// Every robot answer, each field set.
fn answers() -> Vec<RobotAnswer> {
    vec![
        RobotAnswer::Moves(Arc::new(motion("ABOVE", None))),
        RobotAnswer::Traces(Arc::new(motion("up", Some("traces the seen fingertip path")))),
        RobotAnswer::NotInLexicon { note: "HELLO is not a lexicon sign".into() },
        RobotAnswer::Still,
    ]
}

fn takes() -> BTreeMap<String, usize> {
    [("down".to_string(), 2), ("up".to_string(), 3)].into_iter().collect()
}

/// Messages to the page: every variant, each optional field both set and unset.
fn to_page() -> Vec<ToPage> {
    let frame = FrameReport {
        seq: 7,
        t: 0.233,
        phase: Phase::Moving,
        motion: 0.0125,
        away: 0.25,
        width: 320,
        height: 240,
        region: Some([0.1, 0.2, 0.5, 0.75]),
        tip: Some([0.3, 0.2]),
        tip_followed: true,
        ms: 4.5,
        dropped: 2,
        limited: 1,
        recording: false,
        robot_pose: Some(RobotPose { t: 0.2, seen: true, points: vec![[0.0, 0.1, 0.2]; 16], delay_ms: 21.5 }),
    };
    let event = EventReport {
        start: 1.5,
        end: 2.25,
        label: Some("up".into()),
        reason: None,
        scores: vec![("up".into(), Some(0.5)), ("down".into(), None)],
        lower_is_better: true,
        latency_ms: 31.0,
        path: Some(vec![[0.5, 0.75], [0.5, 0.5]]),
        body: Some(crate::live::SeenBody {
            fps: 15.0,
            frames: vec![crate::live::SeenBodyFrame {
                upper: vec![[0.5, 0.2]; 7],
                left: None,
                right: Some(vec![[0.4, 0.5]; 21]),
            }],
        }),
        robot: answers()[1].clone(),
        stats: LiveStats { frames: 90, recognised: 1, labelled: 1, too_short: 2, overlong: 0, followed: 1 },
    };
    let unknown = EventReport {
        label: None,
        reason: Some("beyond every class's threshold".into()),
        path: None,
        robot: RobotAnswer::Still,
        ..event.clone()
    };
    vec![
        ToPage::Hello(Hello {
            models: vec!["system-a".into(), "system-b".into()],
            model: "system-a".into(),
            classes: vec!["ABOVE".into(), "BELOW".into()],
            tracks_hand: false,
            rest_pose: vec![[0.0, 0.05, 0.5]; 16],
            copies: true,
            copying: true,
        }),
        ToPage::Frame(frame.clone()),
        ToPage::Frame(FrameReport {
            phase: Phase::Idle,
            region: None,
            tip: None,
            tip_followed: false,
            robot_pose: None,
            ..frame
        }),
        ToPage::Event(event),
        ToPage::Event(unknown),
        ToPage::Take(Takes {
            kind: TeachKind::Pointing,
            takes: takes(),
            tracker: Some(TrackMethod::Hybrid),
            last: Some(TakeKept { gesture: "up".into(), frames: 61 }),
        }),
        ToPage::Take(Takes { kind: TeachKind::Sign, takes: BTreeMap::new(), tracker: None, last: None }),
        ToPage::Trained(Trained { takes: takes(), rejects: false }),
        ToPage::Saved { name: "mine".into(), download: "/api/models/mine".into() },
        ToPage::error("there is no model called \"x\": choose one of the list"),
    ]
}

/// Commands from the page: every variant.
fn from_page() -> Vec<FromPage> {
    vec![
        FromPage::Model { name: "system-b".into() },
        FromPage::Teach { kind: TeachKind::Pointing },
        FromPage::TakeStart { gesture: "up".into() },
        FromPage::TakeEnd,
        FromPage::TakeDelete { gesture: "up".into(), index: 1 },
        FromPage::Train,
        FromPage::Save { name: "mine".into() },
        FromPage::Copy { on: false },
    ]
}

fn track() -> TrackView {
    TrackView {
        status: TrackStatus::Tracked,
        width: 640,
        height: 480,
        fps: 30.0,
        frames: vec![
            TrackedFrame {
                tip: Some([320.0, 100.0]),
                bbox: Some([300.0, 90.0, 360.0, 200.0]),
                in_path: true,
            },
            TrackedFrame { tip: None, bbox: None, in_path: false },
        ],
        path: vec![[320.0, 100.0], [321.5, 90.25]],
    }
}

fn recognised() -> Vec<Recognised> {
    let tracked = Recognised {
        label: Some("ARISE".into()),
        verdict: "ARISE".into(),
        ranked: vec![("ARISE".into(), Some(0.125)), ("ABOVE".into(), None)],
        lower_is_better: true,
        features: "orientation-histogram".into(),
        decode_ms: 120.0,
        feature_ms: 8.5,
        classify_ms: 0.25,
        track: Some(track()),
        track_error: None,
        overlay_gif: Some("R0lGODlh".into()),
        overlay_error: None,
        robot: answers()[0].clone(),
        rest_pose: vec![[0.0, 0.05, 0.5]; 16],
    };
    let failed = Recognised {
        label: None,
        verdict: "unknown gesture (nearest: ARISE)".into(),
        track: None,
        track_error: Some("no hand was found".into()),
        overlay_gif: None,
        overlay_error: Some("cannot draw".into()),
        robot: RobotAnswer::Still,
        ..tracked.clone()
    };
    vec![tracked, failed]
}

fn model_list() -> ModelList {
    let entry = ModelEntry { name: "system-a".into(), classes: vec!["ABOVE".into()] };
    ModelList { models: vec![entry], default: "system-a".into() }
}

fn values<T: Serialize>(items: &[T]) -> Vec<Value> {
    items.iter().map(|v| serde_json::to_value(v).unwrap()).collect()
}

/// Serialised and read back: equal.
fn round_trips<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(items: &[T]) {
    for item in items {
        let text = serde_json::to_string(item).unwrap();
        let back: T = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(&back, item, "{text}");
    }
}

/// The variant names serde knows for the enum `T` tagged by `tag`, from its own refusal of an
/// unknown one (so the list cannot fall behind the enum).
fn variants<T: DeserializeOwned + std::fmt::Debug>(tag: &str) -> BTreeSet<String> {
    let e = serde_json::from_str::<T>(&format!("{{\"{tag}\":\"?\"}}")).unwrap_err().to_string();
    let list = e.split_once("expected one of").unwrap_or_else(|| panic!("{e}")).1;
    list.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

fn tags(examples: &[Value], tag: &str) -> BTreeSet<String> {
    examples.iter().map(|v| v[tag].as_str().unwrap().to_string()).collect()
}

#[test]
fn every_message_round_trips_and_every_variant_has_an_example() {
    round_trips(&to_page());
    round_trips(&from_page());
    round_trips(&answers());
    round_trips(&recognised());
    round_trips(&[model_list()]);
    round_trips(&[HttpError { error: "no such model".into() }]);
    assert_eq!(tags(&values(&to_page()), "type"), variants::<ToPage>("type"));
    assert_eq!(tags(&values(&from_page()), "cmd"), variants::<FromPage>("cmd"));
    assert_eq!(tags(&values(&answers()), "kind"), variants::<RobotAnswer>("kind"));
    assert_eq!(COMMANDS.iter().map(|c| c.to_string()).collect::<BTreeSet<_>>(), variants::<FromPage>("cmd"));
}

#[test]
fn numbers_json_lacks_are_sent_as_null() {
    assert_eq!(finite(f64::INFINITY), None);
    assert_eq!(finite(f64::NAN), None);
    assert_eq!(finite(-2.5), Some(-2.5));
    let e = SpottedEvent {
        start: 0.0,
        end: 1.0,
        label: None,
        reason: None,
        scores: vec![("a".into(), 1.5), ("b".into(), f64::INFINITY)],
        latency_ms: 3.0,
        path: None,
        body: None,
    };
    let text = ToPage::Event(EventReport::new(&e, true, RobotAnswer::Still, LiveStats::default())).to_text();
    assert!(text.contains(r#""scores":[["a",1.5],["b",null]]"#), "{text}");
    assert!(text.starts_with(r#"{"type":"event","#), "{text}");
}

#[test]
fn a_bad_command_is_told_what_is_wrong() {
    let e = FromPage::parse("{not json").unwrap_err();
    assert!(e.contains("one JSON object"), "{e}");
    let e = FromPage::parse(r#"{"gesture":"up"}"#).unwrap_err();
    assert!(e.contains("\"cmd\"") && e.contains("take_start"), "{e}");
    let e = FromPage::parse(r#"{"cmd":"launch_missiles"}"#).unwrap_err();
    assert!(e.contains("launch_missiles") && e.contains("not a command") && e.contains("save"), "{e}");
    let e = FromPage::parse(r#"{"cmd":"take_delete","gesture":"up"}"#).unwrap_err();
    assert!(e.contains("take_delete command is malformed") && e.contains("index"), "{e}");
    let e = FromPage::parse(r#"{"cmd":"train","force":true}"#).unwrap_err();
    assert!(e.contains("train command is malformed") && e.contains("force"), "{e}");
    let e = FromPage::parse(r#"{"cmd":"teach","kind":"dance"}"#).unwrap_err();
    assert!(e.contains("dance"), "{e}");
    assert_eq!(FromPage::parse(r#"{"cmd":"take_end"}"#), Ok(FromPage::TakeEnd));
}

/// The page scripts, by file name.
fn scripts() -> Vec<(&'static str, &'static str)> {
    ["common.js", "live.js", "teach.js", "files.js"]
        .into_iter()
        .map(|f| (f, assets::get(f).unwrap_or_else(|| panic!("{f} is served")).1))
        .collect()
}

fn ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '$'
}

/// Every `var.a.b` in `js` as its offset and the names after `var` (`var` not itself a property:
/// nothing of a name or a dot just before it).
fn chains(js: &str, var: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    for (at, _) in js.match_indices(&format!("{var}.")) {
        if js[..at].chars().next_back().is_some_and(|c| ident(c) || c == '.') {
            continue;
        }
        let mut names = Vec::new();
        let mut rest = &js[at + var.len()..];
        while let Some(after) = rest.strip_prefix('.') {
            let end = after.find(|c: char| !ident(c)).unwrap_or(after.len());
            if end == 0 {
                break;
            }
            names.push(after[..end].to_string());
            rest = &after[end..];
        }
        out.push((at, names));
    }
    out
}

/// True when `names` can be read off `v`: each name a key of the object it is read from, until a
/// value that is no object (an array's `length`, a number's `toFixed` are JavaScript's own). A
/// name read off null is missing.
fn walks(v: &Value, names: &[String]) -> bool {
    match (names.split_first(), v) {
        (None, _) => true,
        (Some((k, rest)), Value::Object(o)) => o.get(k).is_some_and(|child| walks(child, rest)),
        (Some(_), Value::Null) => false,
        (Some(_), _) => true,
    }
}

/// Fields of the messages to the page that no page reads, each with why it is sent.
const UNREAD: [(&str, &str, &str); 6] = [
    ("hello", "tracks_hand", "for clients other than the pages"),
    ("frame", "t", "the stream time, for clients other than the pages and the logs"),
    ("frame", "away", "the second motion cue, for clients other than the pages"),
    ("frame", "width", "the frame size as the engine saw it (the server tests read it)"),
    ("frame", "height", "the frame size as the engine saw it"),
    ("event", "stats", "the engine's counts, for clients other than the pages"),
];

#[test]
fn the_page_scripts_read_only_fields_the_protocol_has() {
    let page = values(&to_page());
    let of_type = |t: &str| -> Vec<Value> { page.iter().filter(|v| v["type"] == t).cloned().collect() };
    let motions = values(&[motion("ABOVE", None), motion("up", Some("traces"))]);
    // Each variable name the scripts give a message, and what it holds.
    let typed: Vec<(&str, Vec<Value>)> = vec![
        ("frame", of_type("frame")),
        ("event", of_type("event")),
        ("answer", values(&answers())),
        ("motion", motions),
        ("body", values(&recognised())),
        ("track", values(&[track()])),
        ("list", values(&[model_list()])),
        ("entry", values(&model_list().models)),
        ("failure", values(&[HttpError { error: "refused".into() }])),
    ];
    let mut bad = Vec::new();
    // The fields of each message type some page reads.
    let mut read: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (file, js) in scripts() {
        // `msg` is a message to the page, of the type its `if (msg.type === "...")` branch names.
        let marker = "msg.type === \"";
        let branches: Vec<(usize, String)> = js
            .match_indices(marker)
            .map(|(at, _)| {
                let name = &js[at + marker.len()..];
                (at, name[..name.find('"').unwrap()].to_string())
            })
            .collect();
        for (at, names) in chains(js, "msg") {
            let branch = branches.iter().rev().find(|(b, _)| *b <= at).map(|(_, t)| t.clone());
            let examples = match &branch {
                Some(t) => of_type(t),
                None => page.clone(),
            };
            if examples.is_empty() {
                bad.push(format!("{file}: msg.type === {branch:?}: no such message type"));
            } else if !examples.iter().any(|v| walks(v, &names)) {
                bad.push(format!("{file}: msg.{} (in the {branch:?} branch)", names.join(".")));
            }
            if let (Some(t), Some(first)) = (branch, names.first()) {
                read.entry(t).or_default().insert(first.clone());
            }
        }
        for (var, examples) in &typed {
            for (_, names) in chains(js, var) {
                if !examples.iter().any(|v| walks(v, &names)) {
                    bad.push(format!("{file}: {var}.{}", names.join(".")));
                }
                if let ("frame" | "event", Some(first)) = (*var, names.first()) {
                    read.entry(var.to_string()).or_default().insert(first.clone());
                }
            }
        }
    }
    assert!(bad.is_empty(), "the scripts read fields the protocol lacks:\n{}", bad.join("\n"));
    for (var, _) in &typed {
        let uses: usize = scripts().iter().map(|(_, js)| chains(js, var).len()).sum();
        assert!(uses > 0, "no script reads `{var}.`: the convention this test relies on changed");
    }
    // Every message type is handled by a page, and each field it has is read or said to be unread.
    for v in &page {
        let t = v["type"].as_str().unwrap();
        let fields = read.get(t).unwrap_or_else(|| panic!("no page handles {t:?} messages"));
        for k in v.as_object().unwrap().keys() {
            let unread = UNREAD.iter().any(|(ut, uk, _)| *ut == t && uk == k);
            assert!(fields.contains(k) || unread || k == "type", "no page reads {t}.{k}");
            assert!(!(fields.contains(k) && unread), "{t}.{k} is read: take it off UNREAD");
        }
    }
}

/// The command object literals of `js` (`{ cmd: "...", ... }`) as their keys, the `cmd` first.
fn commands(js: &str) -> Vec<(String, BTreeSet<String>)> {
    let mut out = Vec::new();
    for (at, _) in js.match_indices("cmd: ") {
        let open = js[..at].rfind('{').unwrap();
        let close = at + js[at..].find('}').unwrap();
        let mut cmd = String::new();
        let mut keys = BTreeSet::new();
        for part in js[open + 1..close].split(',') {
            let (key, value) = part.split_once(':').unwrap_or((part, ""));
            let key = key.trim().to_string();
            if key == "cmd" {
                cmd = value.trim().trim_matches(|c| c == '"' || c == '\'').to_string();
            }
            keys.insert(key);
        }
        out.push((cmd, keys));
    }
    out
}

#[test]
fn the_page_scripts_send_only_commands_the_protocol_has() {
    let known: BTreeMap<String, BTreeSet<String>> = values(&from_page())
        .into_iter()
        .map(|v| (v["cmd"].as_str().unwrap().to_string(), v.as_object().unwrap().keys().cloned().collect()))
        .collect();
    let mut sent = BTreeSet::new();
    for (file, js) in scripts() {
        for (cmd, keys) in commands(js) {
            let want = known.get(&cmd).unwrap_or_else(|| panic!("{file} sends {cmd:?}, no command"));
            assert_eq!(&keys, want, "{file}: the fields of the {cmd} command");
            sent.insert(cmd);
        }
    }
    let all: BTreeSet<String> = known.keys().cloned().collect();
    assert_eq!(sent, all, "every command is sent by a page");
}
