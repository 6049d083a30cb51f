use super::*;
use crate::robot::kinematics::Landmark;
use crate::robot::model::{JOINT_COUNT, joint};

#[test]
fn controller_applies_the_last_row_of_each_step_at_most_5_rad_s() {
    let mut rows = vec![[0.0; JOINT_COUNT]; 201];
    for row in rows.iter_mut().skip(1) {
        row[joint::LARM_SHOULDER_PITCH] = 1.0;
    }
    let sim = simulate(&Trajectory { dt_s: 0.001, rows }, 0.05).unwrap();
    assert_eq!(sim.len(), 5);
    let p: Vec<f64> = sim.iter().map(|f| f.angles[joint::LARM_SHOULDER_PITCH]).collect();
    // 5 rad/s x 50 ms = 0.25 rad a step.
    for (k, want) in [0.0, 0.25, 0.5, 0.75, 1.0].iter().enumerate() {
        assert!((p[k] - want).abs() < 1e-12, "{p:?}");
    }
    assert!((sim[4].time_s - 0.2).abs() < 1e-12);
    assert!(simulate(&Trajectory { dt_s: 0.001, rows: vec![] }, 0.05).is_err());
}

#[test]
fn standing_pose_rests_on_the_floor_and_bad_angles_do_not_panic() {
    let fk = standing_fk(&crate::robot::model::walk_standing_pose());
    let z = fk.point(Landmark::LeftSole)[2].min(fk.point(Landmark::RightSole)[2]);
    assert!(z.abs() < 1e-12);
    let mut r = Renderer::new(320, 180).unwrap();
    let mut q = [0.0; JOINT_COUNT];
    q[joint::LARM_ELBOW] = f64::NAN;
    q[joint::RARM_ELBOW] = f64::INFINITY;
    assert_eq!(r.render(&q, "X", f64::NAN).len(), 320 * 180 * 4);
    assert!(Renderer::new(0, 10).is_err());
}
