//! The evaluation report: an HTML page with PNG figures that show results the way the two papers
//! do (System A's recognition time per test gesture, System B's confusion matrix, polar plots of
//! angle histograms and distances to every class).
//!
//! The caller (`mudra evaluate --report DIR`, `mudra demo`) fills a [`ReportInput`] with plain
//! data and calls [`write_report`]; this module only draws and writes, it computes nothing about
//! the pipeline. [`ClassMetrics::from_confusion`] and [`accuracy_of`] derive the per-class table and
//! the accuracy from a confusion matrix, so that the numbers on the page agree with the figure.
//!
//! Figures are drawn with `plotters` on its bitmap backend, text with the bundled DejaVu Sans through
//! `ab_glyph` (see `text.rs`), so that no system font library is needed; PNGs are encoded with the
//! `image` crate.

mod confusion;
mod distances;
mod draw;
mod html;
mod polar;
mod text;
mod timing;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::classify::ScoreKind;
use crate::util::atomic_write;
use crate::{Error, Result};

pub use confusion::confusion_figure_size;
pub use html::escape_html;

/// Width and height in pixels of the timing and distance figures, and of confusion figures up to
/// 11 classes (see [`confusion_figure_size`]).
pub const FIGURE_SIZE: (u32, u32) = (800, 600);
/// Width and height in pixels of a polar figure (square, so that the circle is round).
pub const POLAR_SIZE: (u32, u32) = (600, 600);
/// The label of the extra "unknown" row or column of a confusion matrix.
pub const UNKNOWN_LABEL: &str = "unknown";
/// The timing figure stays readable up to this many lines.
pub const MAX_TIMING_LINES: usize = 8;

/// The results drawn in the timing figure: all of them when few; otherwise the first of each
/// classifier family that both papers compare (Bhattacharyya, HMM, nearest neighbour, DTW) for
/// every feature stage, as System A's Fig. 5 compares HMM with Bhattacharyya.
fn timing_lines(results: &[ResultEntry]) -> Vec<ResultEntry> {
    if results.len() <= MAX_TIMING_LINES {
        return results.to_vec();
    }
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for r in results {
        let family = r.classifier.split('-').next().unwrap_or("").to_string();
        if ["bhattacharyya", "hmm", "nn", "dtw"].contains(&family.as_str())
            && !seen.contains(&(r.features.clone(), family.clone()))
            && out.len() < MAX_TIMING_LINES
        {
            seen.push((r.features.clone(), family));
            out.push(r.clone());
        }
    }
    if out.is_empty() { results[..MAX_TIMING_LINES].to_vec() } else { out }
}

/// Everything the report shows. Plain data: the same value is embedded in the page as JSON.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ReportInput {
    /// The page title.
    pub title: String,
    /// A description of the data set: path, classes, counts, split.
    pub dataset: String,
    /// The pipeline configuration, shown as pretty JSON.
    pub configuration: serde_json::Value,
    /// One entry per features x classifier combination evaluated.
    pub results: Vec<ResultEntry>,
    /// Angle histograms of chosen gestures, drawn on polar axes.
    pub polar: Vec<PolarEntry>,
    /// Scores of chosen test gestures against every class.
    pub distances: Vec<DistanceEntry>,
    /// Free-form remarks, one paragraph each.
    pub notes: Vec<String>,
}

