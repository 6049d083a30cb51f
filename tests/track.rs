//! Tracker tests: synthetic clips with a drawn pointing hand, the degenerate inputs, an overlay,
//! one real video, and (ignored) the EgoGestAR video evaluation.

use crate::common;

use std::path::{Path, PathBuf};

use common::have_ffmpeg;
use std::time::Instant;

use mudra::RgbFrame;
use mudra::classify::Labelled;
use mudra::classify::dtw::{Band, DtwConfig};
use mudra::dataset::timeseries::read_text_series;
use mudra::decision::{DecisionConfig, RejectionRule, decide};
use mudra::features::series::SeriesFeature;
use mudra::source::{self, Input, SourceOptions};
use mudra::track::{self, TrackStatus, TrackerConfig};

/// A cluttered background: blocks of saturated colours and stripes, including a pinkish one.
fn clutter(w: usize, h: usize, ox: i64, oy: i64) -> RgbFrame {
    let mut f = RgbFrame::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as i64 - ox, y as i64 - oy);
            let cell = (u.div_euclid(23) * 7 + v.div_euclid(17) * 13).rem_euclid(6) as usize;
            let base: [u8; 3] =
                [[40, 60, 150], [200, 200, 210], [30, 120, 40], [90, 60, 30], [230, 150, 200], [20, 20, 20]]
                    [cell];
            let stripe = if (u + 2 * v).rem_euclid(11) < 2 { 40 } else { 0 };
            let k = 3 * (y * w + x);
            for (d, b) in f.data[k..k + 3].iter_mut().zip(base) {
                *d = b.saturating_sub(stripe);
            }
        }
    }
    f
}

/// Draws a skin-coloured hand pointing up with its fingertip at `tip`: a finger (a capsule),
/// a palm and an arm down to the bottom edge.
fn draw_hand(f: &mut RgbFrame, tip: [f64; 2], fingers: usize) {
    let (w, h) = (f.width, f.height);
    let skin = [205u8, 150, 120];
    let finger_w = 0.022 * w as f64;
    let finger_len = 0.14 * h as f64;
    let palm = [tip[0], tip[1] + finger_len + 0.06 * h as f64];
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (x as f64, y as f64);
            let mut inside = false;
            // Fingers side by side (the first at the tip), each a vertical capsule.
            for k in 0..fingers {
                let fx = tip[0] + k as f64 * 3.0 * finger_w;
                let ty = tip[1] + k as f64 * 0.01 * h as f64;
                let dy = if py < ty + finger_w {
                    ty + finger_w - py
                } else if py > ty + finger_len {
                    py - ty - finger_len
                } else {
                    0.0
                };
                if (px - fx).hypot(dy) <= finger_w {
                    inside = true;
                }
            }
            // Palm: an ellipse; arm: a band from the palm to the bottom edge.
            let (ex, ey) =
                ((px - palm[0] - 0.02 * w as f64) / (0.07 * w as f64), (py - palm[1]) / (0.08 * h as f64));
            if ex * ex + ey * ey <= 1.0
                || (py >= palm[1] && (px - palm[0] - 0.03 * w as f64).abs() < 0.05 * w as f64)
            {
                inside = true;
            }
            if inside {
                f.data[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&skin);
            }
        }
    }
}

fn tip_at(t: f64, w: f64, h: f64) -> [f64; 2] {
    // A circle-ish path through the upper middle of the frame.
    let a = t * std::f64::consts::TAU;
    [0.5 * w + 0.2 * w * a.cos(), 0.35 * h + 0.15 * h * a.sin()]
}

fn synthetic(n: usize, w: usize, h: usize, shake: bool, fingers: usize) -> (Vec<RgbFrame>, Vec<[f64; 2]>) {
    let mut frames = Vec::new();
    let mut tips = Vec::new();
    for i in 0..n {
        let (ox, oy) = if shake { ((i % 5) as i64 - 2, (i % 3) as i64 - 1) } else { (0, 0) };
        let mut f = clutter(w, h, ox, oy);
        let tip = tip_at(i as f64 / n as f64, w as f64, h as f64);
        draw_hand(&mut f, tip, fingers);
        frames.push(f);
        tips.push(tip);
    }
    (frames, tips)
}

