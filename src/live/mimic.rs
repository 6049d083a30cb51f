//! The HOAP-2 answering each recognised gesture as it happens: `DIR/<GESTURE>.csv` (the Webots
//! motion file) and, if asked, `DIR/<GESTURE>.gif` (its playback), written atomically, and the
//! motion played on a live robot ([`Driver`]) if one is given, all on a worker thread so that
//! rendering never holds up the stream. A sign is imitated with the motion its model was taught
//! or else the lexicon's ([`Repertoire`]); a gesture with neither (a pointing model's `circlecc`, `up`) is traced
//! with the right hand along its seen fingertip path (`crate::robot::ik`). A gesture
//! recognised again overwrites its files: with the same motion for a sign, with the new take's
//! path for a traced one.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use super::event::SeenPath;
use crate::robot::driver::{DriveReport, Driver};
use crate::robot::playback::write_gif;
use crate::robot::{ImitateOptions, Repertoire, imitate_traced};
use crate::{Error, Result};

/// Gestures waiting to be written; beyond this the newest is skipped (and counted).
const QUEUE: usize = 16;

/// Where an imitation goes.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct MimicFiles {
    /// The Webots motion file, when files are written.
    pub csv: Option<PathBuf>,
    /// The playback, when asked for.
    pub gif: Option<PathBuf>,
    /// True when the motion is also offered to the live robot.
    pub robot: bool,
    /// True when the motion traces the seen fingertip path (the gesture is no lexicon sign).
    pub traced: bool,
}

/// What the worker did, once it has finished.
#[derive(Debug, Default)]
pub struct MimicReport {
    /// Imitations made (written to files, offered to the robot).
    pub written: usize,
    /// Imitations skipped because the queue was full.
    pub skipped: usize,
    /// Failures, one message each.
    pub errors: Vec<String>,
    /// What the live robot did, when there was one.
    pub robot: Option<DriveReport>,
}

/// One imitation to write.
enum Job {
    /// A sign the robot has a motion for (taught, or the lexicon's), by its name.
    Sign(String),
    /// A gesture traced along its seen path.
    Trace(String, SeenPath),
}

/// Where the imitations go: files, a live robot, or both.
pub struct MimicTargets {
    /// The folder of the motion files (`None`: no files).
    pub dir: Option<PathBuf>,
    /// Also render each playback as a GIF beside its motion file.
    pub gif: bool,
    /// The live robot that plays each motion.
    pub robot: Option<Driver>,
}

/// What the worker thread hands back when it ends.
type Done = (usize, Vec<String>, Option<DriveReport>);

/// A worker that writes imitations for recognised labels.
pub struct MimicWorker {
    dir: Option<PathBuf>,
    gif: bool,
    robot: bool,
    repertoire: Repertoire,
    tx: Option<SyncSender<Job>>,
    thread: Option<JoinHandle<Done>>,
    skipped: usize,
}

impl MimicWorker {
    /// Writes each imitation to `dir` (created if needed), with its playback if `gif`.
    pub fn spawn(dir: &Path, gif: bool, repertoire: Repertoire) -> Result<MimicWorker> {
        MimicWorker::to(MimicTargets { dir: Some(dir.to_path_buf()), gif, robot: None }, repertoire)
    }

    /// Starts the worker for `targets` (its folder created if needed), signing back what
    /// `repertoire` knows.
    pub fn to(targets: MimicTargets, repertoire: Repertoire) -> Result<MimicWorker> {
        let MimicTargets { dir, gif, robot } = targets;
        if let Some(d) = &dir {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
        }
        let gif = gif && dir.is_some();
        let has_robot = robot.is_some();
        let (tx, rx) = sync_channel::<Job>(QUEUE);
        let (d, rep) = (dir.clone(), repertoire.clone());
        let thread = std::thread::Builder::new()
            .name("mudra-mimic".into())
            .spawn(move || work(&rx, d.as_deref(), gif, robot, &rep))
            .map_err(|e| Error::data(format!("cannot start the imitation thread: {e}")))?;
        Ok(MimicWorker {
            dir,
            gif,
            robot: has_robot,
            repertoire,
            tx: Some(tx),
            thread: Some(thread),
            skipped: 0,
        })
    }

    /// Queues the imitation of `label` and says where it will be written: its taught or
    /// lexicon motion, or, for a label the robot has no motion for, the right hand tracing
    /// `path`. `None` when the label is no sign and no path was seen, or is not a usable file
    /// name.
    pub fn imitate(&mut self, label: &str, path: Option<&SeenPath>) -> Option<MimicFiles> {
        let job = match self.repertoire.source(label) {
            Some((_, name)) => Job::Sign(name),
            None => Job::Trace(label.to_string(), path?.clone()),
        };
        let (Job::Sign(name) | Job::Trace(name, _)) = &job;
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return None;
        }
        let files = MimicFiles {
            csv: self.dir.as_ref().map(|d| d.join(format!("{name}.csv"))),
            gif: self.dir.as_ref().filter(|_| self.gif).map(|d| d.join(format!("{name}.gif"))),
            robot: self.robot,
            traced: matches!(job, Job::Trace(..)),
        };
        match self.tx.as_ref()?.try_send(job) {
            Ok(()) => Some(files),
            Err(TrySendError::Full(_)) => {
                self.skipped += 1;
                None
            }
            Err(TrySendError::Disconnected(_)) => None,
        }
    }

    /// Waits for the queued imitations and reports.
    pub fn finish(mut self) -> MimicReport {
        self.tx = None;
        let (written, errors, robot) = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => (0, vec!["the imitation thread panicked".into()], None),
            None => (0, Vec::new(), None),
        };
        MimicReport { written, skipped: self.skipped, errors, robot }
    }
}

