//! Synthetic sign videos: determinism, variation, geometry, sizes, and the dataset writer.

use mudra::lexicon::{ArmPose, Gesture, HandShape, Keyframe, Lexicon};
use mudra::synth::skeleton::{Side, solve_arm};
use mudra::synth::*;

fn clip(g: &str, perf: usize, sample: usize, cfg: &RenderConfig) -> Clip {
    let lex = Lexicon::builtin();
    let gesture = lex.get(g).unwrap();
    render_clip(gesture, &Performer::new(5, perf), &SampleVariation::new(5, g, perf, sample), cfg).unwrap()
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (*x as f64 - *y as f64).abs()).sum::<f64>() / a.len() as f64
}

#[test]
fn same_seed_renders_identical_frames() {
    let cfg = RenderConfig::default();
    let (a, b) = (clip("ABOVE", 1, 2, &cfg), clip("ABOVE", 1, 2, &cfg));
    assert_eq!(a, b);
    let i = a.frame_count() / 2;
    assert_eq!(a.render_rgb(i).unwrap(), b.render_rgb(i).unwrap());
    assert_eq!(a.render_gray(i, 150, 140).unwrap(), b.render_gray(i, 150, 140).unwrap());
    // A frame rendered alone equals the same frame rendered after others (no hidden state).
    let mut r = FrameRenderer::new(150, 140).unwrap();
    let mut f = mudra::GrayFrame::new(150, 140);
    for j in 0..i {
        r.render_gray(&a, j, &mut f).unwrap();
    }
    r.render_gray(&a, i, &mut f).unwrap();
    assert_eq!(f, b.render_gray(i, 150, 140).unwrap());
}

#[test]
fn performers_samples_and_gestures_differ() {
    let cfg = RenderConfig::new(160, 120, 15.0);
    let mid = |c: &Clip| c.render_gray(c.frame_count() / 2, 160, 120).unwrap().data;
    let base = mid(&clip("ARISE", 0, 0, &cfg));
    assert!(mean_abs_diff(&base, &mid(&clip("ARISE", 1, 0, &cfg))) > 2.0);
    assert!(mean_abs_diff(&base, &mid(&clip("ARISE", 0, 1, &cfg))) > 0.5);
    // Different gestures by the same performer under the same conditions: compare clean frames.
    let lex = Lexicon::builtin();
    let clean = RenderConfig { noise: false, lighting: false, ..cfg };
    let p = Performer::new(5, 0);
    let frames: Vec<Vec<u8>> = lex
        .gestures
        .iter()
        .map(|g| {
            let c = render_clip(g, &p, &SampleVariation::neutral(), &clean).unwrap();
            // The frame at 45% of the sign, when every gesture is away from rest.
            let i = ((0.2 + 0.45 * g.duration_s) * 15.0).round() as usize;
            c.render_gray(i, 160, 120).unwrap().data
        })
        .collect();
    for i in 0..frames.len() {
        for j in i + 1..frames.len() {
            let d = mean_abs_diff(&frames[i], &frames[j]);
            assert!(
                d > 0.3,
                "{} and {} look alike mid-sign ({d})",
                lex.gestures[i].name,
                lex.gestures[j].name
            );
        }
    }
}

#[test]
fn every_gesture_renders_at_both_sizes() {
    let lex = Lexicon::builtin();
    for (k, g) in lex.gestures.iter().enumerate() {
        let c = render_clip(
            g,
            &Performer::new(9, k % 4),
            &SampleVariation::new(9, &g.name, k % 4, 0),
            &RenderConfig::default(),
        )
        .unwrap();
        let f = c.frame_count();
        assert!((25..=70).contains(&f), "{}: {f} frames", g.name);
        for i in [0, f / 3, f / 2, f - 1] {
            let rgb = c.render_rgb(i).unwrap();
            assert_eq!(rgb.data.len(), 640 * 480 * 3);
            let small = c.render_gray(i, 150, 140).unwrap();
            assert_eq!(small.data.len(), 150 * 140);
        }
    }
}