/// The evaluation of one features x classifier combination on the test split.
///
/// The confusion matrix is over the `n = classes.len()` classes plus an optional "unknown":
/// `confusion[t][p]` counts test gestures of true class `t` recognised as `p`. Rows are `n`, or
/// `n + 1` when the test set holds gestures of no trained class (the last row, e.g. EgoGestAR's
/// "unclassified" videos); columns are `n`, or `n + 1` when rejection is on (the last column counts
/// gestures answered "unknown").
#[derive(Clone, Debug, Default, Serialize)]
pub struct ResultEntry {
    /// The feature stage, e.g. "orientation (18 bins)".
    pub features: String,
    /// The classifier, e.g. "HMM (16 symbols, 5 states)".
    pub classifier: String,
    /// Share of test gestures recognised correctly by the best-class rule, in [0, 1].
    pub accuracy: f64,
    /// Share correct when "unknown" answers are allowed (a rejected known gesture is wrong, a
    /// rejected true-unknown one is right), in [0, 1]; `None` when rejection is off.
    pub accuracy_with_rejection: Option<f64>,
    /// The class names, in confusion order.
    pub classes: Vec<String>,
    /// Rows = true class, columns = recognised class (see the type's documentation for "unknown").
    pub confusion: Vec<Vec<usize>>,
    /// Precision, recall, F1 and support of every class (see [`ClassMetrics::from_confusion`]).
    pub per_class: Vec<ClassMetrics>,
    /// Recognition time of each test gesture in milliseconds (features + classification), in test
    /// order: the x axis of the timing figure.
    pub test_times_ms: Vec<f64>,
    /// Median time of the feature stage per test gesture, if measured separately.
    pub feature_ms_median: Option<f64>,
    /// Median time of the classifier per test gesture, if measured separately.
    pub classify_ms_median: Option<f64>,
}

/// One class's scores: precision (of the gestures recognised as this class, the share that truly
/// are; 0 when none was), recall (of this class's gestures, the share recognised; 0 when there are
/// none), their harmonic mean F1 (0 when both are 0) and the number of test gestures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct ClassMetrics {
    pub class: String,
    pub precision: f64,
    pub recall: f64,
    pub f1: f64,
    pub support: usize,
}

/// The angular range an angle histogram covers: the feature stage's own type, so that a polar
/// figure is drawn over the range its bins were counted over.
pub use crate::features::bins::AngleRange;

/// One gesture's angle histogram (often the mean over its frames), for a polar figure.
#[derive(Clone, Debug, Serialize)]
pub struct PolarEntry {
    /// The gesture (class, or sample name).
    pub gesture: String,
    /// The feature stage that made the histogram.
    pub features: String,
    /// The bins, equally wide over `range`, in increasing angle (18 or 36 usually).
    pub bins: Vec<f64>,
    /// The angular range the bins cover.
    pub range: AngleRange,
}

/// One test gesture's score against every class, for a bar figure (System B's Fig. 5).
#[derive(Clone, Debug, Serialize)]
pub struct DistanceEntry {
    /// The test gesture (sample name).
    pub test_gesture: String,
    /// Its true class, if known; marked on the figure.
    pub true_class: Option<String>,
    /// The classifier that scored it.
    pub classifier: String,
    /// (class, score) pairs, in the order to draw.
    pub class_scores: Vec<(String, f64)>,
    /// What the score is, for the axis, e.g. "Bhattacharyya distance".
    pub score_label: String,
    /// Which way is better: the winner is the lowest distance or the highest likelihood/agreement.
    pub kind: ScoreKind,
}

/// The files [`write_report`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReportFiles {
    /// The page.
    pub index: PathBuf,
    /// Every PNG the page shows, in page order.
    pub figures: Vec<PathBuf>,
}

impl ClassMetrics {
    /// Per-class metrics of a confusion matrix laid out as in [`ResultEntry`]: an "unknown" column
    /// counts as a miss for the true class and as nobody's prediction; an "unknown" row's
    /// gestures count against the precision of the class they were taken for. 0/0 gives 0, as
    /// scikit-learn's `zero_division=0`.
    pub fn from_confusion(classes: &[String], confusion: &[Vec<usize>]) -> Result<Vec<ClassMetrics>> {
        check_confusion("confusion matrix", classes, confusion)?;
        let n = classes.len();
        let metrics = (0..n)
            .map(|c| {
                let hit = confusion[c][c] as f64;
                let support: usize = confusion[c].iter().sum();
                let predicted: usize = confusion.iter().map(|row| row[c]).sum();
                let precision = ratio(hit, predicted as f64);
                let recall = ratio(hit, support as f64);
                let f1 = ratio(2.0 * precision * recall, precision + recall);
                ClassMetrics { class: classes[c].clone(), precision, recall, f1, support }
            })
            .collect();
        Ok(metrics)
    }
}

