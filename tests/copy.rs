//! The HOAP-2 copying people: a real signer's arms copied into a motion file that passes the
//! checker, with the person drawn beside the robot; a synthetic performer whose arm angles are
//! known copied within a bound of them; a sign model trained from a folder keeping each sign's
//! taught motion and signing it back; a video with nobody in it refused with a message.
//!
//! Skips without the body models or the shared clips, or fails under CI: see [`common::require`].

use crate::common::{self, Need};

use std::path::PathBuf;

use mudra::evaluate::copy::{copy_rendered, summarise};
use mudra::lexicon::Lexicon;
use mudra::robot::copy::CopyOptions;
use mudra::track::holistic::HolisticModels;
use mudra::track::{TrackMethod, TrackerConfig};
use serde_json::Value;

/// The body models, with ffmpeg; else `None` (a skip, or a failure under CI).
fn models() -> bool {
    if let Err(e) = HolisticModels::locate() {
        common::require::missing(Need::Models, format_args!("no body models: {e}"));
        return false;
    }
    common::have_ffmpeg()
}

fn arsl(rel: &str) -> Option<PathBuf> {
    common::shared(&format!("data/arsl/{rel}"))
}

fn json(out: &std::process::Output) -> Value {
    assert!(out.status.success(), "{}", common::stderr(out));
    serde_json::from_str(&common::stdout(out)).expect("JSON")
}

#[test]
fn a_signers_arms_are_copied_into_a_checked_motion_with_the_person_beside_the_robot() {
    if !models() {
        return;
    }
    let Some(clip) = arsl("G03_what/user03_R02.mp4") else { return };
    let dir = tempfile::tempdir().unwrap();
    let (csv, gif) = (dir.path().join("what.csv"), dir.path().join("what.gif"));
    let out = common::mudra(&[
        "mimic",
        "--copy",
        clip.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["frames"], v["frames_with_body"], "the signer is in every frame: {v}");
    // The robot follows what was seen: its upper arms within a few degrees of the signer's.
    let f = &v["fidelity"];
    assert!(f["upper_deg"]["median"].as_f64().unwrap() < 8.0, "{f}");
    assert!(f["flexion_deg"]["median"].as_f64().unwrap() < 10.0, "{f}");
    assert!(v["peak_velocity_rad_s"].as_f64().unwrap() <= 5.0);
    let check = common::mudra(&["motion", "check", csv.to_str().unwrap()]);
    assert!(check.status.success(), "{}", common::stderr(&check));
    // The GIF holds the person (left) beside the robot's two views: wider than the robot alone.
    let decoder = gif::DecodeOptions::new().read_info(std::fs::File::open(&gif).unwrap()).unwrap();
    assert!(decoder.width() > 480 && decoder.height() == 270, "{}x{}", decoder.width(), decoder.height());
}

#[test]
fn a_rendered_performers_arms_are_copied_near_the_angles_drawn() {
    if !models() {
        return;
    }
    let lexicon = Lexicon::builtin();
    let tracker =
        TrackerConfig { method: TrackMethod::Holistic, holistic_pose_stride: 1, ..TrackerConfig::default() };
    let runs: Vec<_> = ["ARISE", "MARRY"]
        .iter()
        .map(|g| {
            copy_rendered(lexicon.get(g).unwrap(), 2, 0, &tracker, &CopyOptions::default()).expect("copies")
        })
        .collect();
    let s = summarise(&runs);
    eprintln!("{}", serde_json::to_string(&s).unwrap());
    // Measured 11 and 24 degrees median on eight gestures: the pose model's depth is the error.
    assert!(s.robot_upper_deg.median < 20.0, "{s:?}");
    assert!(s.robot_flexion_deg.median < 35.0, "{s:?}");
    // The robot is no farther from the truth than the tracker it copies, give or take.
    assert!(s.robot_upper_deg.median < s.tracker_upper_deg.median + 3.0, "{s:?}");
    assert!(s.delay_ms <= 200.0, "{s:?}");
}

#[test]
fn a_sign_model_keeps_each_signs_taught_motion_and_signs_it_back() {
    if !models() {
        return;
    }
    let (Some(hi), Some(eat)) = (arsl("G01_hi"), arsl("G07_eat")) else { return };
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("signs");
    for (class, src) in [("hi", &hi), ("eat", &eat)] {
        std::fs::create_dir_all(data.join(class)).unwrap();
        for take in ["user03_R01.mp4", "user05_R01.mp4"] {
            std::os::unix::fs::symlink(src.join(take), data.join(class).join(take)).unwrap();
        }
    }
    let model = dir.path().join("signs.json");
    let out = common::mudra(&[
        "train",
        data.to_str().unwrap(),
        "--features",
        "sign",
        "--classifier",
        "dtw",
        "--output",
        model.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let m: Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    for class in ["hi", "eat"] {
        let motion = &m["motions"][class];
        assert_eq!(motion["takes"], 2, "{class}: {motion}");
        assert!(motion["poses"].as_array().is_some_and(|p| p.len() >= 2));
    }
    // Recognised, the sign is signed back with its own motion, which passes the checker.
    let robot = dir.path().join("robot");
    let clip = hi.join("user06_R01.mp4");
    let out = common::mudra(&[
        "recognize",
        model.to_str().unwrap(),
        clip.to_str().unwrap(),
        "--mimic",
        robot.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&out);
    let label = v["label"].as_str().expect("a label");
    // `hi` and `eat` are no lexicon signs: only the taught motion can answer them.
    assert_eq!(v["mimic"]["source"], "taught", "{v}");
    let csv = robot.join(format!("{label}.csv"));
    assert!(csv.is_file(), "{v}");
    let check = common::mudra(&["motion", "check", csv.to_str().unwrap()]);
    assert!(check.status.success(), "{}", common::stderr(&check));
}

#[test]
fn a_video_with_nobody_in_it_is_refused_with_a_message() {
    if !models() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("wall.mp4");
    let made = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-f", "lavfi", "-i", "color=c=gray:s=320x240:d=1:r=15"])
        .arg(&empty)
        .status()
        .unwrap();
    assert!(made.success());
    let out = common::mudra(&["mimic", "--copy", empty.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = common::stderr(&out);
    assert!(err.contains("no body was found"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
