//! HOAP-2 imitation: joint table vs the reference, Webots file format against the shipped walk
//! rows, retargeting signs checked with forward kinematics, and the five System A gestures played
//! end to end.

use crate::common;

use common::shared;
use mudra::lexicon::{ArmPose, Gesture, HandShape, Keyframe, Lexicon};
use mudra::robot::kinematics::{Landmark, Pose, forward_kinematics};
use mudra::robot::model::{JOINTS, PulseSign, driven_joints, joint};
use mudra::robot::motion::{Tolerance, ViolationKind};
use mudra::robot::playback::{PlaybackOptions, render_gif, simulate};
use mudra::robot::retarget::{RetargetOptions, Side, Stance, arm_to_joints, neutral_pose, retarget};
use mudra::robot::webots::MotionFile;
use mudra::robot::{ImitateOptions, imitate, mimic_to_dir};

fn arm(pitch: f64, roll: f64, yaw: f64, elbow: f64) -> ArmPose {
    ArmPose {
        shoulder_pitch: pitch,
        shoulder_roll: roll,
        shoulder_yaw: yaw,
        elbow,
        wrist: 0.0,
        hand: HandShape::Open,
    }
}

fn gesture(name: &str, duration_s: f64, frames: &[(f64, ArmPose, ArmPose)]) -> Gesture {
    Gesture {
        name: name.into(),
        description: String::new(),
        duration_s,
        keyframes: frames.iter().map(|&(t, left, right)| Keyframe { t, left, right }).collect(),
    }
}

/// Stand-ins for the five System A gestures until `Lexicon::builtin()` exists: plausible
/// keyframes, starting and ending at rest.
pub fn system_a_lexicon() -> Lexicon {
    let r = ArmPose::REST;
    Lexicon {
        gestures: vec![
            // Right hand lifted above the head, left hand flat in front of the chest.
            gesture(
                "ABOVE",
                2.4,
                &[
                    (0.0, r, r),
                    (0.35, arm(20.0, 10.0, 20.0, 80.0), arm(-60.0, 15.0, 0.0, 60.0)),
                    (0.55, arm(20.0, 10.0, 20.0, 80.0), arm(-85.0, 15.0, 0.0, 40.0)),
                    (0.75, arm(20.0, 10.0, 20.0, 80.0), arm(-60.0, 15.0, 0.0, 60.0)),
                    (1.0, r, r),
                ],
            ),
            // Left hand flat at the chest, right hand moving down below it.
            gesture(
                "BELOW",
                2.4,
                &[
                    (0.0, r, r),
                    (0.3, arm(25.0, 10.0, 20.0, 75.0), arm(25.0, 10.0, 20.0, 60.0)),
                    (0.7, arm(25.0, 10.0, 20.0, 75.0), arm(60.0, 10.0, 10.0, 20.0)),
                    (1.0, r, r),
                ],
            ),
            // Both hands, palms up, rising from the waist to above the shoulders.
            gesture(
                "ARISE",
                2.6,
                &[
                    (0.0, r, r),
                    (0.3, arm(60.0, 15.0, 0.0, 90.0), arm(60.0, 15.0, 0.0, 90.0)),
                    (0.75, arm(-40.0, 20.0, 0.0, 45.0), arm(-40.0, 20.0, 0.0, 45.0)),
                    (1.0, r, r),
                ],
            ),
            // Both hands pulled up in front of the chest, trembling.
            gesture(
                "AFRAID",
                2.6,
                &[
                    (0.0, r, r),
                    (0.3, arm(30.0, 25.0, 30.0, 105.0), arm(30.0, 25.0, 30.0, 105.0)),
                    (0.4, arm(24.0, 20.0, 30.0, 100.0), arm(24.0, 20.0, 30.0, 100.0)),
                    (0.5, arm(30.0, 25.0, 30.0, 105.0), arm(30.0, 25.0, 30.0, 105.0)),
                    (0.6, arm(24.0, 20.0, 30.0, 100.0), arm(24.0, 20.0, 30.0, 100.0)),
                    (0.7, arm(30.0, 25.0, 30.0, 105.0), arm(30.0, 25.0, 30.0, 105.0)),
                    (1.0, r, r),
                ],
            ),
            // Right hand sweeping horizontally across the body from the right side to the left.
            gesture(
                "ACROSS",
                2.4,
                &[
                    (0.0, r, r),
                    (0.3, r, arm(10.0, 60.0, 0.0, 20.0)),
                    (0.7, r, arm(10.0, 0.0, 85.0, 90.0)),
                    (1.0, r, r),
                ],
            ),
        ],
    }
}