/// Share of the diagonal (a true-unknown gesture answered "unknown" counts as correct) in all the
/// gestures of a confusion matrix laid out as in [`ResultEntry`]; 0 for an empty matrix.
pub fn accuracy_of(classes: &[String], confusion: &[Vec<usize>]) -> Result<f64> {
    check_confusion("confusion matrix", classes, confusion)?;
    let total: usize = confusion.iter().flatten().sum();
    let unknown_hit = match (confusion.len() > classes.len(), confusion.first().map(Vec::len)) {
        (true, Some(cols)) if cols > classes.len() => confusion[classes.len()][classes.len()],
        _ => 0,
    };
    let hits: usize = (0..classes.len()).map(|c| confusion[c][c]).sum::<usize>() + unknown_hit;
    Ok(ratio(hits as f64, total as f64))
}

fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 { num / den } else { 0.0 }
}

/// Checks the shape of a confusion matrix: `n` or `n + 1` rows of equal length `n` or `n + 1`.
fn check_confusion(what: &str, classes: &[String], confusion: &[Vec<usize>]) -> Result<()> {
    let n = classes.len();
    if confusion.is_empty() && n == 0 {
        return Ok(());
    }
    if confusion.len() != n && confusion.len() != n + 1 {
        return Err(Error::data(format!(
            "{what}: {} rows for {n} classes; give one row per class, plus one for true-unknown \
             gestures if any",
            confusion.len()
        )));
    }
    let cols = confusion[0].len();
    if cols != n && cols != n + 1 {
        return Err(Error::data(format!(
            "{what}: {cols} columns for {n} classes; give one column per class, plus one for \
             \"unknown\" answers when rejection is on"
        )));
    }
    if let Some(r) = confusion.iter().position(|row| row.len() != cols) {
        return Err(Error::data(format!(
            "{what}: row {r} has {} columns, row 0 has {cols}; every row must be as long",
            confusion[r].len()
        )));
    }
    Ok(())
}

