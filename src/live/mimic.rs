//! The HOAP-2 answering each recognised gesture as it happens: `DIR/<GESTURE>.csv` (the Webots
//! motion file) and, if asked, `DIR/<GESTURE>.gif` (its playback), written atomically on a worker
//! thread so that rendering never holds up the stream. A lexicon sign is imitated with its
//! lexicon motion; a gesture the lexicon lacks (a pointing model's `circlecc`, `up`) is traced
//! with the right hand along its seen fingertip path ([`crate::robot::ik`]). A gesture
//! recognised again overwrites its files: with the same motion for a sign, with the new take's
//! path for a traced one.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use super::event::SeenPath;
use crate::lexicon::Lexicon;
use crate::robot::playback::write_gif;
use crate::robot::{ImitateOptions, imitate, imitate_traced};
use crate::{Error, Result};

/// Gestures waiting to be written; beyond this the newest is skipped (and counted).
const QUEUE: usize = 16;

/// The files an imitation goes to.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct MimicFiles {
    /// The Webots motion file.
    pub csv: PathBuf,
    /// The playback, when asked for.
    pub gif: Option<PathBuf>,
    /// True when the motion traces the seen fingertip path (the gesture is no lexicon sign).
    pub traced: bool,
}

/// What the worker did, once it has finished.
#[derive(Debug, Default)]
pub struct MimicReport {
    /// Imitations written.
    pub written: usize,
    /// Imitations skipped because the queue was full.
    pub skipped: usize,
    /// Failures, one message each.
    pub errors: Vec<String>,
}

/// One imitation to write.
enum Job {
    /// A lexicon sign, by its lexicon name.
    Sign(String),
    /// A gesture traced along its seen path.
    Trace(String, SeenPath),
}

/// A worker that writes imitations for recognised labels.
pub struct MimicWorker {
    dir: PathBuf,
    gif: bool,
    lexicon: Lexicon,
    tx: Option<SyncSender<Job>>,
    thread: Option<JoinHandle<(usize, Vec<String>)>>,
    skipped: usize,
}

impl MimicWorker {
    /// Creates `dir` if needed and starts the worker; `gif` also renders the playback.
    pub fn spawn(dir: &Path, gif: bool, lexicon: Lexicon) -> Result<MimicWorker> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let (tx, rx) = sync_channel::<Job>(QUEUE);
        let (d, lex) = (dir.to_path_buf(), lexicon.clone());
        let thread = std::thread::Builder::new()
            .name("mudra-mimic".into())
            .spawn(move || work(&rx, &d, gif, &lex))
            .map_err(|e| Error::data(format!("cannot start the imitation thread: {e}")))?;
        Ok(MimicWorker {
            dir: dir.to_path_buf(),
            gif,
            lexicon,
            tx: Some(tx),
            thread: Some(thread),
            skipped: 0,
        })
    }

    /// Queues the imitation of `label` and says where it will be written: its lexicon motion,
    /// or, for a label the lexicon lacks, the right hand tracing `path`. `None` when the label
    /// is no sign and no path was seen, or is not a usable file name.
    pub fn imitate(&mut self, label: &str, path: Option<&SeenPath>) -> Option<MimicFiles> {
        let job = match self.lexicon.get(label) {
            Some(g) => Job::Sign(g.name.clone()),
            None => Job::Trace(label.to_string(), path?.clone()),
        };
        let (Job::Sign(name) | Job::Trace(name, _)) = &job;
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return None;
        }
        let files = MimicFiles {
            csv: self.dir.join(format!("{name}.csv")),
            gif: self.gif.then(|| self.dir.join(format!("{name}.gif"))),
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
        let (written, errors) = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => (0, vec!["the imitation thread panicked".into()]),
            None => (0, Vec::new()),
        };
        MimicReport { written, skipped: self.skipped, errors }
    }
}

fn work(rx: &Receiver<Job>, dir: &Path, gif: bool, lexicon: &Lexicon) -> (usize, Vec<String>) {
    let (mut written, mut errors) = (0, Vec::new());
    let opts = ImitateOptions::default();
    for job in rx {
        let (name, im) = match &job {
            Job::Sign(name) => match lexicon.get(name) {
                Some(g) => (name, imitate(g, &opts)),
                None => continue,
            },
            Job::Trace(name, path) => (name, imitate_traced(name, &path.points, path.fps, &opts)),
        };
        let done = im.and_then(|im| {
            im.file.write(&dir.join(format!("{name}.csv")))?;
            if gif {
                write_gif(&dir.join(format!("{name}.gif")), &im.trajectory, name, &opts.playback)?;
            }
            Ok(())
        });
        match done {
            Ok(()) => written += 1,
            Err(e) => errors.push(format!("{name}: {e}")),
        }
    }
    (written, errors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_lexicon_gestures_traces_seen_paths_and_skips_others() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("robot");
        let mut w = MimicWorker::spawn(&dir, false, Lexicon::builtin()).unwrap();
        let path = SeenPath { fps: 30.0, points: (0..20).map(|k| [0.5, 0.8 - 0.03 * k as f64]).collect() };
        let files = w.imitate("ABOVE", Some(&path)).unwrap();
        assert_eq!(files, MimicFiles { csv: dir.join("ABOVE.csv"), gif: None, traced: false });
        assert!(w.imitate("HELLO", None).is_none());
        assert!(w.imitate("../ABOVE", None).is_none());
        assert!(w.imitate("../up", Some(&path)).is_none());
        let up = w.imitate("up", Some(&path)).unwrap();
        assert_eq!(up, MimicFiles { csv: dir.join("up.csv"), gif: None, traced: true });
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
}