// ---------------------------------------------------------------- model vs reference

#[test]
fn joint_table_equals_reference_tsv() {
    let Some(path) = shared("reference/hoap2_joints.tsv") else {
        return;
    };
    let text = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).collect();
    assert_eq!(rows.len(), JOINTS.len());
    for (line, jt) in rows.iter().zip(JOINTS.iter()) {
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), 9, "{line}");
        let v3 = |s: &str| -> Vec<f64> { s.split(' ').map(|x| x.parse().unwrap()).collect() };
        assert_eq!(f[0], jt.name);
        assert_eq!(f[1], jt.parent_link, "{}", jt.name);
        assert_eq!(f[2], jt.child_link, "{}", jt.name);
        assert_eq!(v3(f[3]), jt.origin.to_vec(), "{}", jt.name);
        assert_eq!(v3(f[4]), jt.axis.to_vec(), "{}", jt.name);
        assert_eq!(f[5].parse::<f64>().unwrap(), jt.min, "{}", jt.name);
        assert_eq!(f[6].parse::<f64>().unwrap(), jt.max, "{}", jt.name);
        let csv = match (f[7], f[8]) {
            ("-", "0") => None,
            (c, "+") => Some((c.parse().unwrap(), PulseSign::Plus)),
            (c, "-") => Some((c.parse().unwrap(), PulseSign::Minus)),
            other => panic!("unexpected csv/sign {other:?}"),
        };
        assert_eq!(csv, jt.csv, "{}", jt.name);
    }
}

// ---------------------------------------------------------------- Webots files

#[test]
fn shipped_walk_rows_decode_to_the_stated_pose() {
    let Some(path) = shared("reference/webots_hoap2_walk_first_rows.csv") else {
        return;
    };
    let file = MotionFile::read(&path).unwrap();
    assert_eq!(file.sampling, 1);
    let traj = file.to_trajectory();
    assert_eq!(traj.dt_s, 0.001);
    let q = traj.rows[0];
    let pulse = 1.0 / 209.0 + 1e-9; // one pulse, degrees
    let deg = |i: usize| q[i].to_degrees();
    let near = |i: usize, want: f64, tol: f64| {
        assert!((deg(i) - want).abs() <= tol, "{} = {} deg, want {want}", JOINTS[i].name, deg(i));
    };
    // The shipped values sit within a few pulses of round degrees.
    let tol = 4.0 * pulse;
    for (p, k, a) in [
        (joint::LLEG_HIP_PITCH, joint::LLEG_KNEE, joint::LLEG_ANKLE_PITCH),
        (joint::RLEG_HIP_PITCH, joint::RLEG_KNEE, joint::RLEG_ANKLE_PITCH),
    ] {
        near(p, -20.0, tol);
        near(k, 40.0, tol);
        near(a, -22.0, tol);
    }
    near(joint::LARM_SHOULDER_PITCH, 90.0, tol);
    near(joint::RARM_SHOULDER_PITCH, 90.0, tol);
    near(joint::LARM_SHOULDER_ROLL, 10.0, tol);
    near(joint::RARM_SHOULDER_ROLL, -10.0, tol);
    near(joint::LARM_ELBOW, -25.0, tol);
    near(joint::RARM_ELBOW, -25.0, tol);
    // Left/right mirror symmetry: pitch-axis joints equal, roll/yaw joints opposite.
    let pairs = [
        (joint::LLEG_HIP_PITCH, joint::RLEG_HIP_PITCH, 1.0),
        (joint::LLEG_KNEE, joint::RLEG_KNEE, 1.0),
        (joint::LLEG_ANKLE_PITCH, joint::RLEG_ANKLE_PITCH, 1.0),
        (joint::LARM_SHOULDER_PITCH, joint::RARM_SHOULDER_PITCH, 1.0),
        (joint::LARM_SHOULDER_ROLL, joint::RARM_SHOULDER_ROLL, -1.0),
        (joint::LARM_SHOULDER_YAW, joint::RARM_SHOULDER_YAW, -1.0),
        (joint::LARM_ELBOW, joint::RARM_ELBOW, 1.0),
    ];
    for (l, r, s) in pairs {
        assert!((deg(l) - s * deg(r)).abs() <= 2.0 * tol, "{} vs {}", JOINTS[l].name, JOINTS[r].name);
    }
    let v = traj.violations(&driven_joints(), Tolerance::pulses(traj.dt_s));
    assert!(v.is_empty(), "{:?}", v.first());
    // Reading then writing reproduces the shipped text.
    let shipped = std::fs::read_to_string(&path).unwrap();
    assert_eq!(file.to_text().trim_end(), shipped.trim_end());
}

