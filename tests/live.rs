//! The live engine on streams built here: held-out synthetic System A signs joined by still
//! pauses must come out one event each, in order, with their labels; still, flickering scenes
//! give nothing; the shared EgoGestAR videos joined by pauses come out as the offline recogniser
//! reads each clip; bad frames are refused with a message. Streams are scored by the shipped
//! scorer (`mudra::evaluate::spotting`), as `mudra evaluate` scores them.

use crate::common::{self, Need};
use crate::streams;

use mudra::evaluate::spans::Span;
use mudra::evaluate::spotting::{ScoreOptions, score};
use mudra::live::{Engine, LiveConfig, Segment, SpottedEvent, Spotter};
use mudra::model::Model;
use mudra::recognize::Recognizer;
use mudra::source::{self, Input, SourceOptions};
use mudra::{Error, RgbFrame};

use streams::{render_signs, summary, system_a};

fn spot(engine: &mut Engine, frames: impl FnOnce(&mut dyn FnMut(&RgbFrame, f64))) -> Vec<SpottedEvent> {
    let mut events = Vec::new();
    frames(&mut |f, t| events.extend(engine.push(f, t).unwrap()));
    events.extend(engine.finish().unwrap());
    events
}

/// The frame IoU of an event and a truth segment, as the scorer counts frames.
fn iou(e: &SpottedEvent, t: &Segment, fps: f64) -> f64 {
    Span::from_times(e.start, e.end, fps).iou(&Span::from_times(t.start, t.end, fps))
}

#[test]
fn held_out_signs_come_out_one_event_each_in_order() {
    let (model, held) = system_a();
    for fps in [15.0, 30.0] {
        let mut engine = Engine::new(model.clone()).unwrap();
        let mut truth = None;
        let events = spot(&mut engine, |each| truth = Some(render_signs(held, (320, 240), fps, 1.0, each)));
        let truth = truth.unwrap();
        let r = streams::score(&events, &truth);
        eprintln!("{fps} fps: {}", summary(&r));
        let truth = truth.segments;
        // One event per sign, none in the pauses, in the stream's order.
        assert_eq!(events.len(), truth.len(), "{events:#?}");
        for (e, t) in events.iter().zip(&truth) {
            assert!(iou(e, t, fps) >= 0.5, "{e:?} against {t:?}");
            if let Some(l) = &e.label {
                assert_eq!(Some(l), t.label.as_ref(), "{e:?}");
                assert_eq!(e.scores.len(), 5);
                assert_eq!(&e.scores[0].0, l, "scores best first");
            } else {
                assert!(e.reason.as_deref().is_some_and(|r| r.starts_with("unknown gesture")), "{e:?}");
            }
            assert!(e.latency_ms.is_finite() && e.latency_ms >= 0.0);
        }
        // Of the 15 held-out signs, at most two refused as unknown, none wrong, none in a pause.
        assert!(r.matched >= 13 && r.wrong.is_empty() && r.false_alarms == 0, "{}", summary(&r));
        assert_eq!(r.matched + r.unknown_events, r.truth_gestures, "{}", summary(&r));
        assert!(r.mean_jaccard >= 0.8, "{}", summary(&r));
        let stats = engine.stats();
        assert_eq!(stats.recognised as usize, events.len());
        assert_eq!(stats.frames as usize, engine.watch().frames() as usize);
    }
}

#[test]
fn still_and_flickering_scenes_and_a_flash_give_no_event() {
    let (model, held) = system_a();
    // The rest pose of a held-out sign: its first frame.
    let mut rest = None;
    render_signs(&held[..1], (320, 240), 15.0, 0.0, |f, _| {
        rest.get_or_insert_with(|| f.clone());
    });
    let rest = rest.unwrap();
    let mut engine = Engine::new(model.clone()).unwrap();
    let events = spot(&mut engine, |each| {
        for i in 0..300 {
            // A light flickering by up to 8% and a camera flash in one frame.
            let gain = if i == 150 { 1.8 } else { 1.0 + 0.08 * (i as f64 * 0.7).sin() };
            let mut f = rest.clone();
            f.data.iter_mut().for_each(|v| *v = (*v as f64 * gain).min(255.0) as u8);
            each(&f, i as f64 / 15.0);
        }
    });
    assert!(events.is_empty(), "{events:#?}");
}