#[test]
fn small_frames_look_like_downscaled_native_frames() {
    let cfg = RenderConfig { noise: false, ..RenderConfig::default() };
    let c = clip("FLAG", 2, 0, &cfg);
    let i = c.frame_count() / 2;
    let big = c.render_gray(i, 640, 480).unwrap();
    let small = c.render_gray(i, 160, 120).unwrap();
    // Box-average the native frame by 4 in each direction.
    let mut down = vec![0u8; 160 * 120];
    for y in 0..120 {
        for x in 0..160 {
            let mut s = 0u32;
            for dy in 0..4 {
                for dx in 0..4 {
                    s += big.get(4 * x + dx, 4 * y + dy) as u32;
                }
            }
            down[y * 160 + x] = ((s + 8) / 16) as u8;
        }
    }
    let d = mean_abs_diff(&down, &small.data);
    assert!(d < 2.0, "direct small render differs from the downscaled one by {d} levels on average");
    // And the gray frame is the luma of the RGB frame.
    let rgb = c.render_rgb(i).unwrap();
    let luma: Vec<u8> = rgb
        .data
        .chunks(3)
        .map(|p| (0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64).round() as u8)
        .collect();
    assert!(mean_abs_diff(&luma, &big.data) < 0.6);
}

fn arm_up_gesture() -> Gesture {
    let up = ArmPose {
        shoulder_pitch: -90.0,
        shoulder_roll: 0.0,
        shoulder_yaw: 0.0,
        elbow: 0.0,
        wrist: 0.0,
        hand: HandShape::Open,
    };
    Gesture {
        name: "UP".into(),
        description: "The right arm is raised straight up.".into(),
        duration_s: 2.0,
        keyframes: vec![
            Keyframe { t: 0.0, left: ArmPose::REST, right: ArmPose::REST },
            Keyframe { t: 0.3, left: ArmPose::REST, right: up },
            Keyframe { t: 0.7, left: ArmPose::REST, right: up },
            Keyframe { t: 1.0, left: ArmPose::REST, right: ArmPose::REST },
        ],
    }
}

#[test]
fn raised_arm_puts_the_hand_above_the_head_on_the_image_left() {
    let cfg = RenderConfig { noise: false, lighting: false, ..RenderConfig::default() };
    let p = Performer::new(1, 0);
    let c = render_clip(&arm_up_gesture(), &p, &SampleVariation::neutral(), &cfg).unwrap();
    let i = ((0.2 + 0.5 * 2.0) * 15.0) as usize;
    let body = c.body_at_frame(i);
    let (wx, wy) = body.camera.project(body.right.wrist);
    let (hx, hy) = body.camera.project(body.head);
    let head_top = hy - 0.5 * p.head_size.1 * body.camera.px_per_m;
    assert!(wy < head_top, "wrist row {wy} should be above the head top {head_top}");
    // The camera faces the performer: the right arm is on the image's left.
    assert!(wx < hx);
    // And the drawing agrees: skin at the wrist, the backdrop well beside it.
    let f = c.render_rgb(i).unwrap();
    let px = |x: f64, y: f64| {
        let o = 3 * (y as usize * 640 + x as usize);
        [f.data[o], f.data[o + 1], f.data[o + 2]]
    };
    assert_eq!(px(wx, wy), p.skin);
    assert_eq!(px(wx - 60.0, wy), p.background);
    // At rest, the same spot is backdrop.
    let f0 = c.render_rgb(0).unwrap();
    let o = 3 * (wy as usize * 640 + wx as usize);
    assert_eq!([f0.data[o], f0.data[o + 1], f0.data[o + 2]], p.background);
}

/// Image-plane positions (metres) of both elbows and wrists over a gesture, 40 samples.
fn trajectory(g: &Gesture) -> Vec<[f64; 8]> {
    let p = Performer::new(0, 0);
    let sw = p.shoulder_half_width;
    (0..40)
        .map(|k| {
            let kf = g.pose_at(k as f64 / 39.0);
            let l = solve_arm(Side::Left, &kf.left, [sw, 0.0, 0.0], &p.arm);
            let r = solve_arm(Side::Right, &kf.right, [-sw, 0.0, 0.0], &p.arm);
            [l.elbow[0], l.elbow[1], l.wrist[0], l.wrist[1], r.elbow[0], r.elbow[1], r.wrist[0], r.wrist[1]]
        })
        .collect()
}

#[test]
fn no_two_gestures_share_a_trajectory() {
    let lex = Lexicon::builtin();
    let t: Vec<Vec<[f64; 8]>> = lex.gestures.iter().map(trajectory).collect();
    for i in 0..t.len() {
        for j in i + 1..t.len() {
            let ms = t[i]
                .iter()
                .zip(&t[j])
                .map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>())
                .sum::<f64>()
                / 40.0;
            let (a, b) = (&lex.gestures[i].name, &lex.gestures[j].name);
            assert!(ms.sqrt() > 0.1, "{a} and {b} follow nearly the same path ({:.3} m RMS)", ms.sqrt());
        }
    }
}