#[test]
fn write_then_read_gives_the_same_pulses() {
    let lex = system_a_lexicon();
    let im = imitate(lex.get("ARISE").unwrap(), &ImitateOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ARISE.csv");
    im.file.write(&path).unwrap();
    let back = MotionFile::read(&path).unwrap();
    assert_eq!(back, im.file);
    let text = std::fs::read_to_string(&path).unwrap();
    let first = text.lines().next().unwrap();
    assert!(first.starts_with("1,2,") && first.ends_with(",60,R,R,R"), "{first}");
    assert_eq!(first.split(',').count(), 27);
    // No temporary file is left beside it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn crafted_out_of_limit_elbow_fails_validation_naming_joint_row_and_limit() {
    let neutral = neutral_pose(Stance::Walk);
    let mut rows = vec![neutral; 700];
    // Flex the left elbow past -115 deg slowly (0.45 deg/ms = 7.9 rad/s would be too fast, so
    // 0.2 deg/ms = 3.5 rad/s) from row 100 on.
    for (r, row) in rows.iter_mut().enumerate().skip(100) {
        let a = (neutral[joint::LARM_ELBOW].to_degrees() - (r as f64 - 100.0) * 0.2).max(-125.0);
        row[joint::LARM_ELBOW] = a.to_radians();
    }
    let traj = mudra::robot::Trajectory { dt_s: 0.001, rows };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    mudra::robot::webots::write_trajectory(&path, &traj).unwrap();
    let decoded = MotionFile::read(&path).unwrap().to_trajectory();
    let v = decoded.violations(&driven_joints(), Tolerance::pulses(decoded.dt_s));
    assert!(!v.is_empty());
    assert!(
        v.iter().all(|v| v.joint_name == "larm_joint_4" && v.kind == ViolationKind::BelowMin),
        "{}",
        v[0]
    );
    assert_eq!(v[0].limit, -2.0071);
    let first_bad = (0..700).find(|&r| decoded.rows[r][joint::LARM_ELBOW] < -2.0071 - 4.2e-5).unwrap();
    assert_eq!(v[0].row, first_bad);
    let msg = v[0].to_string();
    assert!(
        msg.contains("larm_joint_4") && msg.contains(&format!("row {first_bad}")) && msg.contains("-2.0071"),
        "{msg}"
    );
}

#[test]
fn malformed_file_errors_carry_the_line_number() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.csv");
    let good = format!("1,2{},60,R,R,R\n", ",0".repeat(21));
    std::fs::write(&path, format!("{good}{good}1,2{},60,R,R,R\n", ",0".repeat(20))).unwrap();
    let e = MotionFile::read(&path).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("26 fields") && e.contains("m.csv"), "{e}");
}

