//! Gesture datasets: a folder with one sub-folder per class, each sample a video file, a folder of
//! numbered image files, or a text file of vectors (series data); or a UEA/UCR `NAME_TRAIN.ts` /
//! `NAME_TEST.ts` pair. A root holding `train/` and `test/` class folders carries its own split.

pub(crate) mod split;
pub mod timeseries;
pub mod truth;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::sequence::Sequence;
use crate::util::natural_cmp;
use crate::{Error, Result};

pub use split::{Fold, GroupRule, SplitSpec};

/// File extensions read as videos (through ffmpeg).
/// The class of movements that are no gesture: a negative (never a label) wherever a dataset has
/// it, as EgoGestAR's `unclassified` videos are, and what `mudra synth --non-signs` writes.
pub const UNCLASSIFIED: &str = "unclassified";

pub const VIDEO_EXTENSIONS: &[&str] =
    &["mp4", "avi", "mov", "mkv", "webm", "mpg", "mpeg", "m4v", "wmv", "flv", "ogv", "3gp", "y4m"];
/// File extensions read as image frames inside a frame folder.
pub const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "bmp", "pgm", "ppm", "pnm"];
/// File extensions read as text series (one vector a line).
pub const SERIES_EXTENSIONS: &[&str] = &["txt", "csv"];

/// Where a sample's data is.
#[derive(Clone, Debug, PartialEq)]
pub enum SampleData {
    /// A video file, decoded by ffmpeg.
    Video(PathBuf),
    /// A folder of numbered image files, one frame each.
    Frames(PathBuf),
    /// A text file with one vector a line.
    SeriesFile(PathBuf),
    /// A series already in memory (from a `.ts` file).
    Series(Sequence),
    /// Features supplied by the caller (frames rendered in memory by the demo): only
    /// [`crate::evaluate::evaluate_extracted`] reads such samples.
    Provided,
}

impl SampleData {
    /// True for samples that go through the video pipeline (decoding, preprocessing, frame features).
    pub fn is_video(&self) -> bool {
        matches!(self, SampleData::Video(_) | SampleData::Frames(_))
    }

    /// The path of a file-backed sample.
    pub fn path(&self) -> Option<&Path> {
        match self {
            SampleData::Video(p) | SampleData::Frames(p) | SampleData::SeriesFile(p) => Some(p),
            SampleData::Series(_) | SampleData::Provided => None,
        }
    }
}

/// One labelled gesture.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// A readable name, e.g. `ABOVE/3.mp4` or `GunPoint_TEST.ts:17`.
    pub name: String,
    /// Index into the dataset's classes.
    pub class: usize,
    pub data: SampleData,
}

/// A set of labelled samples.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// Where it was read from (a description for reports).
    pub root: PathBuf,
    /// Class names, sorted naturally.
    pub classes: Vec<String>,
    pub samples: Vec<Sample>,
    /// The dataset's own split, when it has one (`train/` + `test/` folders, or `.ts` TRAIN/TEST):
    /// `true` marks a test sample.
    pub given_test: Option<Vec<bool>>,
}

impl Dataset {
    /// Reads a dataset folder (see the module documentation for the layouts understood).
    pub fn open(root: &Path) -> Result<Dataset> {
        if !root.exists() {
            return Err(Error::input(root, "dataset folder not found"));
        }
        if !root.is_dir() {
            return Err(Error::input(
                root,
                "is not a folder: a dataset is a folder with one sub-folder per class",
            ));
        }
        if let Some(ds) = Self::open_ts_pair(root)? {
            return Ok(ds);
        }
        let (train, test) = (root.join("train"), root.join("test"));
        if train.is_dir() && test.is_dir() {
            let a = Self::scan_classes(&train)?;
            let b = Self::scan_classes(&test)?;
            return Ok(Self::join(root, a, b));
        }
        Self::scan_classes(root)
    }

    /// A dataset made of a training folder and a separate test folder (classes matched by name),
    /// carrying that split.
    pub fn open_pair(train: &Path, test: &Path) -> Result<Dataset> {
        let a = Self::open(train)?;
        let b = Self::open(test)?;
        let root = PathBuf::from(format!("{} + {}", train.display(), test.display()));
        Ok(Self::join(&root, a, b))
    }