fn read_tree(root: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(root).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn small_spec(format: OutputFormat) -> DatasetSpec {
    DatasetSpec {
        gestures: vec!["ABOVE".into(), "FLAG".into()],
        performers: 2,
        samples: 3,
        non_signs: 0,
        seed: 42,
        render: RenderConfig::new(64, 48, 8.0),
        format,
    }
}

#[test]
fn dataset_is_reproducible_and_not_overwritten() {
    let lex = Lexicon::builtin();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let spec = small_spec(OutputFormat::Frames);
    let s = write_dataset(&lex, &spec, &a, false, &|_, _| {}).unwrap();
    assert_eq!(s.samples, 6);
    write_dataset(&lex, &spec, &b, false, &|_, _| {}).unwrap();
    let (ta, tb) = (read_tree(&a), read_tree(&b));
    assert_eq!(ta.len(), s.frames);
    assert!(ta.iter().any(|(n, _)| n == "ABOVE/p1_01/000001.png"));
    assert!(ta.iter().any(|(n, _)| n == "FLAG/p2_01/000001.png"));
    assert!(ta == tb, "two writes of the same dataset differ");
    // A non-empty folder is refused without force, replaced with it.
    let e = write_dataset(&lex, &spec, &a, false, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("--force"), "{e}");
    let one = DatasetSpec { gestures: vec!["ALL".into()], samples: 1, ..spec.clone() };
    write_dataset(&lex, &one, &a, true, &|_, _| {}).unwrap();
    assert!(read_tree(&a).iter().all(|(n, _)| n.starts_with("ALL/")));
    // No temporary folders are left behind.
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 2, "{left:?}");
    // An empty folder is fine.
    let c = tmp.path().join("c");
    std::fs::create_dir(&c).unwrap();
    write_dataset(&lex, &one, &c, false, &|_, _| {}).unwrap();
}

#[test]
fn non_signs_go_to_unclassified_a_passing_hand_among_them() {
    let lex = Lexicon::builtin();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    let spec = DatasetSpec {
        gestures: vec!["ABOVE".into()],
        samples: 1,
        non_signs: 3,
        ..small_spec(OutputFormat::Frames)
    };
    let s = write_dataset(&lex, &spec, &out, false, &|_, _| {}).unwrap();
    assert_eq!(s.samples, 4);
    let tree = read_tree(&out);
    let takes: std::collections::BTreeSet<&str> =
        tree.iter().filter_map(|(n, _)| n.strip_prefix("unclassified/")?.split('/').next()).collect();
    assert_eq!(takes.into_iter().collect::<Vec<_>>(), ["p1_01", "p1_02", "p2_01"]);
    // The third kind is another person's hand crossing: a skin-coloured band over a resting
    // performer, in some frame of its take.
    let skin_rows = |name: &str| {
        let img = image::open(out.join(name)).unwrap().to_rgb8();
        (0..img.height())
            .filter(|&y| {
                (0..img.width())
                    .filter(|&x| {
                        let p = img.get_pixel(x, y);
                        p[0] > p[2] + 40 && p[0] > 90
                    })
                    .count() as u32
                    > img.width() / 2
            })
            .count()
    };
    let passing: Vec<&String> =
        tree.iter().map(|(n, _)| n).filter(|n| n.starts_with("unclassified/p1_02/")).collect();
    assert!(passing.iter().any(|n| skin_rows(n) > 0), "no frame of the passing hand's take shows it");
    let fidget: Vec<&String> =
        tree.iter().map(|(n, _)| n).filter(|n| n.starts_with("unclassified/p1_01/")).collect();
    assert!(fidget.iter().all(|n| skin_rows(n) == 0));
}

#[test]
fn dataset_as_mp4() {
    let encoder = mudra::synth::dataset::find_encoder();
    let Some(_) = crate::common::require::found(crate::common::Need::Ffmpeg, encoder) else { return };
    let lex = Lexicon::builtin();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("v");
    let spec = DatasetSpec { samples: 1, performers: 1, ..small_spec(OutputFormat::Mp4) };
    let s = write_dataset(&lex, &spec, &out, false, &|_, _| {}).unwrap();
    assert!(s.encoder.is_some());
    let len = std::fs::metadata(out.join("ABOVE/p1_01.mp4")).unwrap().len();
    assert!(len > 500, "{len} bytes");
}
