//! A robot driven live, one control step at a time, as the Webots HOAP-2 sample controller plays
//! a motion file: every step the driven joints get the row at the end of that step as position
//! target, and after the last row the pose is held. Motions offered while one plays wait in a
//! short queue (beyond it they are skipped and counted), so the robot answers gestures in order
//! and never falls minutes behind the person.
//!
//! The robot is behind the small [`Actuators`] trait: a running Webots (`live`, feature
//! `webots`) in use, a recorder in the tests.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TryRecvError, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use super::model::Angles;
use super::motion::Trajectory;
use crate::{Error, Result};

/// The control step of the HOAP-2 sample controller (ms).
pub const CONTROL_STEP_MS: i32 = 50;

/// Motions waiting behind the one under way; beyond this the newest is skipped.
const QUEUE: usize = 4;

/// A robot that takes position targets and advances in control steps.
pub trait Actuators {
    /// Sets the position target (rad) of every driven joint from `row`.
    fn set_targets(&mut self, row: &Angles);
    /// Advances one control step of `step_ms` milliseconds; false when the robot is gone (Webots
    /// quit or the connection broke).
    fn step(&mut self, step_ms: i32) -> bool;
    /// True when [`step`](Self::step) itself takes the step's time, as a simulator does. For a
    /// robot that steps at once (a recorder), the driver waits out the idle steps itself.
    fn paces(&self) -> bool {
        false
    }
}

/// Which row to send at each control step: the queued motions one after the other, each sampled
/// at the end of every step, then the last pose held.
#[derive(Debug)]
pub struct Player {
    step_ms: i32,
    queue: VecDeque<Trajectory>,
    /// The motion under way and the index of its next step.
    current: Option<(Trajectory, usize)>,
    hold: Option<Angles>,
    played: usize,
}

impl Player {
    /// A player with a control step of `step_ms` (> 0) milliseconds.
    pub fn new(step_ms: i32) -> Player {
        Player { step_ms: step_ms.max(1), queue: VecDeque::new(), current: None, hold: None, played: 0 }
    }

    /// Queues `traj` (ignored when it has no rows).
    pub fn push(&mut self, traj: Trajectory) {
        if !traj.rows.is_empty() {
            self.queue.push_back(traj);
        }
    }

    /// True while a motion plays or waits.
    pub fn busy(&self) -> bool {
        self.current.is_some() || !self.queue.is_empty()
    }

    /// Motions played to their last row.
    pub fn played(&self) -> usize {
        self.played
    }

    /// The row for the next control step: the motion's row at the end of the step, the held pose
    /// when no motion plays, `None` before any motion has been played.
    pub fn next_row(&mut self) -> Option<Angles> {
        if self.current.is_none() {
            self.current = self.queue.pop_front().map(|t| (t, 1));
        }
        let Some((traj, k)) = self.current.as_mut() else { return self.hold };
        let n = traj.rows.len();
        let per_step = ((self.step_ms as f64 / 1000.0) / traj.dt_s).round().max(1.0) as usize;
        // Step k ends at row k * per_step; the last step ends on the last row.
        let at = (*k * per_step).min(n - 1);
        let row = traj.rows[at];
        *k += 1;
        if at == n - 1 {
            self.current = None;
            self.played += 1;
        }
        self.hold = Some(row);
        Some(row)
    }
}

/// What a driver did, once it has finished.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct DriveReport {
    /// Motions played to their end.
    pub played: usize,
    /// Motions skipped because the queue was full.
    pub skipped: usize,
    /// Control steps taken.
    pub steps: usize,
    /// True when the robot went away (Webots quit) before the end.
    pub lost: bool,
}

/// A robot driven on its own thread: it steps all the time (a synchronous simulator waits for its
/// controller), playing each offered motion in turn and holding the last pose between them.
pub struct Driver {
    tx: Option<SyncSender<Trajectory>>,
    thread: Option<JoinHandle<DriveReport>>,
    skipped: usize,
}

impl Driver {
    /// Starts the driver thread; `connect` runs on it (a Webots controller belongs to the thread
    /// that initialised it) and its error, if any, is returned here.
    pub fn spawn<A, F>(connect: F, step_ms: i32) -> Result<Driver>
    where
        A: Actuators,
        F: FnOnce() -> Result<A> + Send + 'static,
    {
        if step_ms <= 0 {
            return Err(Error::config(format!("the control step must be positive, not {step_ms} ms")));
        }
        let (tx, rx) = sync_channel::<Trajectory>(QUEUE);
        let (ready_tx, ready_rx) = sync_channel::<Result<()>>(1);
        let thread = std::thread::Builder::new()
            .name("mudra-robot".into())
            .spawn(move || match connect() {
                Ok(robot) => {
                    let _ = ready_tx.send(Ok(()));
                    drive(robot, &rx, step_ms)
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    DriveReport::default()
                }
            })
            .map_err(|e| Error::data(format!("cannot start the robot thread: {e}")))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Driver { tx: Some(tx), thread: Some(thread), skipped: 0 }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => {
                let _ = thread.join();
                Err(Error::data("the robot thread stopped before it connected"))
            }
        }
    }

    /// Offers `traj` to the robot; false (and counted) when the queue is full or the robot is
    /// gone.
    pub fn offer(&mut self, traj: Trajectory) -> bool {
        let Some(tx) = self.tx.as_ref() else { return false };
        match tx.try_send(traj) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                self.skipped += 1;
                false
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }

    /// Lets the robot play what it was offered to the end, then stops it and reports.
    pub fn finish(mut self) -> DriveReport {
        self.tx = None;
        let mut r = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            _ => DriveReport { lost: true, ..DriveReport::default() },
        };
        r.skipped += self.skipped;
        r
    }
}

