//! One connection's robot copying the person's arms ([`crate::live::copy`]): on at the page's
//! word (the Live page asks for it where the body models are installed; the Teach page does not). Every frame is offered before the
//! engine sees it, and each frame's report carries the newest pose the copy has made.

use super::protocol::RobotPose;
use super::robot::pose_points;
use crate::frame::RgbFrame;
use crate::live::copy::{CopyFeed, LiveCopy};
use crate::robot::copy::CopyOptions;
use crate::track::holistic::HolisticModels;
use crate::{Error, Result};

/// The copy of one connection.
pub struct Copying {
    available: bool,
    on: bool,
    // The copying thread, started at the first frame; a new frame size starts it afresh.
    live: Option<(LiveCopy, CopyFeed, (usize, usize))>,
    last: Option<RobotPose>,
}

impl Copying {
    /// Off until asked for.
    pub fn new() -> Copying {
        let available = HolisticModels::locate().is_ok();
        Copying { available, on: false, live: None, last: None }
    }

    /// True when the body models are installed.
    pub fn available(&self) -> bool {
        self.available
    }

    /// True while the robot copies.
    pub fn on(&self) -> bool {
        self.on
    }

    /// Copies from now on, or stops; refused without the body models.
    pub fn set(&mut self, on: bool) -> Result<()> {
        if on && !self.available {
            return Err(Error::MissingProgram(
                "the robot cannot copy your arms: the body models are not installed (run scripts/fetch-models.sh)"
                    .into(),
            ));
        }
        self.on = on;
        if !on {
            self.stop();
        }
        Ok(())
    }

    fn stop(&mut self) {
        if let Some((live, feed, _)) = self.live.take() {
            drop(feed);
            live.finish();
        }
        self.last = None;
    }

    /// Offers the frame taken at `t` (s) to the copy, starting it if needed.
    pub fn offer(&mut self, frame: &RgbFrame, t: f64) -> Result<()> {
        if !self.on {
            return Ok(());
        }
        let size = (frame.width, frame.height);
        if self.live.as_ref().is_some_and(|(_, _, s)| *s != size) {
            self.stop();
        }
        if self.live.is_none() {
            let (live, feed) = LiveCopy::spawn(CopyOptions::default())?;
            self.live = Some((live, feed, size));
        }
        if let Some((_, feed, _)) = self.live.as_mut() {
            feed.offer(frame, t);
        }
        Ok(())
    }

    /// The newest pose made, if the robot copies.
    pub fn latest(&mut self) -> Option<RobotPose> {
        let (live, _, _) = self.live.as_mut()?;
        if let Some(p) = live.poll().pop() {
            self.last = Some(RobotPose {
                t: p.step.t,
                seen: p.seen,
                points: pose_points(&p.step.angles),
                delay_ms: p.delay_ms,
            });
        }
        self.last.clone()
    }
}

impl Default for Copying {
    fn default() -> Self {
        Copying::new()
    }
}