    fn join(root: &Path, a: Dataset, b: Dataset) -> Dataset {
        let mut classes: Vec<String> = a.classes.iter().chain(&b.classes).cloned().collect();
        classes.sort_by(|x, y| natural_cmp(x, y));
        classes.dedup();
        let index = |name: &str| classes.iter().position(|c| c == name).expect("class present");
        let mut samples = Vec::new();
        let mut given = Vec::new();
        for (ds, is_test) in [(&a, false), (&b, true)] {
            for s in &ds.samples {
                let mut s = s.clone();
                s.class = index(&ds.classes[s.class]);
                samples.push(s);
                given.push(is_test);
            }
        }
        Dataset { root: root.to_path_buf(), classes, samples, given_test: Some(given) }
    }

    /// A folder holding `NAME_TRAIN.ts` and `NAME_TEST.ts` (the UEA/UCR archive layout) is a
    /// series dataset with that split.
    fn open_ts_pair(root: &Path) -> Result<Option<Dataset>> {
        let has =
            |suffix: &str| read_dir_sorted(root).map(|v| v.iter().any(|p| file_name(p).ends_with(suffix)));
        if !(has("_TRAIN.ts")? && has("_TEST.ts")?) {
            return Ok(None);
        }
        let (train, test) = timeseries::read_ts_dataset(root)?;
        let mut classes = train.classes.clone();
        for c in &test.classes {
            if !classes.contains(c) {
                classes.push(c.clone());
            }
        }
        let mut samples = Vec::new();
        let mut given = Vec::new();
        for (part, is_test, tag) in [(&train, false, "TRAIN"), (&test, true, "TEST")] {
            for (i, (seq, &label)) in part.sequences.iter().zip(&part.labels).enumerate() {
                let class = classes.iter().position(|c| *c == part.classes[label]).expect("merged above");
                samples.push(Sample {
                    name: format!("{}/{tag}:{}", part.classes[label], i + 1),
                    class,
                    data: SampleData::Series(seq.clone()),
                });
                given.push(is_test);
            }
        }
        Ok(Some(Dataset { root: root.to_path_buf(), classes, samples, given_test: Some(given) }))
    }

    /// Scans `root/<class>/<sample>` folders.
    fn scan_classes(root: &Path) -> Result<Dataset> {
        let mut class_dirs: Vec<(String, PathBuf)> = read_dir_sorted(root)?
            .into_iter()
            .filter(|p| p.is_dir())
            .map(|p| (file_name(&p), p))
            .filter(|(n, _)| !n.starts_with('.'))
            .collect();
        class_dirs.sort_by(|a, b| natural_cmp(&a.0, &b.0));
        if class_dirs.is_empty() {
            return Err(Error::input(
                root,
                "no class folders: a dataset is a folder with one sub-folder per class, each holding videos, frame folders or series files",
            ));
        }
        let mut classes = Vec::new();
        let mut samples = Vec::new();
        for (ci, (name, dir)) in class_dirs.iter().enumerate() {
            let before = samples.len();
            for p in read_dir_sorted(dir)? {
                let fname = file_name(&p);
                if fname.starts_with('.') {
                    continue;
                }
                let data = if p.is_dir() {
                    SampleData::Frames(p.clone())
                } else {
                    match extension(&p).as_str() {
                        e if VIDEO_EXTENSIONS.contains(&e) => SampleData::Video(p.clone()),
                        e if SERIES_EXTENSIONS.contains(&e) => SampleData::SeriesFile(p.clone()),
                        _ => continue,
                    }
                };
                samples.push(Sample { name: format!("{name}/{fname}"), class: ci, data });
            }
            if samples.len() == before {
                return Err(Error::input(
                    dir,
                    "class folder holds no samples (video files, frame folders or .txt/.csv series)",
                ));
            }
            classes.push(name.clone());
        }
        let kinds = samples.iter().map(|s| s.data.is_video()).collect::<std::collections::BTreeSet<_>>();
        if kinds.len() > 1 {
            return Err(Error::input(
                root,
                "mixes videos or frame folders with series files: keep one kind of sample per dataset",
            ));
        }
        Ok(Dataset { root: root.to_path_buf(), classes, samples, given_test: None })
    }