fn work(
    rx: &Receiver<Job>,
    dir: Option<&Path>,
    gif: bool,
    mut robot: Option<Driver>,
    repertoire: &Repertoire,
) -> Done {
    let (mut written, mut errors) = (0, Vec::new());
    let opts = ImitateOptions::default();
    for job in rx {
        let (name, im) = match &job {
            Job::Sign(name) => match repertoire.imitate(name, &opts) {
                Some(im) => (name, im),
                None => continue,
            },
            Job::Trace(name, path) => (name, imitate_traced(name, &path.points, path.fps, &opts)),
        };
        let done = im.and_then(|im| {
            if let Some(r) = robot.as_mut() {
                // The robot first: it answers while the files are written.
                r.offer(im.trajectory.clone());
            }
            if let Some(dir) = dir {
                im.file.write(&dir.join(format!("{name}.csv")))?;
                if gif {
                    write_gif(&dir.join(format!("{name}.gif")), &im.trajectory, name, &opts.playback)?;
                }
            }
            Ok(())
        });
        match done {
            Ok(()) => written += 1,
            Err(e) => errors.push(format!("{name}: {e}")),
        }
    }
    (written, errors, robot.map(Driver::finish))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::Lexicon;
    use crate::robot::imitate;

    #[test]
    fn writes_lexicon_gestures_traces_seen_paths_and_skips_others() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("robot");
        let mut w = MimicWorker::spawn(&dir, false, Repertoire::builtin()).unwrap();
        let path = SeenPath { fps: 30.0, points: (0..20).map(|k| [0.5, 0.8 - 0.03 * k as f64]).collect() };
        let files = w.imitate("ABOVE", Some(&path)).unwrap();
        assert_eq!(
            files,
            MimicFiles { csv: Some(dir.join("ABOVE.csv")), gif: None, robot: false, traced: false }
        );
        assert!(w.imitate("HELLO", None).is_none());
        assert!(w.imitate("../ABOVE", None).is_none());
        assert!(w.imitate("../up", Some(&path)).is_none());
        let up = w.imitate("up", Some(&path)).unwrap();
        assert_eq!(up, MimicFiles { csv: Some(dir.join("up.csv")), gif: None, robot: false, traced: true });
        // A path too short to trace is an error of the worker, not a panic.
        let one = SeenPath { fps: 30.0, points: vec![[0.5, 0.5]] };
        assert!(w.imitate("dot", Some(&one)).is_some());
        let r = w.finish();
        assert_eq!((r.written, r.skipped, r.errors.len()), (2, 0, 1), "{:?}", r.errors);
        assert!(r.errors[0].starts_with("dot: "));
        for f in ["ABOVE.csv", "up.csv"] {
            let text = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(text.lines().count() > 100);
        }
        assert!(!dir.join("ABOVE.gif").exists() && !dir.join("dot.csv").exists());
    }

    /// A robot that steps at once and keeps every target.
    struct Recorder(std::sync::Arc<std::sync::Mutex<Vec<crate::robot::Angles>>>);

    impl crate::robot::driver::Actuators for Recorder {
        fn set_targets(&mut self, row: &crate::robot::Angles) {
            self.0.lock().unwrap().push(*row);
        }
        fn step(&mut self, _: i32) -> bool {
            true
        }
    }

    #[test]
    fn a_live_robot_plays_each_imitation_without_any_file() {
        let sent = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let s = sent.clone();
        let robot = Driver::spawn(move || Ok(Recorder(s)), 50).unwrap();
        let targets = MimicTargets { dir: None, gif: true, robot: Some(robot) };
        let mut w = MimicWorker::to(targets, Repertoire::builtin()).unwrap();
        let files = w.imitate("ABOVE", None).unwrap();
        assert_eq!(files, MimicFiles { csv: None, gif: None, robot: true, traced: false });
        let r = w.finish();
        let drive = r.robot.clone().unwrap();
        assert_eq!((r.written, drive.played, drive.lost), (1, 1, false), "{r:?}");
        let above = imitate(Lexicon::builtin().get("ABOVE").unwrap(), &ImitateOptions::default()).unwrap();
        let rows = &above.trajectory.rows;
        let sent = sent.lock().unwrap();
        let n = rows.len();
        let want: Vec<_> = (1..=(n - 1).div_ceil(50)).map(|k| rows[(50 * k).min(n - 1)]).collect();
        assert_eq!(sent[..want.len()], want[..], "one row a 50 ms step, the step's last");
        assert!(sent[want.len()..].iter().all(|r| r == &rows[n - 1]), "then the last pose is held");
    }
}
