//! The holistic tracker against MediaPipe's own Holistic (0.10.14, Python, `static_image_mode`,
//! `model_complexity` 1) on the ArSL frames `scripts/fetch_models.py` records in the model cache
//! (`reference/holistic.json`): the pose and both hands where MediaPipe puts them, a hand
//! MediaPipe does not find not found; and on a whole clip, the body in every frame and the
//! signer's dominant hand followed.
//!
//! Skips without the cache or the shared data, or fails under CI: see [`common::require`].

use crate::common::{self, Need};

use std::path::{Path, PathBuf};

use mudra::frame::RgbFrame;
use mudra::pipeline::tracked::track_input;
use mudra::source::Input;
use mudra::track::body::{BodyFrame, Side};
use mudra::track::holistic::{HolisticModels, HolisticOptions, HolisticTracker};
use mudra::track::learned::models_dir;
use mudra::track::{ModelSize, TrackMethod, TrackStatus, TrackerConfig};
use serde_json::Value;

/// Pose landmarks compared: the nose, the shoulders, elbows, wrists, the hands' pose points and
/// the hips.
const POSE_CHECKED: [usize; 15] = [0, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24];

/// The model cache with the holistic models and reference, or `None` (a skip, or a failure under
/// CI).
fn cache() -> Option<(PathBuf, HolisticModels)> {
    let Some(dir) = models_dir() else {
        common::require::missing(Need::Models, "no model cache folder: neither MUDRA_MODELS nor HOME is set");
        return None;
    };
    match HolisticModels::in_dir(&dir, ModelSize::Full) {
        Ok(models) if dir.join("reference/holistic.json").is_file() => Some((dir, models)),
        _ => {
            common::require::missing(
                Need::Models,
                format_args!(
                    "the model cache {} has no holistic models or reference (fetch_models.py records it \
                     where the ArSL clips are)",
                    dir.display()
                ),
            );
            None
        }
    }
}

/// The holistic models with the lite hand model, and the frames of the shared ArSL clip `clip`
/// (below `data/arsl`), or `None` (a skip, or a failure under CI).
fn lite_models_and_frames(clip: &str) -> Option<(HolisticModels, Vec<RgbFrame>)> {
    let (dir, _) = cache()?;
    let clip = common::shared(&format!("data/arsl/{clip}"))?;
    if !common::have_ffmpeg() {
        return None;
    }
    let input = Input::parse(clip.to_str().expect("path"));
    let frames = mudra::source::decode_all(&input, &Default::default()).expect("decodes");
    Some((HolisticModels::in_dir(&dir, ModelSize::Lite).expect("models"), frames))
}

fn load_png(path: &Path) -> RgbFrame {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    RgbFrame { width: img.width() as usize, height: img.height() as usize, data: img.into_raw() }
}