    /// True when the samples go through the video pipeline.
    pub fn is_video(&self) -> bool {
        self.samples.first().is_some_and(|s| s.data.is_video())
    }

    /// The vector width of a series dataset (read from its first readable sample: an unusable
    /// one is left out later, by name), `None` for video.
    pub fn series_dim(&self) -> Result<Option<usize>> {
        let mut first_error = None;
        for s in &self.samples {
            match &s.data {
                SampleData::SeriesFile(p) => match timeseries::read_text_series(p) {
                    Ok(seq) => return Ok(Some(seq.dim())),
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                },
                SampleData::Series(seq) => return Ok(Some(seq.dim())),
                _ => return Ok(None),
            }
        }
        first_error.map_or(Ok(None), Err)
    }

    /// True when the dataset mixes videos and series files (trajectory files for training,
    /// videos for testing: they meet in the fingertip path).
    pub fn is_mixed(&self) -> bool {
        self.samples.iter().any(|s| s.data.is_video()) && self.samples.iter().any(|s| !s.data.is_video())
    }

    /// Number of samples of each class.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.classes.len()];
        for s in &self.samples {
            c[s.class] += 1;
        }
        c
    }

    /// Index of the class called `name`.
    pub fn class_index(&self, name: &str) -> Option<usize> {
        self.classes.iter().position(|c| c == name)
    }

    /// One line describing the dataset, for reports.
    pub fn describe(&self) -> String {
        let counts = self.counts();
        let per: Vec<String> = self.classes.iter().zip(&counts).map(|(c, n)| format!("{c} {n}")).collect();
        format!(
            "{}: {} samples in {} classes ({}){}",
            self.root.display(),
            self.samples.len(),
            self.classes.len(),
            per.join(", "),
            if self.given_test.is_some() { ", with its own train/test split" } else { "" }
        )
    }
}

fn read_dir_sorted(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut v = Vec::new();
    for e in rd {
        v.push(e.map_err(|e| Error::io(dir, e))?.path());
    }
    v.sort_by(|a, b| natural_cmp(&file_name(a), &file_name(b)));
    Ok(v)
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

/// A sample left out of a run because it could not be used (a file that cannot be decoded or
/// read, an empty series, a clip in which no hand was found), with the reason.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeftOut {
    /// The sample's name (`class/file`).
    pub sample: String,
    /// Why it could not be used.
    pub reason: String,
}

/// Sorts out the samples that failed: without `strict`, each is named and left out (the list
/// returned); with it, or when a program is missing (every sample would fail alike), one error
/// names them all ([`unusable_samples`]). `total` is how many samples were tried.
pub fn leave_out(
    failed: Vec<(String, Error)>,
    total: usize,
    what: &str,
    strict: bool,
) -> Result<Vec<LeftOut>> {
    if failed.is_empty() {
        return Ok(Vec::new());
    }
    if strict || failed.len() >= total || failed.iter().any(|(_, e)| matches!(e, Error::MissingProgram(_))) {
        return Err(unusable_samples(failed, total, what));
    }
    Ok(failed
        .into_iter()
        .map(|(sample, e)| {
            let (_, reason) = who_and_why(&sample, e);
            LeftOut { sample, reason }
        })
        .collect())
}

/// The warning for samples left out: how many, then one line each.
pub fn left_out_warning(left_out: &[LeftOut], total: usize, what: &str) -> String {
    let mut text = format!(
        "warning: {} of {total} {what} samples could not be used and were left out (--strict refuses them):",
        left_out.len()
    );
    for l in left_out {
        text.push_str(&format!("\n  left out {}: {}", l.sample, l.reason));
    }
    text
}

