//! A running Webots HOAP-2 as [`Actuators`] (feature `webots`): the robot's `controller` field
//! must be `<extern>`, and `WEBOTS_CONTROLLER_URL` (e.g. `tcp://HOST:PORT/HOAP2` or
//! `ipc://1234/HOAP2`) tells this process where it is. [`super::driver::Driver`] plays the
//! motions on it as `hoap2.c` plays a file.
//!
//! Untested against a live simulator (Webots cannot be installed here); the rows it sends are the
//! ones the motion-file and driver tests check.

use super::driver::{Actuators, CONTROL_STEP_MS, Driver};
use super::model::{Angles, JOINTS, driven_joints};
use crate::{Error, Result};

/// The HOAP-2 of a running Webots, connected as its extern controller.
pub struct WebotsHoap2 {
    motors: Vec<(usize, webots::Motor)>,
    // Dropped last: its drop runs wb_robot_cleanup.
    _robot: webots::Robot,
}

impl WebotsHoap2 {
    /// Connects to the robot named by `WEBOTS_CONTROLLER_URL`; an error that says what to set
    /// when it is not set.
    pub fn connect() -> Result<WebotsHoap2> {
        if std::env::var_os("WEBOTS_CONTROLLER_URL").is_none() {
            return Err(Error::config(
                "WEBOTS_CONTROLLER_URL is not set; start Webots with the HOAP-2's controller field set \
                 to <extern> and set WEBOTS_CONTROLLER_URL=tcp://HOST:PORT/ROBOT_NAME (or \
                 ipc://PORT/ROBOT_NAME on this machine)",
            ));
        }
        // `default()` runs wb_robot_init (connects to Webots); the unit literal would not.
        #[allow(clippy::default_constructed_unit_structs)]
        let robot = webots::Robot::default();
        let motors = driven_joints().iter().map(|&i| (i, webots::Robot::get_motor(JOINTS[i].name))).collect();
        Ok(WebotsHoap2 { motors, _robot: robot })
    }
}

impl Actuators for WebotsHoap2 {
    fn set_targets(&mut self, row: &Angles) {
        for (i, m) in &self.motors {
            m.set_position(row[*i]);
        }
    }

    fn step(&mut self, step_ms: i32) -> bool {
        webots::Robot::step(step_ms) != -1
    }

    fn paces(&self) -> bool {
        true
    }
}

/// A driver of the running Webots HOAP-2 at the sample controller's 50 ms control step.
pub fn drive_webots() -> Result<Driver> {
    Driver::spawn(WebotsHoap2::connect, CONTROL_STEP_MS)
}