/// Writes the report into `dir` (created if missing): `index.html` and one PNG per figure beside
/// it, each file written under a temporary name and then renamed, so a reader never sees half a
/// file. Returns the paths written.
///
/// Figures: one confusion matrix per result, one timing figure when any result has test times,
/// one polar figure per [`PolarEntry`], one bar figure per [`DistanceEntry`]. Non-finite numbers
/// are skipped in figures and shown as "n/a" on the page. An empty input still gives a valid page
/// that says there are no results.
///
/// # Errors
/// [`Error::Io`] naming the path when the folder cannot be created or a file cannot be written;
/// [`Error::Data`] when a confusion matrix does not fit its class list (see [`ResultEntry`]).
pub fn write_report(dir: &Path, input: &ReportInput) -> Result<ReportFiles> {
    for (i, r) in input.results.iter().enumerate() {
        check_confusion(
            &format!("result {} ({} / {})", i + 1, r.features, r.classifier),
            &r.classes,
            &r.confusion,
        )?;
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;

    let mut figures = Vec::new();
    let mut page_figures = html::Figures::default();
    let mut write_png =
        |name: String, png: Vec<u8>, caption: String, section: &mut Vec<html::Figure>| -> Result<()> {
            let path = dir.join(&name);
            atomic_write(&path, &png)?;
            figures.push(path);
            section.push(html::Figure { file: name, caption });
            Ok(())
        };

    for (i, r) in input.results.iter().enumerate() {
        let png = confusion::render(r)?;
        let name = format!("confusion-{}-{}.png", i + 1, slug(&format!("{} {}", r.features, r.classifier)));
        write_png(name, png, confusion::caption(r), &mut page_figures.confusion)?;
    }
    if input.results.iter().any(|r| r.test_times_ms.iter().any(|t| t.is_finite())) {
        let (png, log) = timing::render(&timing_lines(&input.results))?;
        write_png("timing.png".to_string(), png, timing::caption(log), &mut page_figures.timing)?;
    }
    for (i, p) in input.polar.iter().enumerate() {
        let png = polar::render(p)?;
        let name = format!("polar-{}-{}.png", i + 1, slug(&format!("{} {}", p.gesture, p.features)));
        write_png(name, png, polar::caption(p), &mut page_figures.polar)?;
    }
    for (i, d) in input.distances.iter().enumerate() {
        let png = distances::render(d)?;
        let name =
            format!("distance-{}-{}.png", i + 1, slug(&format!("{} {}", d.test_gesture, d.classifier)));
        write_png(name, png, distances::caption(d), &mut page_figures.distances)?;
    }

    let page = html::page(input, &page_figures)?;
    let index = dir.join("index.html");
    atomic_write(&index, page.as_bytes())?;
    Ok(ReportFiles { index, figures })
}

/// A file-name-safe, lower-case, ASCII version of `s`, at most 40 characters.
fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
        if out.len() >= 40 {
            break;
        }
    }
    let out = out.trim_end_matches('-').to_string();
    if out.is_empty() { "x".to_string() } else { out }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("c{i}")).collect()
    }

    #[test]
    fn metrics_from_confusion_match_hand_computation() {
        // 2 classes + unknown column: class 0: 3 right, 1 taken for c1, 1 rejected.
        let conf = vec![vec![3, 1, 1], vec![2, 4, 0]];
        let m = ClassMetrics::from_confusion(&names(2), &conf).unwrap();
        assert_eq!(m[0].support, 5);
        assert!((m[0].precision - 3.0 / 5.0).abs() < 1e-12);
        assert!((m[0].recall - 3.0 / 5.0).abs() < 1e-12);
        assert!((m[1].precision - 4.0 / 5.0).abs() < 1e-12);
        assert!((m[1].recall - 4.0 / 6.0).abs() < 1e-12);
        let f1 = 2.0 * 0.8 * (4.0 / 6.0) / (0.8 + 4.0 / 6.0);
        assert!((m[1].f1 - f1).abs() < 1e-12);
        assert!((accuracy_of(&names(2), &conf).unwrap() - 7.0 / 11.0).abs() < 1e-12);
    }

    #[test]
    fn unknown_row_and_column_count_a_rejected_unknown_as_right() {
        let conf = vec![vec![2, 0, 0], vec![0, 2, 0], vec![1, 0, 3]];
        assert!((accuracy_of(&names(2), &conf).unwrap() - 7.0 / 8.0).abs() < 1e-12);
        let m = ClassMetrics::from_confusion(&names(2), &conf).unwrap();
        assert!((m[0].precision - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn empty_class_gives_zero_not_nan() {
        let m = ClassMetrics::from_confusion(&names(2), &[vec![0, 0], vec![0, 3]]).unwrap();
        assert_eq!((m[0].precision, m[0].recall, m[0].f1), (0.0, 0.0, 0.0));
        assert_eq!(accuracy_of(&[], &[]).unwrap(), 0.0);
    }

    #[test]
    fn bad_shapes_are_errors_that_say_what_to_do() {
        let e = ClassMetrics::from_confusion(&names(2), &[vec![1, 0]]).unwrap_err().to_string();
        assert!(e.contains("1 rows for 2 classes"), "{e}");
        let e = accuracy_of(&names(2), &[vec![1, 0, 0, 0], vec![0, 1, 0, 0]]).unwrap_err().to_string();
        assert!(e.contains("4 columns"), "{e}");
        let e = accuracy_of(&names(2), &[vec![1, 0], vec![0]]).unwrap_err().to_string();
        assert!(e.contains("row 1"), "{e}");
    }

    #[test]
    fn slugs_are_safe_file_names() {
        assert_eq!(slug("Orientation (18 bins) HMM/VQ"), "orientation-18-bins-hmm-vq");
        assert_eq!(slug("<b>&"), "b");
        assert_eq!(slug("..."), "x");
    }
}