/// The classes that `left_out` leaves with fewer than `min` samples (of `counts`, the samples
/// of each class of `ds` still used), as one error saying what to do; `Ok` when none.
pub fn check_left_classes(ds: &Dataset, counts: &[usize], left_out: &[LeftOut], min: usize) -> Result<()> {
    let hit: Vec<String> = (0..ds.classes.len())
        .filter(|&c| counts[c] < min)
        .filter_map(|c| {
            let lost = left_out.iter().filter(|l| class_of(&l.sample) == ds.classes[c]).count();
            (lost > 0)
                .then(|| format!("`{}` has {} usable of {}", ds.classes[c], counts[c], counts[c] + lost))
        })
        .collect();
    if hit.is_empty() {
        return Ok(());
    }
    Err(Error::data(format!(
        "once the unusable samples are left out, too few remain (at least {min} a class are needed): {}; \
         mend the samples named above, add samples to the class or remove its folder",
        hit.join(", ")
    )))
}

/// The class part of a sample name (`class/file`).
fn class_of(sample: &str) -> &str {
    sample.split('/').next().unwrap_or(sample)
}

/// The file an input error names (else the sample) and the reason without it.
fn who_and_why(name: &str, e: Error) -> (String, String) {
    match e {
        Error::Input { path, message } => (path.display().to_string(), message),
        Error::Io { path, cause } => (path.display().to_string(), cause.to_string()),
        other => {
            let text = other.to_string();
            let why = match text.strip_prefix(&format!("{name}: ")) {
                Some(rest) => rest.to_string(),
                None => text,
            };
            (name.to_string(), why)
        }
    }
}

/// One error for the `what` (training, test) samples that could not be read or tracked, naming each with its
/// reason (samples with the same reason together), so that one run shows every sample to mend or
/// remove. A missing program fails every sample alike and is returned as it is.
pub fn unusable_samples(failed: Vec<(String, Error)>, total: usize, what: &str) -> Error {
    if let Some(i) = failed.iter().position(|(_, e)| matches!(e, Error::MissingProgram(_))) {
        return failed.into_iter().nth(i).expect("found above").1;
    }
    let count = failed.len();
    // (why, who): samples with the same reason together.
    let mut reasons: Vec<(String, Vec<String>)> = Vec::new();
    for (name, e) in failed {
        let (who, why) = who_and_why(&name, e);
        match reasons.iter_mut().find(|(r, _)| *r == why) {
            Some((_, who_all)) => who_all.push(who),
            None => reasons.push((why, vec![who])),
        }
    }
    let listed: Vec<String> = reasons
        .iter()
        .map(|(why, who)| {
            let shown = who.iter().take(8).cloned().collect::<Vec<_>>().join(", ");
            let more = if who.len() > 8 { format!(" and {} more", who.len() - 8) } else { String::new() };
            format!("{shown}{more}: {why}")
        })
        .collect();
    Error::data(format!(
        "{count} of {total} {what} samples could not be used (mend or remove them): {}",
        listed.join("; ")
    ))
}

/// True when `p` names a text series file (by its extension, [`SERIES_EXTENSIONS`]).
pub fn is_series_file(p: &Path) -> bool {
    SERIES_EXTENSIONS.contains(&extension(p).as_str())
}

fn extension(p: &Path) -> String {
    p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unusable_training_samples_are_named_together_by_reason() {
        let no_hand = || Error::data("no hand here");
        let failed = vec![
            ("a/1.mp4".to_string(), Error::data("a/1.mp4: no hand here")),
            ("b/2.mp4".to_string(), no_hand()),
            ("c/3.mp4".to_string(), Error::input("c/3.mp4", "is not a video")),
        ];
        let text = unusable_samples(failed, 10, "training").to_string();
        assert_eq!(
            text,
            "3 of 10 training samples could not be used (mend or remove them): a/1.mp4, b/2.mp4: no hand \
             here; c/3.mp4: is not a video"
        );
        let missing =
            vec![("a".to_string(), no_hand()), ("b".to_string(), Error::MissingProgram("no ffmpeg".into()))];
        assert!(matches!(unusable_samples(missing, 2, "training"), Error::MissingProgram(_)));
    }
}