// ---------------------------------------------------------------- retargeting signs

fn fk_of(left: ArmPose, right: ArmPose) -> mudra::robot::kinematics::LinkPoses {
    let mut q = neutral_pose(Stance::Walk);
    for (side, pose) in [(Side::Left, left), (Side::Right, right)] {
        for (&i, a) in side.arm_joints().iter().zip(arm_to_joints(side, &pose)) {
            q[i] = a;
        }
    }
    forward_kinematics(&q, &Pose::IDENTITY)
}

#[test]
fn roll_90_puts_hands_out_to_the_sides() {
    let fk = fk_of(arm(90.0, 90.0, 0.0, 0.0), arm(90.0, 90.0, 0.0, 0.0));
    let (ls, lh) = (fk.point(Landmark::LeftShoulder), fk.point(Landmark::LeftHand));
    let (rs, rh) = (fk.point(Landmark::RightShoulder), fk.point(Landmark::RightHand));
    assert!((lh[1] - ls[1] - 0.201).abs() < 1e-9 && (lh[2] - ls[2]).abs() < 1e-9, "{lh:?}");
    assert!((rh[1] - rs[1] + 0.201).abs() < 1e-9 && (rh[2] - rs[2]).abs() < 1e-9, "{rh:?}");
    // Roll 90 is inside both arms' limits once signed.
    for side in [Side::Left, Side::Right] {
        let a = arm_to_joints(side, &arm(90.0, 90.0, 0.0, 0.0));
        let j = &JOINTS[side.arm_joints()[1]];
        assert!(a[1] >= j.min && a[1] <= j.max);
    }
}

#[test]
fn elbow_flexion_raises_the_forearm_of_a_forward_arm_and_brings_a_hanging_one_forward() {
    let fk = fk_of(arm(0.0, 0.0, 0.0, 90.0), arm(0.0, 0.0, 0.0, 90.0));
    for (e, h) in [(Landmark::LeftElbow, Landmark::LeftHand), (Landmark::RightElbow, Landmark::RightHand)] {
        let (e, h) = (fk.point(e), fk.point(h));
        assert!((h[2] - e[2] - 0.1).abs() < 1e-9 && (h[0] - e[0]).abs() < 1e-9, "{e:?} {h:?}");
    }
    let fk = fk_of(arm(90.0, 0.0, 0.0, 90.0), arm(90.0, 0.0, 0.0, 90.0));
    for (e, h) in [(Landmark::LeftElbow, Landmark::LeftHand), (Landmark::RightElbow, Landmark::RightHand)] {
        let (e, h) = (fk.point(e), fk.point(h));
        assert!((h[0] - e[0] - 0.1).abs() < 1e-9 && (h[2] - e[2]).abs() < 1e-9, "{e:?} {h:?}");
    }
    // Flexion up to 114.9 deg fits the robot's elbow (-2.0071 rad = -115.0004 deg).
    let a = arm_to_joints(Side::Left, &arm(0.0, 0.0, 0.0, 114.9));
    assert!(a[3] >= JOINTS[joint::LARM_ELBOW].min);
}

#[test]
fn inward_yaw_swings_forearms_toward_the_midline_and_pitch_minus_90_is_up() {
    let fk = fk_of(arm(90.0, 0.0, 45.0, 90.0), arm(90.0, 0.0, 45.0, 90.0));
    let (le, lh) = (fk.point(Landmark::LeftElbow), fk.point(Landmark::LeftHand));
    let (re, rh) = (fk.point(Landmark::RightElbow), fk.point(Landmark::RightHand));
    assert!(lh[1] < le[1] - 0.05 && rh[1] > re[1] + 0.05, "{lh:?} {rh:?}");
    let fk = fk_of(arm(-90.0, 0.0, 0.0, 0.0), arm(-90.0, 0.0, 0.0, 0.0));
    let (s, h) = (fk.point(Landmark::LeftShoulder), fk.point(Landmark::LeftHand));
    assert!((h[2] - s[2] - 0.201).abs() < 1e-9);
}

