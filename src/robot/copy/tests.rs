use super::fidelity::compare;
use super::*;
use crate::robot::imitate::{ImitateOptions, imitate_copied};
use crate::robot::model::joint;
use crate::util::vec3::unit;

/// A person's arm: pitch-like swing `a` (0 hanging, pi/2 forward) and elbow flexion `e`.
fn arm(a: f64, e: f64, lateral: f64) -> ArmDirections {
    let upper = unit([a.sin(), lateral, -a.cos()]).unwrap();
    let b = a + e;
    let fore = unit([b.sin(), lateral, -b.cos()]).unwrap();
    ArmDirections { upper, fore }
}

fn unfiltered() -> CopyOptions {
    CopyOptions { filter: OneEuroParams::OFF, ..CopyOptions::default() }
}

#[test]
fn a_slow_movement_is_copied_exactly_by_the_mirror() {
    let fps = 30.0;
    // The person's right arm swings forward and bends; the left hangs still.
    let frames: Vec<Option<SeenArms>> = (0..90)
        .map(|k| {
            let s = k as f64 / 90.0;
            Some(SeenArms {
                left: Some(arm(0.1, 0.2, 0.1)),
                right: Some(arm(0.3 + 0.8 * s, 0.2 + 0.9 * s, -0.1)),
            })
        })
        .collect();
    let copied = copy_bodies("swing", &frames, fps, &unfiltered()).unwrap();
    let seen: Vec<SeenArms> = frames.iter().map(|f| f.unwrap()).collect();
    // The first half second brings the arms from neutral; after it the robot is where the person is.
    let fid = compare(&copied.steps, &seen, Mapping::Mirror, 15);
    assert!(fid.upper_deg.p95 < 1e-6 && fid.flexion_deg.p95 < 1e-6, "{fid:?}");
    // Mirror: the person's right arm moved the robot's LEFT arm.
    let last = copied.steps.last().unwrap().angles;
    let first = copied.steps[20].angles;
    assert!((last[joint::LARM_ELBOW] - first[joint::LARM_ELBOW]).abs() > 0.5);
    assert!((last[joint::RARM_ELBOW] - first[joint::RARM_ELBOW]).abs() < 1e-9);
    // Side for side, the right moves the right.
    let side =
        copy_bodies("swing", &frames, fps, &CopyOptions { mapping: Mapping::Anatomical, ..unfiltered() })
            .unwrap();
    let last = side.steps.last().unwrap().angles;
    assert!((last[joint::RARM_ELBOW] - side.steps[20].angles[joint::RARM_ELBOW]).abs() > 0.5);
}

#[test]
fn a_jump_is_followed_no_faster_than_the_speed_limit_and_the_file_passes_the_check() {
    let fps = 30.0;
    let frames: Vec<Option<SeenArms>> = (0..60)
        .map(|k| {
            let a = if k < 30 { 0.0 } else { 2.5 };
            Some(SeenArms { left: Some(arm(a, 0.0, 0.05)), right: Some(arm(a, 1.5, -0.05)) })
        })
        .collect();
    let opts = unfiltered();
    let copied = copy_bodies("jump", &frames, fps, &opts).unwrap();
    let cap = opts.velocity_fraction * MAX_VELOCITY;
    for w in copied.steps.windows(2) {
        let dt = w[1].t - w[0].t;
        for i in 0..w[0].angles.len() {
            assert!((w[1].angles[i] - w[0].angles[i]).abs() <= cap * dt + 1e-12);
        }
    }
    let im = imitate_copied("jump", copied.retargeted, &ImitateOptions::default()).unwrap();
    assert!(im.trajectory.rows.len() > 2000);
}