/// The driver thread: one control step after the other until the offers end and the last
/// motion is played, or the robot goes away. Motions wait in the channel, whose capacity is the
/// queue; the player takes the next one when the last has ended.
fn drive<A: Actuators>(mut robot: A, rx: &Receiver<Trajectory>, step_ms: i32) -> DriveReport {
    let mut player = Player::new(step_ms);
    let (mut steps, mut open) = (0, true);
    let lost = loop {
        if open && !player.busy() {
            match rx.try_recv() {
                Ok(t) => player.push(t),
                Err(TryRecvError::Empty) => {}
                Err(TryRecvError::Disconnected) => open = false,
            }
        }
        if !open && !player.busy() {
            break false;
        }
        if let Some(row) = player.next_row() {
            robot.set_targets(&row);
        }
        if !robot.step(step_ms) {
            break true;
        }
        steps += 1;
        // A robot that steps at once would spin while idle; wait for an offer instead.
        if open && !player.busy() && !robot.paces() {
            match rx.recv_timeout(Duration::from_millis(step_ms as u64)) {
                Ok(t) => player.push(t),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => open = false,
            }
        }
    };
    DriveReport { played: player.played(), skipped: 0, steps, lost }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A motion of `n` 1 ms rows whose first angle is the row index.
    fn ramp(n: usize, base: f64) -> Trajectory {
        let rows = (0..n)
            .map(|k| {
                let mut a = [0.0; super::super::model::JOINT_COUNT];
                a[0] = base + k as f64;
                a
            })
            .collect();
        Trajectory { dt_s: 0.001, rows }
    }

    /// The first angle of every step's targets (`None` for a step with none).
    type Sent = Arc<Mutex<Vec<Option<f64>>>>;

    /// Records what each step was sent.
    struct Recorder {
        sent: Sent,
        pending: Option<f64>,
        steps_left: usize,
        sleep: Duration,
    }

    impl Actuators for Recorder {
        fn set_targets(&mut self, row: &Angles) {
            self.pending = Some(row[0]);
        }
        fn step(&mut self, _: i32) -> bool {
            std::thread::sleep(self.sleep);
            self.sent.lock().unwrap().push(self.pending.take());
            self.steps_left = self.steps_left.saturating_sub(1);
            self.steps_left > 0
        }
    }

    fn recorder(steps: usize, sleep_ms: u64) -> (Sent, impl FnOnce() -> Result<Recorder>) {
        let sent = Arc::new(Mutex::new(Vec::new()));
        let s = sent.clone();
        (sent, move || {
            Ok(Recorder { sent: s, pending: None, steps_left: steps, sleep: Duration::from_millis(sleep_ms) })
        })
    }

    #[test]
    fn each_step_gets_the_row_at_its_end_then_the_last_pose_is_held() {
        let mut p = Player::new(50);
        assert_eq!(p.next_row(), None, "nothing to send before the first motion");
        p.push(ramp(120, 0.0));
        p.push(ramp(0, 0.0));
        p.push(ramp(60, 1000.0));
        let firsts: Vec<f64> = (0..7).map(|_| p.next_row().unwrap()[0]).collect();
        // 120 rows: steps end on rows 50, 100 and the last (119); 60 rows: 50 and 59.
        assert_eq!(firsts, [50.0, 100.0, 119.0, 1050.0, 1059.0, 1059.0, 1059.0]);
        assert_eq!(p.played(), 2);
        assert!(!p.busy());
    }

    #[test]
    fn the_driver_plays_every_offered_motion_in_order_and_then_stops() {
        let (sent, connect) = recorder(usize::MAX, 0);
        let mut d = Driver::spawn(connect, 50).unwrap();
        assert!(d.offer(ramp(120, 0.0)));
        assert!(d.offer(ramp(60, 1000.0)));
        let r = d.finish();
        assert_eq!((r.played, r.skipped, r.lost), (2, 0, false), "{r:?}");
        let played: Vec<f64> = sent.lock().unwrap().iter().flatten().copied().collect();
        // Idle steps (holding the pose) may come between the two motions, never inside one.
        let mut distinct = played.clone();
        distinct.dedup();
        assert_eq!(distinct, [50.0, 100.0, 119.0, 1050.0, 1059.0]);
        assert_eq!(r.steps, sent.lock().unwrap().len());
    }

    #[test]
    fn motions_beyond_the_queue_are_skipped_and_counted() {
        let (_, connect) = recorder(usize::MAX, 5);
        let mut d = Driver::spawn(connect, 50).unwrap();
        let accepted = (0..20).filter(|_| d.offer(ramp(200, 0.0))).count();
        let r = d.finish();
        assert!(r.skipped >= 1, "{r:?}");
        assert_eq!((r.played, r.played + r.skipped), (accepted, 20), "{r:?}");
    }

    #[test]
    fn a_robot_that_goes_away_ends_the_drive_and_a_failed_connection_is_an_error() {
        let (_, connect) = recorder(2, 0);
        let mut d = Driver::spawn(connect, 50).unwrap();
        d.offer(ramp(1000, 0.0));
        let r = d.finish();
        assert!(r.lost && r.steps == 1 && r.played == 0, "{r:?}");
        let e = Driver::spawn(|| -> Result<Recorder> { Err(Error::config("no simulator here")) }, 50);
        assert!(e.err().unwrap().to_string().contains("no simulator here"));
    }
}