#[test]
fn out_of_range_angles_are_clamped_and_reported() {
    let g = gesture(
        "REACH",
        1.0,
        &[
            (0.0, ArmPose::REST, ArmPose::REST),
            (0.5, arm(-120.0, 0.0, 0.0, 140.0), ArmPose::REST),
            (1.0, ArmPose::REST, ArmPose::REST),
        ],
    );
    let rt = retarget(&g, &RetargetOptions::default()).unwrap();
    let names: Vec<&str> = rt.clamped.iter().map(|c| c.joint_name).collect();
    assert_eq!(names, ["larm_joint_1", "larm_joint_4"]);
    assert!((rt.clamped[1].used_deg - (-2.0071f64).to_degrees()).abs() < 1e-9);
    assert!(rt.clamped.iter().all(|c| c.keyframe == 1));
}

#[test]
fn too_fast_gestures_are_slowed_to_the_velocity_limit() {
    let g = gesture(
        "FAST",
        0.2,
        &[
            (0.0, ArmPose::REST, ArmPose::REST),
            (0.5, arm(-80.0, 0.0, 0.0, 0.0), arm(-80.0, 0.0, 0.0, 0.0)),
            (1.0, ArmPose::REST, ArmPose::REST),
        ],
    );
    let im = imitate(&g, &ImitateOptions::default()).unwrap();
    assert_eq!(im.slowed_segments, 2);
    assert!(im.time_scale > 1.5);
    assert!(im.trajectory.validate(Tolerance::pulses(0.001)).is_empty());
    let err =
        retarget(&gesture("BAD", -1.0, &[(0.0, ArmPose::REST, ArmPose::REST)]), &RetargetOptions::default());
    assert!(err.unwrap_err().to_string().contains("BAD"));
}

// ---------------------------------------------------------------- the five gestures end to end

#[test]
fn system_a_gestures_imitate_within_limits_from_and_to_neutral() {
    let lex = system_a_lexicon();
    let neutral = neutral_pose(Stance::Walk);
    for g in &lex.gestures {
        let im = imitate(g, &ImitateOptions::default()).unwrap();
        assert!(im.clamped_keyframes.is_empty(), "{}: {:?}", g.name, im.clamped_keyframes);
        let t = &im.trajectory;
        let v = t.violations(&driven_joints(), Tolerance::pulses(t.dt_s));
        assert!(v.is_empty(), "{}: {}", g.name, v[0]);
        for row in [t.rows[0], *t.rows.last().unwrap()] {
            for &i in &driven_joints() {
                assert!((row[i] - neutral[i]).abs() < 1e-4, "{} {}", g.name, JOINTS[i].name);
            }
        }
        // Legs hold the stance all along.
        for row in &t.rows {
            assert!((row[joint::LLEG_KNEE] - 40f64.to_radians()).abs() < 1e-4);
        }
    }
}

