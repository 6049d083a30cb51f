//! The robot end of the pipeline: the Fujitsu HOAP-2 humanoid imitating a recognised gesture.
//!
//! - [`model`]: the 25-joint table from Webots' `Hoap2.proto` (names, links, axes, limits, motion
//!   file columns and pulse signs), built into the binary.
//! - [`kinematics`]: forward kinematics, every link's pose for a joint-angle vector.
//! - [`motion`]: keyframed clips with minimum-jerk interpolation, 1 ms rows, limit validation.
//! - [`retarget`]: lexicon gestures (degrees, human conventions) to HOAP-2 joint angles.
//! - `ik`: a seen fingertip path traced by the right hand (inverse kinematics), for gestures
//!   with no lexicon motion.
//! - [`copy`]: a person's arms copied frame by frame from the body tracker's 3-D landmarks
//!   (closed form, One Euro filter, limits), live or over a whole video.
//! - [`taught`]: a taught sign's own motion, the mean of its takes' copies in joint space.
//! - [`repertoire`]: what the robot signs back for a label: the model's taught motion, else the
//!   lexicon's; and the step from a recognised label to the robot's files
//!   ([`mimic_recognised`]), as `recognize --mimic` uses it.
//! - [`webots`]: the 27-field motion files the Webots HOAP-2 sample controller plays.
//! - [`playback`]: the controller emulated on the kinematic model, rendered as GIF and PNG.
//! - [`driver`]: a robot driven live, step by step, motion after motion (the same rows).
//! - `live` (feature `webots`): a running Webots HOAP-2 for the driver.
//! - [`imitate`](mod@imitate): all of it for one gesture, as `mudra mimic` uses it.

pub mod copy;
pub mod driver;
pub(crate) mod ik;
pub mod imitate;
pub mod kinematics;
#[cfg(feature = "webots")]
pub mod live;
pub mod model;
pub mod motion;
pub mod playback;
pub mod repertoire;
pub mod retarget;
pub mod taught;
pub mod webots;

pub use imitate::{ImitateOptions, Imitation, MimicOutput, imitate, imitate_traced, mimic_to_dir};
pub use model::{Angles, JOINT_COUNT, JOINTS, Joint};
pub use motion::{Clip, Trajectory, Violation};
pub use repertoire::{Mimicked, MotionSource, Repertoire, mimic_recognised};
pub use webots::MotionFile;