fn points(v: &Value) -> Option<Vec<[f32; 2]>> {
    v.as_array().map(|a| {
        a.iter().map(|p| [p[0].as_f64().expect("x") as f32, p[1].as_f64().expect("y") as f32]).collect()
    })
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Median and largest distance between two point lists.
fn errors(a: &[[f32; 2]], b: &[[f32; 2]]) -> (f32, f32) {
    let mut d: Vec<f32> = a.iter().zip(b).map(|(&p, &q)| dist(p, q)).collect();
    d.sort_by(f32::total_cmp);
    (d[d.len() / 2], d[d.len() - 1])
}

#[test]
fn pose_and_hands_land_where_mediapipe_holistic_puts_them() {
    let Some((dir, models)) = cache() else { return };
    let refs = dir.join("reference");
    let reference: Value =
        serde_json::from_str(&std::fs::read_to_string(refs.join("holistic.json")).expect("holistic.json"))
            .expect("json");
    let frames = reference["frames"].as_array().expect("frames");
    assert!(frames.len() >= 10, "the reference has {} frames", frames.len());
    let mut tracker = HolisticTracker::new(&models, HolisticOptions::default()).expect("the models load");
    let (mut hands_compared, mut missing_agreed) = (0, 0);
    for entry in frames {
        let file = entry["file"].as_str().expect("file");
        let frame = load_png(&refs.join(file));
        let found = tracker.detect(&frame).expect("tracks");
        let body: &BodyFrame = &found.body;
        let want = points(&entry["pose"]).expect("MediaPipe found the body in every reference frame");
        assert!(body.has_pose(), "{file}: no body found");
        let visibility: Vec<f64> =
            entry["visibility"].as_array().expect("visibility").iter().map(|v| v.as_f64().unwrap()).collect();
        // At 960x540 (the ArSL clips' size; in proportion elsewhere): each visible landmark
        // within 10 px and their median within 3 px. TFLite's XNNPACK kernels sum in another
        // order (the pose model's outputs agree to under half a pixel of its crop), and a
        // wrist's or finger point's heatmap can tip the refinement by a cell.
        let scale = frame.width as f32 / 960.0;
        let mut visible = Vec::new();
        for &k in &POSE_CHECKED {
            let d = dist(body.pose[k], want[k]);
            eprintln!("{file} pose {k}: {d:.1} px (visibility {:.2})", visibility[k]);
            if visibility[k] >= 0.5 {
                assert!(d <= 10.0 * scale, "{file}: pose landmark {k} is {d:.1} px from MediaPipe's");
                visible.push(d);
            }
        }
        visible.sort_by(f32::total_cmp);
        let median = visible[visible.len() / 2];
        assert!(
            median <= 3.0 * scale,
            "{file}: the visible pose landmarks are {median:.1} px from MediaPipe's"
        );
        for (side, key) in [(Side::Left, "left_hand"), (Side::Right, "right_hand")] {
            let got = body.hand(side);
            match (points(&entry[key]), got) {
                (Some(want), Some(got)) => {
                    let (median, worst) = errors(&got.landmarks, &want);
                    eprintln!("{file} {key}: median {median:.1} px, worst {worst:.1} px");
                    // A fingertip moves most when the crop does.
                    assert!(
                        median <= 3.0 * scale && worst <= 20.0 * scale,
                        "{file} {key}: median {median:.1} px, worst {worst:.1} px from MediaPipe's"
                    );
                    hands_compared += 1;
                }
                (None, None) => missing_agreed += 1,
                (Some(_), None) => panic!("{file}: MediaPipe finds the {key}, mudra does not"),
                (None, Some(_)) => panic!("{file}: mudra finds a {key} MediaPipe does not"),
            }
        }
    }
    eprintln!("{hands_compared} hands compared, {missing_agreed} missing in both");
    assert!(hands_compared >= 10 && missing_agreed >= 3);
}

/// What each model costs a run (a measurement, printed; `--nocapture` shows it).
#[test]
fn each_model_run_is_timed() {
    let Some((_, models)) = cache() else { return };
    for (path, side) in [
        (&models.pose_detection, 224),
        (&models.pose_landmark, 256),
        (&models.hand_recrop, 256),
        (&models.hand_landmark, 224),
    ] {
        let mut engine = mudra::track::learned::Engine::load(path, &[1, 3, side, side]).expect("loads");
        let input = vec![0.5f32; 3 * side * side];
        engine.run(&input).expect("runs");
        let t = std::time::Instant::now();
        let n = 10;
        for _ in 0..n {
            engine.run(&input).expect("runs");
        }
        eprintln!("{}: {:.1} ms a run", path.display(), t.elapsed().as_secs_f64() * 1e3 / n as f64);
    }
}

/// A left-handed signer's clip: the body in every frame, the signer's left hand the dominant
/// one (the path follows it), and the hands' sides never swapped.
#[test]
fn a_left_handed_signers_clip_is_tracked_by_the_left_hand() {
    let Some(_) = cache() else { return };
    let Some(clip) = common::shared("data/arsl/G01_hi/user01_R01.mp4") else { return };
    if !common::have_ffmpeg() {
        return;
    }
    let input = Input::parse(clip.to_str().expect("path"));
    let mut tracked = None;
    // Twice: the first plans the models (the pool keeps them), the second is the tracking alone.
    for (run, hand) in
        [("planning", ModelSize::Full), ("full hands", ModelSize::Full), ("lite hands", ModelSize::Lite)]
    {
        let cfg =
            TrackerConfig { method: TrackMethod::Holistic, landmark_model: hand, ..TrackerConfig::default() };
        let clip = track_input(&input, &cfg).expect("tracks");
        eprintln!("{run}: {:.1} ms a frame of tracking", clip.track_ms / clip.track.frames.len() as f64);
        if run == "full hands" {
            tracked = Some(clip);
        }
    }
    let tracked = tracked.expect("tracked");
    let track = &tracked.track;
    assert_eq!(tracked.method, TrackMethod::Holistic);
    assert_eq!(track.body.len(), track.frames.len(), "one body frame a frame");
    assert!(track.body.iter().all(BodyFrame::has_pose), "the signer is in every frame");
    assert_eq!(track.status, TrackStatus::Tracked);
    // MediaPipe's Holistic (video mode) finds the left hand in 24 of the 52 frames (it rests
    // below the frame before and after the sign) and the right one in none.
    let count = |side: Side| track.body.iter().filter(|b| b.hand(side).is_some()).count();
    let (left, right) = (count(Side::Left), count(Side::Right));
    eprintln!("left hand in {left} frames, right hand in {right}");
    assert!(
        left >= 20 && right <= 2,
        "the left hand in {left} of {} frames, the right in {right}",
        track.body.len()
    );
    assert!(track.path_points.len() >= 20);
    // The path is the left hand's index fingertip, and the left hand stays near the left wrist.
    for (f, b) in track.frames.iter().zip(&track.body) {
        if let (Some(tip), Some(hand)) = (f.fingertip, &b.left) {
            assert_eq!([hand.landmarks[8][0] as f64, hand.landmarks[8][1] as f64], tip);
        }
        for (hand, wrist) in [(&b.left, 15), (&b.right, 16)] {
            if let Some(h) = hand {
                let d = dist(h.landmarks[0], b.pose[wrist]);
                assert!(d < 80.0, "a hand's wrist {d:.0} px from its side's pose wrist");
            }
        }
    }
}

#[test]
fn a_clip_tracked_with_its_poses_on_a_second_thread_is_the_clip_tracked_frame_by_frame() {
    let Some((models, frames)) = lite_models_and_frames("G05_university/user06_R01.mp4") else { return };
    let mut tracker = HolisticTracker::new(&models, HolisticOptions::default()).expect("plans");
    // At a pose stride of 1 the pipelined clip path runs exactly what `process` runs, frame by
    // frame: the same track, or the two stages' hand-over lost or reordered something.
    let cfg = TrackerConfig {
        method: TrackMethod::Holistic,
        landmark_model: ModelSize::Lite,
        holistic_pose_stride: 1,
        ..TrackerConfig::default()
    };
    let piped = mudra::track::holistic::track_frames(&mut tracker, &frames, 30.0, &cfg).expect("tracks");
    tracker.reset();
    let one_by_one: Vec<BodyFrame> =
        frames.iter().map(|f| tracker.process(f).expect("tracks a frame").body).collect();
    assert_eq!(piped.body.len(), frames.len());
    assert!(piped.body.iter().filter(|b| b.left.is_some() || b.right.is_some()).count() >= 10);
    for (i, (a, b)) in piped.body.iter().zip(&one_by_one).enumerate() {
        assert_eq!(a, b, "frame {i}");
    }
}

/// user07's `eat`: the hand rises to the mouth faster than the pose's wrist point follows it,
/// and for a few frames the pose's crop holds no hand. The palm detector, when asked for, finds
/// it there, on its own side; where the pose's crop finds a hand the fallback changes nothing.
#[test]
fn a_hand_the_pose_does_not_lead_to_is_found_by_the_palm_detector() {
    let Some((models, frames)) = lite_models_and_frames("G07_eat/user07_R01.mp4") else { return };
    let cfg = TrackerConfig { method: TrackMethod::Holistic, ..TrackerConfig::default() };
    let mut tracked = Vec::new();
    for palm_fallback in [false, true] {
        let opts = HolisticOptions { palm_fallback, ..HolisticOptions::default() };
        let mut tracker = HolisticTracker::new(&models, opts).expect("plans");
        let track = mudra::track::holistic::track_frames(&mut tracker, &frames, 15.0, &cfg).expect("tracks");
        let palm_runs = tracker.runs().palm_detector;
        assert_eq!(palm_runs > 0, palm_fallback, "the palm detector ran {palm_runs} times");
        tracked.push(track.body);
    }
    let (without, with) = (&tracked[0], &tracked[1]);
    let count = |body: &[BodyFrame]| body.iter().filter(|b| b.right.is_some()).count();
    eprintln!(
        "the right hand in {} frames without the palm detector, {} with it",
        count(without),
        count(with)
    );
    assert!(count(with) >= count(without) + 3, "{} against {}", count(with), count(without));
    for (i, (a, b)) in without.iter().zip(with).enumerate() {
        if a.right.is_some() {
            // The same up to the followed crop: a hand found earlier is followed from there.
            assert!(b.right.is_some(), "frame {i}: the fallback lost a hand the pose found");
        }
        if let Some(h) = &b.right {
            let d = dist(h.landmarks[0], b.pose[16]);
            assert!(d < dist(b.pose[11], b.pose[12]), "frame {i}: the right hand {d:.0} px from its wrist");
        }
        assert_eq!(a.left.is_some(), b.left.is_some(), "frame {i}: the resting left hand");
    }
}

/// The tracker's time a frame on a few ArSL clips for each pose stride and hand model size,
/// with the hands it found (a measurement: `cargo test --release --test integration
/// holistic_timing -- --ignored --nocapture`).
#[test]
#[ignore = "a measurement, run by hand"]
fn holistic_timing_on_arsl_clips() {
    let Some(_) = cache() else { return };
    let clips = [
        "G01_hi/user01_R01",
        "G04_arabic/user03_R01",
        "G05_university/user05_R01",
        "G07_eat/user06_R01",
        "G10_uae/user08_R01",
    ];
    let Some(dir) = common::shared("data/arsl") else { return };
    let inputs: Vec<Input> =
        clips.iter().map(|c| Input::parse(dir.join(format!("{c}.mp4")).to_str().expect("path"))).collect();
    // Plan the models once first.
    for hand in [ModelSize::Full, ModelSize::Lite] {
        let cfg =
            TrackerConfig { method: TrackMethod::Holistic, landmark_model: hand, ..TrackerConfig::default() };
        track_input(&inputs[0], &cfg).expect("tracks");
    }
    for (stride, hand, palm) in [
        (1, ModelSize::Full, false),
        (1, ModelSize::Lite, false),
        (2, ModelSize::Full, false),
        (2, ModelSize::Lite, false),
        (3, ModelSize::Full, false),
        (3, ModelSize::Lite, false),
        (3, ModelSize::Full, true),
        (3, ModelSize::Lite, true),
    ] {
        let cfg = TrackerConfig {
            method: TrackMethod::Holistic,
            landmark_model: hand,
            holistic_pose_stride: stride,
            holistic_palm_fallback: palm,
            ..TrackerConfig::default()
        };
        // Plan the palm detector before the timed runs too.
        if palm {
            track_input(&inputs[0], &cfg).expect("tracks");
        }
        let (mut ms, mut frames, mut hands) = (0.0, 0, Vec::new());
        for input in &inputs {
            let clip = track_input(input, &cfg).expect("tracks");
            ms += clip.track_ms;
            frames += clip.track.frames.len();
            let count = |side: Side| clip.track.body.iter().filter(|b| b.hand(side).is_some()).count();
            hands.push(format!("{}/{}", count(Side::Left), count(Side::Right)));
        }
        eprintln!(
            "pose stride {stride}, {hand:?} hands, palm fallback {palm}: {:.1} ms a frame; hands L/R {}",
            ms / frames as f64,
            hands.join(" ")
        );
    }
}