#[test]
fn bad_frames_and_series_models_are_refused() {
    let (model, _) = system_a();
    let mut engine = Engine::new(model.clone()).unwrap();
    engine.push(&RgbFrame::new(64, 48), 0.0).unwrap();
    let e = engine.push(&RgbFrame::new(32, 24), 0.1).unwrap_err().to_string();
    assert!(e.contains("32x24") && e.contains("64x48"), "{e}");
    let e = engine.push(&RgbFrame::new(64, 48), 0.0).unwrap_err().to_string();
    assert!(e.contains("increase"), "{e}");
    let e = engine.push(&RgbFrame::new(64, 48), f64::NAN).unwrap_err().to_string();
    assert!(e.contains("NaN") || e.contains("increase"), "{e}");
    let broken = RgbFrame { width: 64, height: 48, data: vec![0; 10] };
    assert!(matches!(engine.push(&broken, 0.2), Err(Error::Data(_))));
    let bad = LiveConfig { min_s: 20.0, ..LiveConfig::default() };
    assert!(Engine::with_config(model.clone(), bad).is_err());

    let mut series = model.clone();
    series.pipeline = mudra::presets::pipeline("raw", false).unwrap();
    let e = Engine::new(series).err().expect("a series model reads no frames").to_string();
    assert!(e.contains("series"), "{e}");
}

/// A fingertip model (1-NN DTW on the normalised path, with the hand rule) trained on the first
/// `per_class` trajectory files of every class.
fn fingertip_model(train: &std::path::Path, per_class: usize) -> Model {
    use mudra::classify::Labelled;
    use mudra::dataset::timeseries::read_text_series;
    let pipe = mudra::presets::pipeline("fingertip", true).unwrap();
    let mudra::pipeline::PipelineConfig::Fingertip { features, .. } = &pipe else { unreachable!() };
    let mut classes: Vec<String> = std::fs::read_dir(train)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    classes.sort();
    let (mut seqs, mut labels) = (Vec::new(), Vec::new());
    for (c, class) in classes.iter().enumerate() {
        let mut files: Vec<_> =
            std::fs::read_dir(train.join(class)).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort_by_key(|p| p.file_stem().and_then(|s| s.to_str()?.parse::<u32>().ok()));
        for f in files.iter().take(per_class) {
            seqs.push(features.apply(&read_text_series(f).unwrap()).unwrap());
            labels.push(c);
        }
    }
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let spec = mudra::presets::classifier("dtw").unwrap();
    let on = mudra::model::TrainedOn { dataset: "egogestar subset".into(), samples: seqs.len() };
    Model::fit(pipe, &spec, Some(3.0), &data, on).unwrap()
}

#[test]
fn egogestar_videos_joined_by_pauses_give_one_event_a_clip() {
    let Some(dir) = common::egogestar_with_ffmpeg() else { return };
    let model = fingertip_model(&dir.join("trajectories/train"), 200);
    let clips = ["up/2", "circlecc/3", "left/5", "unclassified/5", "star/4", "tick/6", "right/7", "square/8"];
    let mut recognizer = Recognizer::new(model.clone()).unwrap();
    let mut engine = Engine::new(model.clone()).unwrap();
    let (mut t, mut events, mut truth, mut offline) = (0.0, Vec::new(), Vec::new(), Vec::new());
    for (k, clip) in clips.iter().enumerate() {
        let path = dir.join("videos").join(format!("{clip}.mp4"));
        let alone = recognizer.recognize(&path.to_string_lossy()).unwrap_or_else(|e| panic!("{clip}: {e}"));
        offline.push(alone.label);
        let input = Input::File(path);
        let fps = source::probe(&input).unwrap().fps.unwrap_or(30.0);
        // Decoded at the tracker's working size, as the offline tracker decodes.
        let frames: Vec<RgbFrame> =
            source::decode_all(&input, &SourceOptions { size: Some((160, 120)), ..Default::default() })
                .unwrap();
        let start = t;
        for f in &frames {
            events.extend(engine.push(f, t).unwrap());
            t += 1.0 / fps;
        }
        // The whole clip is the truth (an `unclassified` one a movement that is no gesture).
        let class = clip.split('/').next().unwrap();
        let label = (class != "unclassified").then(|| class.to_string());
        truth.push(Segment { start, end: t - 1.0 / fps, label, source: Some(clip.to_string()) });
        // A pause of 1-3 s: the last frame held.
        let pause = 1.0 + (k % 3) as f64;
        for _ in 0..(pause * 30.0) as usize {
            events.extend(engine.push(frames.last().unwrap(), t).unwrap());
            t += 1.0 / 30.0;
        }
    }
    events.extend(engine.finish().unwrap());
    let live: Vec<Option<String>> = events.iter().map(|e| e.label.clone()).collect();
    eprintln!(
        "{} clips, {} events {:?}",
        clips.len(),
        events.len(),
        events.iter().map(|e| (e.start, e.end, e.label.clone(), e.reason.clone())).collect::<Vec<_>>()
    );
    // One event per clip, inside it: the gesture is the part of the clip that moves (a clip
    // whose hand stops early ends early).
    assert_eq!(events.len(), clips.len(), "one event per clip: {events:#?}");
    for (e, s) in events.iter().zip(&truth) {
        assert!(
            e.start >= s.start - 0.15 && e.end <= s.end + 0.05 && e.end - e.start >= 0.5,
            "{e:?} in {s:?}"
        );
    }
    // Each movement read live as the offline recogniser reads its clip alone.
    assert_eq!(live, offline, "live (left) and offline (right), clip by clip: {clips:?}");
    assert!(events[3].label.is_none(), "the open hand waving is rejected: {:?}", events[3]);
    // Scored as `mudra evaluate` scores a joined stream; a clip holds still before and after
    // its gesture, so an event covers a part of its clip's frames.
    let opts = ScoreOptions { iou: 0.3, ..ScoreOptions::new(30.0, t) };
    let r = score(&events, &truth, &opts).unwrap();
    eprintln!("{}", summary(&r));
    assert!(r.matched >= 6 && r.false_alarms == 0, "{} of 7 gestures right: {}", r.matched, summary(&r));
}

