//! A real sign with a hold in its middle, in a stream: user05's ArSL `university` (the hands
//! raised and still for 0.8 s) between 2 s of its first frame and 3 s of another recording's
//! first frame (the signer at rest, sitting a little differently). A sign model's live defaults
//! must give it one event over the clip; the tracked-hand settings cut it short, and without
//! the pose's rest check the event waits `hold_max_s`.
//!
//! Skips without the shared data, ffmpeg or the body models (see [`common::require`]).

use crate::common::{self, Need};

use mudra::RgbFrame;
use mudra::evaluate::spans::Span;
use mudra::frame::PixelFormat;
use mudra::live::{Engine, LiveConfig, SpottedEvent, Spotter};
use mudra::model::Model;
use mudra::source::{self, Input, SourceOptions};
use mudra::track::holistic::HolisticModels;

const FPS: f64 = 15.0;

fn frames_of(path: &std::path::Path) -> Vec<RgbFrame> {
    let opts = SourceOptions { size: None, format: PixelFormat::Rgb };
    let mut src = source::open(&Input::File(path.to_path_buf()), &opts).unwrap();
    let mut out = Vec::new();
    loop {
        let mut f = RgbFrame::new(0, 0);
        if !src.read_rgb(&mut f).unwrap() {
            return out;
        }
        out.push(f);
    }
}

/// Each event with the stream time at which the engine gave it.
fn spot(cfg: LiveConfig, model: &Model, stream: &[RgbFrame]) -> Vec<(f64, SpottedEvent)> {
    let mut engine = Engine::with_config(model.clone(), cfg).unwrap();
    let mut out = Vec::new();
    for (k, f) in stream.iter().enumerate() {
        let t = k as f64 / FPS;
        out.extend(engine.push(f, t).unwrap().into_iter().map(|e| (t, e)));
    }
    out.extend(engine.finish().unwrap().into_iter().map(|e| (f64::INFINITY, e)));
    out
}

#[test]
fn a_sign_held_in_its_middle_is_one_event_ended_by_the_hands_at_rest() {
    let Some(arsl) = common::shared("data/arsl") else { return };
    if !common::have_ffmpeg() {
        return;
    }
    if let Err(e) = HolisticModels::locate() {
        common::require::missing(Need::Models, e);
        return;
    }
    // A small sign model: two signers' two takes of two signs (any label will do: the cuts are
    // what is tested).
    let dir = tempfile::tempdir().unwrap();
    for class in ["G01_hi", "G05_university"] {
        std::fs::create_dir(dir.path().join(class)).unwrap();
        for take in ["user03_R01", "user07_R01"] {
            let clip = arsl.join(class).join(format!("{take}.mp4"));
            std::os::unix::fs::symlink(&clip, dir.path().join(class).join(format!("{take}.mp4"))).unwrap();
        }
    }
    let model_path = dir.path().join("signs.json");
    let trained = common::mudra(&[
        "train",
        dir.path().to_str().unwrap(),
        "--features",
        "sign",
        "--classifier",
        "dtw-path",
        "-o",
        model_path.to_str().unwrap(),
    ]);
    assert!(trained.status.success(), "{}", common::stderr(&trained));
    let model = Model::load(&model_path).unwrap();

    let sign = frames_of(&arsl.join("G05_university/user05_R01.mp4"));
    let next_rest = frames_of(&arsl.join("G01_hi/user05_R01.mp4")).swap_remove(0);
    let pause = (2.0 * FPS) as usize;
    let mut stream = vec![sign[0].clone(); pause];
    stream.extend(sign.iter().cloned());
    // Longer than hold_max_s, so that every way of ending the movement ends it in the stream.
    stream.extend(std::iter::repeat_n(next_rest, 3 * pause / 2));
    let truth = Span::from_times(pause as f64 / FPS, (pause + sign.len() - 1) as f64 / FPS, FPS);
    let over_the_sign = |e: &SpottedEvent| Span::from_times(e.start, e.end, FPS).iou(&truth) >= 0.5;

    let defaults = LiveConfig::for_pipeline(&model.pipeline);
    let events = spot(defaults.clone(), &model, &stream);
    assert_eq!(events.len(), 1, "{events:?}");
    let (given_at, event) = &events[0];
    assert!(over_the_sign(event), "{event:?} against {truth:?}");
    // Given once the pose saw the hands down, well before a hold of hold_max_s would end it.
    let wait = given_at - event.end;
    assert!(wait < defaults.hold_max_s - 0.5, "given {wait:.2} s after its end");

    // Without the pose the same cut waits for hold_max_s: the new rest is not the old.
    let no_pose = LiveConfig { body_rest_line: None, ..defaults.clone() };
    let events = spot(no_pose, &model, &stream);
    assert!(events.len() == 1 && over_the_sign(&events[0].1), "{events:?}");
    let wait = events[0].0 - events[0].1.end;
    assert!((defaults.hold_max_s - 0.1..defaults.hold_max_s + 0.5).contains(&wait), "{wait}: {events:?}");

    // The tracked-hand settings end the movement at the hold: no event covers the sign.
    let tracked = LiveConfig::for_pipeline(&mudra::presets::pipeline("fingertip", true).unwrap());
    let events = spot(tracked, &model, &stream);
    assert!(!events.iter().any(|(_, e)| over_the_sign(e)), "{events:?}");
}
