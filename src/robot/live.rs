//! Driving a running Webots HOAP-2 (feature `webots`): the robot's `controller` field must be
//! `<extern>`, and `WEBOTS_CONTROLLER_URL` (e.g. `tcp://HOST:PORT/HOAP2` or `ipc://1234/HOAP2`)
//! tells this process where it is. The motion is played as `hoap2.c` plays a file: every control
//! step the driven motors get the row at the end of the step as position target.
//!
//! Untested against a live simulator (Webots cannot be installed here); the rows it sends are the
//! ones the motion-file tests check.

use super::model::{JOINTS, driven_joints};
use super::motion::Trajectory;
use crate::{Error, Result};

/// Plays `traj` on the extern-controlled robot, one control step of `step_ms` milliseconds (a
/// multiple of the world's basic time step) at a time, then holds the last pose. Returns the
/// number of steps played; stops early, without error, if Webots quits.
pub fn play(traj: &Trajectory, step_ms: i32) -> Result<usize> {
    if std::env::var_os("WEBOTS_CONTROLLER_URL").is_none() {
        return Err(Error::config(
            "WEBOTS_CONTROLLER_URL is not set; start Webots with the HOAP-2 controller set to \
             <extern> and set WEBOTS_CONTROLLER_URL=tcp://HOST:PORT/ROBOT_NAME",
        ));
    }
    if traj.rows.is_empty() || step_ms <= 0 {
        return Err(Error::config("nothing to play: the motion has no rows or the step is not positive"));
    }
    // `default()` runs wb_robot_init (connects to Webots); the unit literal would not.
    #[allow(clippy::default_constructed_unit_structs)]
    let _robot = webots::Robot::default();
    let motors: Vec<(usize, webots::Motor)> =
        driven_joints().iter().map(|&i| (i, webots::Robot::get_motor(JOINTS[i].name))).collect();
    let rows_per_step = ((step_ms as f64 / 1000.0) / traj.dt_s).round().max(1.0) as usize;
    let n = traj.rows.len();
    let mut steps = 0;
    let mut k = 0;
    loop {
        let row = &traj.rows[(k * rows_per_step).min(n - 1)];
        for (i, m) in &motors {
            m.set_position(row[*i]);
        }
        if webots::Robot::step(step_ms) == -1 {
            break;
        }
        steps += 1;
        if k * rows_per_step >= n - 1 {
            break;
        }
        k += 1;
    }
    Ok(steps)
}