/// With the learned tracker the engine follows a movement's frames as they arrive; its path must
/// be the one the clip tracker gives on the same frames (the movement and its pre-roll).
#[test]
fn the_learned_tracker_follows_each_movement_as_the_clip_tracker_would() {
    let Some(dir) = common::egogestar_with_ffmpeg() else { return };
    let mut model = fingertip_model(&dir.join("trajectories/train"), 200);
    let mudra::pipeline::PipelineConfig::Fingertip { tracker, .. } = &mut model.pipeline else {
        unreachable!()
    };
    tracker.method = mudra::track::TrackMethod::Learned;
    let tracker = tracker.clone();
    let models = mudra::track::learned::Models::locate(tracker.hand_models());
    let Some(_) = common::require::found(Need::Models, models) else { return };
    let mut engine = Engine::new(model.clone()).unwrap();
    let (mut t, mut pushed, mut events) = (0.0, Vec::new(), Vec::new());
    // Clips where the learned tracker finds the hand (on up/2 it finds none, and the clip tracker's
    // classical fallback takes over).
    let clips = ["circlecc/3", "left/5", "tick/6"];
    for clip in clips {
        let input = Input::File(dir.join("videos").join(format!("{clip}.mp4")));
        let fps = source::probe(&input).unwrap().fps.unwrap_or(30.0);
        let frames: Vec<RgbFrame> = source::decode_all(&input, &SourceOptions::default()).unwrap();
        assert_eq!((frames[0].width, frames[0].height), (640, 480), "the engine keeps 640x480 as it is");
        let held = frames[0].clone();
        for f in std::iter::repeat_n(&held, 30).chain(&frames) {
            events.extend(engine.push(f, t).unwrap());
            pushed.push((t, f.clone()));
            t += 1.0 / fps;
        }
    }
    events.extend(engine.finish().unwrap());
    assert_eq!(events.len(), clips.len(), "{events:#?}");
    assert_eq!(engine.stats().followed, clips.len() as u64, "every path followed as it came");
    let preroll = engine.config().preroll_s;
    for (e, clip) in events.iter().zip(clips) {
        let window: Vec<RgbFrame> = pushed
            .iter()
            .filter(|(ft, _)| *ft >= e.start - preroll && *ft <= e.end)
            .map(|(_, f)| f.clone())
            .collect();
        let span = (pushed.iter().find(|(ft, _)| *ft >= e.start - preroll).unwrap().0, e.end);
        let fps = (window.len() - 1) as f64 / (span.1 - span.0);
        let clip_track =
            mudra::pipeline::tracked::track_frames("w".into(), &window, fps, 0.0, &tracker).unwrap();
        let expected = mudra::live::event::SeenPath::of(&clip_track.track).unwrap();
        let got = e.path.as_ref().expect("a followed path");
        assert_eq!(got.points, expected.points, "{clip}");
        assert_eq!(e.label.as_deref(), clip.split('/').next(), "{clip}: {e:?}");
    }
}