#[test]
fn recognised_gesture_hands_move_where_the_sign_says() {
    let lex = system_a_lexicon();
    let hand_z = |name: &str, side: Landmark| -> f64 {
        let im = imitate(lex.get(name).unwrap(), &ImitateOptions::default()).unwrap();
        let sim = simulate(&im.trajectory, 0.05).unwrap();
        sim.iter()
            .map(|f| mudra::robot::playback::standing_fk(&f.angles).point(side)[2])
            .fold(f64::MIN, f64::max)
    };
    let head = mudra::robot::playback::standing_fk(&neutral_pose(Stance::Walk)).point(Landmark::Head)[2];
    assert!(hand_z("ABOVE", Landmark::RightHand) > head, "ABOVE: right hand above the head");
    assert!(hand_z("ARISE", Landmark::LeftHand) > head && hand_z("ARISE", Landmark::RightHand) > head);
    assert!(hand_z("BELOW", Landmark::RightHand) < head);
    // ACROSS: the right hand sweeps from far right to the body's midline (the HOAP-2 cannot
    // adduct past 1 deg, so in front of the chest is as far across as it reaches).
    let im = imitate(lex.get("ACROSS").unwrap(), &ImitateOptions::default()).unwrap();
    let max_y = im
        .trajectory
        .rows
        .iter()
        .step_by(50)
        .map(|q| forward_kinematics(q, &Pose::IDENTITY).point(Landmark::RightHand)[1])
        .fold(f64::MIN, f64::max);
    let min_y = im
        .trajectory
        .rows
        .iter()
        .step_by(50)
        .map(|q| forward_kinematics(q, &Pose::IDENTITY).point(Landmark::RightHand)[1])
        .fold(f64::MAX, f64::min);
    assert!(max_y > -0.02 && min_y < -0.25, "ACROSS right hand sweeps y {min_y} .. {max_y}");
}

#[test]
fn mimic_to_dir_writes_a_playable_csv_and_a_small_animated_gif() {
    let lex = system_a_lexicon();
    let dir = tempfile::tempdir().unwrap();
    let out = mimic_to_dir(lex.get("ABOVE").unwrap(), dir.path(), &ImitateOptions::default()).unwrap();
    assert_eq!(out.csv, dir.path().join("ABOVE.csv"));
    let file = MotionFile::read(&out.csv).unwrap();
    assert_eq!(file.rows.len(), out.rows);
    let bytes = std::fs::read(&out.gif).unwrap();
    assert_eq!(bytes.len(), out.gif_summary.bytes);
    assert!(bytes.len() < 400_000, "GIF is {} bytes", bytes.len());
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(&bytes[..]).unwrap();
    assert_eq!((dec.width(), dec.height()), (480, 270));
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, out.gif_summary.frames);
    // 20 fps over the whole motion.
    assert_eq!(frames, (file.rows.len() - 1).div_ceil(50) + 1);
}

#[test]
fn frames_differ_when_the_robot_moves() {
    let lex = system_a_lexicon();
    let im = imitate(lex.get("ARISE").unwrap(), &ImitateOptions::default()).unwrap();
    let mut r = mudra::robot::playback::Renderer::new(480, 270).unwrap();
    let sim = simulate(&im.trajectory, 0.05).unwrap();
    let a = r.render(&sim[0].angles, "ARISE", 0.0).to_vec();
    let b = r.render(&sim[sim.len() / 2].angles, "ARISE", 0.0).to_vec();
    let changed = a.chunks(4).zip(b.chunks(4)).filter(|(x, y)| x != y).count();
    assert!(changed > 1500, "only {changed} pixels changed");
    let (gif, _) = render_gif(&im.trajectory, "ARISE", &PlaybackOptions::default()).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
}

/// Every gesture of the built-in lexicon becomes a motion file that passes `motion check`
/// without clamping, starting and ending with the arms hanging.
#[test]
fn every_lexicon_gesture_passes_motion_check() {
    use mudra::lexicon::Lexicon;
    use mudra::robot::webots::check_file;
    let dir = tempfile::tempdir().unwrap();
    let lexicon = Lexicon::builtin();
    assert!(lexicon.gestures.len() >= 20);
    for g in &lexicon.gestures {
        let im = mudra::robot::imitate(g, &Default::default()).unwrap_or_else(|e| panic!("{}: {e}", g.name));
        let path = dir.path().join(format!("{}.csv", g.name));
        im.file.write(&path).unwrap();
        let check = check_file(&path).unwrap();
        assert!(check.violations.is_empty(), "{}: {:?}", g.name, check.violations.first());
        assert_eq!(check.rows, im.file.rows.len());
    }
}