#[test]
fn with_no_body_the_pose_is_held_then_goes_back_to_neutral_without_a_jump() {
    let opts = unfiltered();
    let mut c = Copier::new(opts).unwrap();
    let raised = SeenArms { left: Some(arm(2.0, 0.5, 0.1)), right: Some(arm(2.0, 0.5, -0.1)) };
    let mut t = 0.0;
    for _ in 0..30 {
        c.push_arms(t, raised).unwrap();
        t += 1.0 / 30.0;
    }
    let held = *c.pose();
    // Lost: held for hold_s.
    let lost_at = t;
    let mut last = held;
    let mut back = None;
    for _ in 0..120 {
        let s = c.push_arms(t, SeenArms::default()).unwrap();
        if t - lost_at < opts.hold_s - 0.04 {
            assert_eq!(s.angles, held, "held at {t}");
        }
        for (a, b) in s.angles.iter().zip(&last) {
            assert!((a - b).abs() <= opts.return_speed / 30.0 + 1e-12, "no jump");
        }
        last = s.angles;
        if back.is_none() && s.angles == *c.neutral() {
            back = Some(t);
        }
        t += 1.0 / 30.0;
    }
    assert!(back.is_some(), "back to neutral");
    // A frame time that does not advance is refused, not divided by.
    assert!(c.push_arms(t - 1.0, raised).is_err());
}

#[test]
fn the_tracker_s_world_landmarks_are_read_in_the_body_frame() {
    use crate::track::body::{BodyFrame, POSE_LANDMARKS};
    // MediaPipe's axes: x right, y down, z away. The person's left shoulder is on the image's right.
    let mut world = vec![[0.0f32; 3]; POSE_LANDMARKS];
    world[pose::LEFT_SHOULDER] = [0.2, -0.5, 0.0];
    world[pose::RIGHT_SHOULDER] = [-0.2, -0.5, 0.0];
    world[pose::LEFT_ELBOW] = [0.2, -0.2, 0.0];
    world[pose::RIGHT_ELBOW] = [-0.2, -0.2, 0.0];
    // The left forearm points at the camera (z toward the camera is negative).
    world[pose::LEFT_WRIST] = [0.2, -0.2, -0.25];
    world[pose::RIGHT_WRIST] = [-0.2, 0.05, 0.0];
    world[pose::LEFT_HIP] = [0.1, 0.0, 0.0];
    world[pose::RIGHT_HIP] = [-0.1, 0.0, 0.0];
    let frame = BodyFrame {
        pose: vec![[0.0; 2]; POSE_LANDMARKS],
        visibility: vec![1.0; POSE_LANDMARKS],
        pose_world: world,
        ..BodyFrame::default()
    };
    let arms = body_points(&frame, 0.5).unwrap().arms().unwrap();
    let l = arms.left.unwrap();
    assert!(crate::util::vec3::angle(l.upper, [0.0, 0.0, -1.0]) < 1e-6);
    assert!(crate::util::vec3::angle(l.fore, [1.0, 0.0, 0.0]) < 1e-6);
    // An elbow the pose cannot see leaves its arm out.
    let mut hidden = frame.clone();
    hidden.visibility[pose::RIGHT_ELBOW] = 0.1;
    let arms = body_points(&hidden, 0.5).unwrap().arms().unwrap();
    assert!(arms.right.is_none() && arms.left.is_some());
    assert!(body_points(&BodyFrame::default(), 0.5).is_none());
}

#[test]
fn bad_settings_and_empty_videos_are_refused() {
    assert!(Copier::new(CopyOptions { velocity_fraction: 0.0, ..CopyOptions::default() }).is_err());
    assert!(copy_bodies("x", &[], 30.0, &CopyOptions::default()).is_err());
    assert!(copy_bodies("x", &[None], f64::NAN, &CopyOptions::default()).is_err());
    // A video where no body was ever seen stays neutral and still makes a valid motion.
    let c = copy_bodies("x", &[None; 10], 30.0, &CopyOptions::default()).unwrap();
    assert!(c.steps.iter().all(|s| s.angles == neutral_pose(Stance::Walk)));
}