fn check_follows(shake: bool) {
    let (w, h) = (320, 240);
    let (frames, tips) = synthetic(40, w, h, shake, 1);
    let cfg = TrackerConfig::default();
    let t = track::track_frames(&frames, 30.0, &cfg).unwrap();
    assert_eq!(t.status, TrackStatus::Tracked);
    assert_eq!(t.frames.len(), 40);
    let mut errs = Vec::new();
    for (f, tip) in t.frames.iter().zip(&tips) {
        let p = f.fingertip.expect("hand found in every frame");
        // The drawn tip is the top of a capsule; the tracker averages its top rows.
        errs.push((p[0] - tip[0]).hypot(p[1] - tip[1]));
        assert!(f.confidence > 0.5 && f.candidates == 1, "{f:?}");
    }
    errs.sort_by(f64::total_cmp);
    let (median, worst) = (errs[errs.len() / 2], errs[errs.len() - 1]);
    // A working pixel is 2 original pixels here.
    assert!(median < 4.0 && worst < 8.0, "median {median} worst {worst}");
    assert!(t.path().len() >= 35);
    assert!(t.shape.is_pointing(0.5));
    assert!(t.path().as_slice().iter().all(|v| v.is_finite()));
}

#[test]
fn follows_a_drawn_finger_on_a_static_background() {
    check_follows(false);
}

#[test]
fn follows_a_drawn_finger_with_a_shaking_camera() {
    check_follows(true);
}

#[test]
fn several_fingers_are_not_pointing() {
    let (frames, _) = synthetic(30, 320, 240, false, 3);
    let t = track::track_frames(&frames, 30.0, &TrackerConfig::default()).unwrap();
    assert_eq!(t.status, TrackStatus::Tracked);
    assert!(t.shape.mean_candidates >= 1.5, "{:?}", t.shape);
    assert!(!t.shape.is_pointing(0.5));
}

#[test]
fn no_hand_black_and_one_frame() {
    let cfg = TrackerConfig::default();
    let still: Vec<RgbFrame> = (0..10).map(|_| clutter(160, 120, 0, 0)).collect();
    let t = track::track_frames(&still, 30.0, &cfg).unwrap();
    assert_eq!(t.status, TrackStatus::NoHand);
    assert!(t.path().is_empty() && t.frames.iter().all(|f| f.fingertip.is_none()));

    let black: Vec<RgbFrame> = (0..10).map(|_| RgbFrame::new(64, 48)).collect();
    let t = track::track_frames(&black, 25.0, &cfg).unwrap();
    assert_eq!(t.status, TrackStatus::NoHand);

    let (one, _) = synthetic(1, 160, 120, false, 1);
    let t = track::track_frames(&one, 30.0, &cfg).unwrap();
    assert_eq!(t.status, TrackStatus::SingleFrame);
    assert_eq!(t.frames.len(), 1);

    // Two frames, a tiny frame, a NaN frame rate: answers, not panics.
    let (two, _) = synthetic(2, 160, 120, false, 1);
    let t = track::track_frames(&two, f64::NAN, &cfg).unwrap();
    assert_ne!(t.status, TrackStatus::Tracked);
    let tiny: Vec<RgbFrame> = (0..3).map(|_| RgbFrame::new(1, 1)).collect();
    assert!(track::track_frames(&tiny, 30.0, &cfg).is_ok());

    assert!(track::track_frames(&[], 30.0, &cfg).is_err());
    let mixed = vec![RgbFrame::new(10, 10), RgbFrame::new(11, 10)];
    assert!(track::track_frames(&mixed, 30.0, &cfg).is_err());
    let bad = TrackerConfig { work_width: 0, ..cfg.clone() };
    assert!(bad.validate().is_err());
    let bad = TrackerConfig { max_step: f64::NAN, ..cfg };
    assert!(bad.validate().is_err());
}

#[test]
fn config_round_trips_and_rejects_unknown_fields() {
    let cfg = TrackerConfig::default();
    let back: TrackerConfig = serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back, cfg);
    let partial: TrackerConfig = serde_json::from_str(r#"{"work_width": 320}"#).unwrap();
    assert_eq!(partial.work_width, 320);
    assert!(serde_json::from_str::<TrackerConfig>(r#"{"work_widht": 320}"#).is_err());
}

#[test]
fn overlay_gif_is_written_and_decodes() {
    let (frames, _) = synthetic(12, 160, 120, false, 1);
    let t = track::track_frames(&frames, 30.0, &TrackerConfig::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("o.gif");
    let opts = track::overlay::OverlayOptions { width: 160, every: 2, captions: true };
    let n = track::overlay::write_overlay(&path, &frames, &t, 30.0, &opts).unwrap();
    assert_eq!(n, 6);
    let file = std::fs::File::open(&path).unwrap();
    let mut dec = gif::DecodeOptions::new();
    dec.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = dec.read_info(file).unwrap();
    assert_eq!((dec.width(), dec.height()), (160, 120));
    let mut count = 0;
    let mut red = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        // The first frame is whole; each later one only the rectangle that changed.
        assert!(f.left + f.width <= 160 && f.top + f.height <= 120, "{}x{}", f.width, f.height);
        if count == 0 {
            assert_eq!((f.width, f.height), (160, 120));
        }
        red += f.buffer.chunks_exact(4).filter(|p| p[..3] == [255, 0, 0]).count();
        count += 1;
    }
    assert_eq!(count, 6);
    assert!(red > 0, "the path is drawn");
}

#[test]
fn a_real_video_gives_a_plausible_path() {
    let Some(dir) = common::shared("data/egogestar") else { return };
    if !have_ffmpeg() {
        return;
    }
    let video = dir.join("videos/up/1.mp4");
    let info = source::probe(&Input::File(video.clone())).unwrap();
    let t = track::track_video(&Input::File(video), &TrackerConfig::default()).unwrap();
    assert_eq!(t.frames.len(), info.frame_count.unwrap());
    assert_eq!(t.status, TrackStatus::Tracked);
    let n = t.path().len();
    assert!(n >= 15 && n <= t.frames.len(), "path of {n} of {} frames", t.frames.len());
    for p in &t.path_points {
        assert!(p[0] >= -1.0 && p[0] <= 640.0 && p[1] >= -1.0 && p[1] <= 480.0, "{p:?}");
    }
}

const CLASSES: [&str; 10] =
    ["carret", "circlecc", "del", "down", "left", "right", "square", "star", "tick", "up"];

fn class_dirs(root: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn numbered(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort_by_key(|p| p.file_stem().and_then(|s| s.to_str()).and_then(|s| s.parse::<u32>().ok()));
    v
}

/// Decodes `input` at the tracker's working size; with `TRACK_CACHE=dir` the decoded frames are
/// kept there (raw RGB) so that repeated evaluations skip ffmpeg (the decode time is then the
/// cache read).
fn decode_cached(input: &Input, cfg: &TrackerConfig) -> ((usize, usize), f64, Vec<RgbFrame>) {
    let cache = std::env::var("TRACK_CACHE").ok().map(|d| {
        let name = input.path().to_string_lossy().replace('/', "_");
        Path::new(&d).join(format!("{name}.{}.rgb", cfg.work_width))
    });
    if let Some(bytes) = cache.as_ref().and_then(|c| std::fs::read(c).ok()) {
        let num = |i: usize| u32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap()) as usize;
        let (ow, oh, w, h, n, fps_milli) = (num(0), num(1), num(2), num(3), num(4), num(5));
        let frames = (0..n)
            .map(|i| RgbFrame {
                width: w,
                height: h,
                data: bytes[24 + i * 3 * w * h..24 + (i + 1) * 3 * w * h].to_vec(),
            })
            .collect();
        return ((ow, oh), fps_milli as f64 / 1000.0, frames);
    }
    let info = source::probe(input).unwrap();
    let work = cfg.work_size(info.width, info.height);
    let frames: Vec<RgbFrame> =
        source::decode_all(input, &SourceOptions { size: Some(work), ..Default::default() }).unwrap();
    let fps = info.fps.unwrap_or(30.0);
    if let Some(c) = cache {
        let mut bytes = Vec::new();
        for v in [info.width, info.height, work.0, work.1, frames.len(), (fps * 1000.0).round() as usize] {
            bytes.extend((v as u32).to_le_bytes());
        }
        for f in &frames {
            bytes.extend(&f.data);
        }
        std::fs::write(c, bytes).unwrap();
    }
    ((info.width, info.height), fps, frames)
}

/// The EgoGestAR evaluation: 1-NN DTW on the 2000 training trajectories, tested on the videos.
/// Run: `cargo test --release --test integration -- --ignored --nocapture track::egogestar`; a tracker config
/// as JSON in `TRACK_CFG`, the DTW band in `TRACK_BAND` (steps, default 4); `TRACK_DUMP=dir` writes
/// every track there as JSON.
#[test]
#[ignore]
fn egogestar_video_evaluation() {
    let Some(dir) = common::shared("data/egogestar") else { return };
    let cfg: TrackerConfig =
        std::env::var("TRACK_CFG").map(|s| serde_json::from_str(&s).unwrap()).unwrap_or_default();
    let band: usize = std::env::var("TRACK_BAND").ok().and_then(|s| s.parse().ok()).unwrap_or(4);
    let feature = SeriesFeature::Path { points: 32 };
    let troot = dir.join("trajectories/train");
    let classes = class_dirs(&troot);
    assert_eq!(classes, CLASSES);
    let (mut seqs, mut labels) = (Vec::new(), Vec::new());
    for (c, name) in classes.iter().enumerate() {
        for p in numbered(&troot.join(name), "txt") {
            seqs.push(feature.apply(&read_text_series(&p).unwrap()).unwrap());
            labels.push(c);
        }
    }
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let t0 = Instant::now();
    let m0 = DtwConfig { band: Some(Band::Steps(band)), znormalise: false }.fit(&data).unwrap();
    let thresholds = |k: f64| DecisionConfig::learn(&m0, &data, Some(k), None).unwrap().thresholds.unwrap();
    let (t0s, t1s) = (thresholds(0.0), thresholds(1.0));
    eprintln!("trained on {} trajectories in {:.1} s", seqs.len(), t0.elapsed().as_secs_f64());
    let mean: Vec<f64> = t0s.thresholds.iter().map(|t| t.unwrap()).collect();
    let sd: Vec<f64> = t1s.thresholds.iter().zip(&mean).map(|(t, m)| t.unwrap() - m).collect();

    let vroot = dir.join("videos");
    struct Row {
        rejected: bool,
        truth: Option<usize>,
        best: Option<usize>,
        z: f64,
        share: f64,
        cands: f64,
        width: f64,
    }
    let mut rows = Vec::new();
    let (mut dec_ms, mut trk_ms, mut rec_ms, mut nframes) = (Vec::new(), Vec::new(), Vec::new(), 0usize);
    println!(
        "{:<16} {:>4} {:>5} {:<9} {:>7} {:>6} {:>5} {:>5} {:>6}",
        "video", "n", "path", "best", "dist", "z", "share", "cand", "width"
    );
    for vclass in class_dirs(&vroot) {
        let truth = classes.iter().position(|c| *c == vclass);
        for video in numbered(&vroot.join(&vclass), "mp4") {
            let input = Input::File(video.clone());
            let t = Instant::now();
            let (info_size, fps, frames) = decode_cached(&input, &cfg);
            dec_ms.push(t.elapsed().as_secs_f64() * 1e3);
            nframes += frames.len();
            let t = Instant::now();
            let tr = track::track_work_frames(&frames, info_size, fps, &cfg).unwrap();
            trk_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let path = tr.path();
            let (best, dist, z) = if path.is_empty() {
                (None, f64::INFINITY, f64::INFINITY)
            } else {
                let q = feature.apply(&path).unwrap();
                let d = m0.class_distances(&q).unwrap();
                let p = decide(mudra::classify::ScoreKind::Distance, d.clone(), None);
                (Some(p.best), d[p.best], (d[p.best] - mean[p.best]) / sd[p.best])
            };
            let second = if path.is_empty() {
                f64::INFINITY
            } else {
                let q = feature.apply(&path).unwrap();
                let mut d = m0.class_distances(&q).unwrap();
                d.sort_by(f64::total_cmp);
                d[1]
            };
            let (lo, hi) = tr.path_points.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| {
                ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
            });
            let extent = (hi[0] - lo[0]).hypot(hi[1] - lo[1]) / (tr.width as f64).hypot(tr.height as f64);
            eprintln!(
                "FEAT {} {:.3} {:.3} {:.3} {:.3} {:.3} {:.3} {}",
                video.display(),
                dist,
                second / dist,
                extent,
                tr.shape.median_tip_width,
                tr.shape.pointing_share,
                tr.shape.mean_candidates,
                tr.path_points.len()
            );
            rec_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let name = format!("{vclass}/{}", video.file_stem().unwrap().to_string_lossy());
            // `TRACK_DUMP=dir` keeps every track as JSON, to compare two tracker versions exactly.
            if let Ok(ddir) = std::env::var("TRACK_DUMP") {
                let out = Path::new(&ddir).join(format!("{}.json", name.replace('/', "_")));
                std::fs::write(out, serde_json::to_string(&tr).unwrap()).unwrap();
            }
            if let Ok(odir) = std::env::var("TRACK_OVERLAYS")
                && std::env::var("TRACK_OVERLAY_ONLY").is_ok_and(|o| o.split(',').any(|x| x == name))
            {
                let out = Path::new(&odir).join(format!("{}.gif", name.replace('/', "_")));
                track::overlay::write_overlay_video(&input, &tr, &out, &Default::default()).unwrap();
            }
            println!(
                "{:<16} {:>4} {:>5} {:<9} {:>7.3} {:>6.2} {:>5.2} {:>5.2} {:>6.3} {}",
                name,
                tr.frames.len(),
                tr.path_points.len(),
                best.map_or("-".into(), |b| classes[b].clone()),
                dist,
                z,
                tr.shape.pointing_share,
                tr.shape.mean_candidates,
                tr.shape.median_tip_width,
                if best.is_some() && best == truth {
                    ""
                } else if truth.is_none() {
                    "(unclassified)"
                } else {
                    "WRONG"
                }
            );
            rows.push(Row {
                rejected: RejectionRule::default().rejects(&tr, dist, second),
                truth,
                best,
                z,
                share: tr.shape.pointing_share,
                cands: tr.shape.mean_candidates,
                width: tr.shape.median_tip_width,
            });
        }
    }
    let gestures = rows.iter().filter(|r| r.truth.is_some()).count();
    let correct = rows.iter().filter(|r| r.truth.is_some() && r.best == r.truth).count();
    println!(
        "\naccuracy (no rejection): {correct}/{gestures} = {:.1}%",
        100.0 * correct as f64 / gestures as f64
    );
    let _ = (rows.iter().map(|r| r.cands).sum::<f64>(), rows.iter().map(|r| r.width).sum::<f64>());
    println!("{:<34} {:>9} {:>13} {:>14}", "rejection rule", "correct", "gest. rejected", "uncl. rejected");
    type Rule = Box<dyn Fn(&Row) -> bool>;
    let mut rules: Vec<(String, Rule)> = Vec::new();
    rules.push(("the default RejectionRule".into(), Box::new(|r: &Row| r.rejected)));
    for k in [1.0, 2.0, 3.0, 4.0, 6.0] {
        rules.push((format!("DTW z > {k}"), Box::new(move |r: &Row| r.z > k)));
    }
    for s in [0.3, 0.4, 0.5, 0.6] {
        rules.push((format!("pointing share < {s}"), Box::new(move |r: &Row| r.share < s)));
    }
    for k in [3.0, 4.0, 6.0] {
        for s in [0.4, 0.5] {
            rules.push((
                format!("DTW z > {k} or share < {s}"),
                Box::new(move |r: &Row| r.z > k || r.share < s),
            ));
        }
    }
    for (name, reject) in &rules {
        let acc = rows.iter().filter(|r| r.truth.is_some() && !reject(r) && r.best == r.truth).count();
        let grej = rows.iter().filter(|r| r.truth.is_some() && reject(r)).count();
        let urej = rows.iter().filter(|r| r.truth.is_none() && reject(r)).count();
        let uncl = rows.len() - gestures;
        println!("{name:<34} {acc:>5}/{gestures} {grej:>9}/{gestures} {urej:>10}/{uncl}");
    }
    let med = |v: &mut Vec<f64>| mudra::util::stats::median(v);
    println!(
        "\nper gesture (median): decode {:.1} ms, track {:.1} ms, recognise {:.2} ms; per frame: track {:.3} ms ({} frames)",
        med(&mut dec_ms),
        med(&mut trk_ms),
        med(&mut rec_ms),
        trk_ms.iter().sum::<f64>() / nframes as f64,
        nframes
    );
    match mudra::bench::track::track_frame_us() {
        Ok(us) => println!("bench track_frame_us: {us:.0} us"),
        Err(e) => println!("bench track_frame_us: {e}"),
    }
}

/// Tracking time alone on every EgoGestAR clip (decoded once, at the working size): each clip
/// tracked `TRACK_RUNS` times (default 5), its median kept. Prints the median clip and the time
/// per frame. Run: `TRACK_CACHE=/tmp/trackcache cargo test --release --test integration track:: -- --ignored
/// --nocapture track_timing`.
#[test]
#[ignore]
fn track_timing() {
    let Some(dir) = common::shared("data/egogestar") else { return };
    let cfg = TrackerConfig::default();
    let runs: usize = std::env::var("TRACK_RUNS").ok().and_then(|s| s.parse().ok()).unwrap_or(5);
    let vroot = dir.join("videos");
    let mut clips = Vec::new();
    for vclass in class_dirs(&vroot) {
        for video in numbered(&vroot.join(&vclass), "mp4") {
            clips.push(decode_cached(&Input::File(video), &cfg));
        }
    }
    let (mut per_clip, mut frames) = (Vec::new(), 0usize);
    for (size, fps, f) in &clips {
        let mut t: Vec<f64> = (0..runs.max(1))
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(track::track_work_frames(f, *size, *fps, &cfg).unwrap());
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        per_clip.push(mudra::util::stats::median(&mut t));
        frames += f.len();
    }
    let total: f64 = per_clip.iter().sum();
    println!(
        "track per gesture (median of {} clips, each the median of {runs} runs): {:.1} ms; per frame {:.3} ms ({frames} frames)",
        per_clip.len(),
        mudra::util::stats::median(&mut per_clip),
        total / frames as f64,
    );
}
