//! The evaluation report: every file is written, figures decode to their sizes, the page links
//! them and escapes what it shows, and odd inputs (no results, NaN, 1 or 20 classes) still draw.

use std::path::Path;

use mudra::classify::ScoreKind;
use mudra::report::{
    AngleRange, ClassMetrics, DistanceEntry, FIGURE_SIZE, POLAR_SIZE, PolarEntry, ReportFiles, ReportInput,
    ResultEntry, accuracy_of, confusion_figure_size, write_report,
};

fn result(
    features: &str,
    classifier: &str,
    classes: &[&str],
    confusion: Vec<Vec<usize>>,
    times: Vec<f64>,
) -> ResultEntry {
    let classes: Vec<String> = classes.iter().map(|c| c.to_string()).collect();
    let per_class = ClassMetrics::from_confusion(&classes, &confusion).unwrap();
    let accuracy = accuracy_of(&classes, &confusion).unwrap();
    ResultEntry {
        features: features.into(),
        classifier: classifier.into(),
        accuracy,
        accuracy_with_rejection: None,
        classes,
        confusion,
        per_class,
        test_times_ms: times,
        feature_ms_median: Some(0.8),
        classify_ms_median: None,
    }
}

fn histogram(bins: usize, peak: f64) -> Vec<f64> {
    let v: Vec<f64> = (0..bins)
        .map(|k| {
            let a = -std::f64::consts::PI + (k as f64 + 0.5) * 2.0 * std::f64::consts::PI / bins as f64;
            0.2 + (a - peak).cos().max(0.0).powi(3) + 0.3 * (2.0 * a).sin().abs()
        })
        .collect();
    let s: f64 = v.iter().sum();
    v.into_iter().map(|x| x / s).collect()
}

/// A made-up evaluation in the shape of the two papers.
fn sample() -> ReportInput {
    let isl = ["ABOVE", "BELOW", "ARISE", "AFRAID", "ACROSS"];
    let hmm_times: Vec<f64> = (0..15).map(|i| 12.0 + (i as f64 * 1.7).sin() * 2.0).collect();
    let bh_times: Vec<f64> = (0..15).map(|i| 4.0 + (i as f64 * 0.9).cos()).collect();
    let mut with_rejection = result(
        "orientation (18 bins)",
        "Bhattacharyya",
        &isl,
        vec![
            vec![3, 0, 0, 0, 0, 0],
            vec![0, 2, 0, 0, 0, 1],
            vec![0, 0, 3, 0, 0, 0],
            vec![0, 1, 0, 2, 0, 0],
            vec![0, 0, 0, 0, 3, 0],
        ],
        bh_times,
    );
    with_rejection.accuracy_with_rejection = Some(13.0 / 15.0);
    let mut bad_times = vec![f64::NAN; 15];
    bad_times[3] = 900.0;
    bad_times[4] = f64::INFINITY;
    bad_times[5] = 950.0;
    ReportInput {
        title: "mudra on <b>& synthetic ISL".into(),
        dataset: "synthetic/isl: 5 classes + <b>&, 10 per class, 7 train / 3 test (seed 1)".into(),
        configuration: serde_json::json!({"features": {"kind": "orientation", "bins": 18}, "note": "</script><b>&"}),
        results: vec![
            result(
                "orientation (18 bins)",
                "HMM (16 symbols, 5 states)",
                &isl,
                vec![
                    vec![3, 0, 0, 0, 0],
                    vec![0, 3, 0, 0, 0],
                    vec![0, 0, 2, 1, 0],
                    vec![0, 0, 0, 3, 0],
                    vec![0, 0, 0, 0, 3],
                ],
                hmm_times,
            ),
            with_rejection,
            result(
                "fourier low-pass",
                "nearest (city-block)",
                &["<b>&", "x"],
                vec![vec![2, 1, 0], vec![0, 3, 0], vec![1, 0, 2]],
                bad_times,
            ),
        ],
        polar: vec![
            PolarEntry {
                gesture: "ABOVE".into(),
                features: "fourier low-pass".into(),
                bins: histogram(18, 1.2),
                range: AngleRange::Full,
            },
            PolarEntry {
                gesture: "BELOW".into(),
                features: "fourier low-pass".into(),
                bins: histogram(36, -2.0),
                range: AngleRange::Full,
            },
            PolarEntry {
                gesture: "ARISE".into(),
                features: "orientation".into(),
                bins: histogram(18, 0.3)
                    .into_iter()
                    .enumerate()
                    .map(|(k, v)| if k == 4 { f64::NAN } else { v })
                    .collect(),
                range: AngleRange::Half,
            },
        ],
        distances: vec![
            DistanceEntry {
                test_gesture: "ABOVE/sample-08".into(),
                true_class: Some("ABOVE".into()),
                classifier: "Bhattacharyya".into(),
                class_scores: isl
                    .iter()
                    .zip([0.8, 3.1, 2.4, f64::NAN, 5.0])
                    .map(|(c, s)| (c.to_string(), s))
                    .collect(),
                score_label: "Bhattacharyya distance".into(),
                kind: ScoreKind::Distance,
            },
            DistanceEntry {
                test_gesture: "BELOW/sample-09".into(),
                true_class: Some("BELOW".into()),
                classifier: "HMM".into(),
                class_scores: isl
                    .iter()
                    .zip([-120.0, -45.5, -98.0, -130.0, -77.0])
                    .map(|(c, s)| (c.to_string(), s))
                    .collect(),
                score_label: "log-likelihood".into(),
                kind: ScoreKind::LogLikelihood,
            },
        ],
        notes: vec!["Times are medians over the machine's noise; <b>& stays text.".into()],
    }
}

fn check_png(path: &Path, size: (u32, u32)) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!((img.width(), img.height()), size, "{}", path.display());
}

fn check_files(files: &ReportFiles, html: &str, input: &ReportInput) {
    assert!(files.index.is_file());
    let mut confusions = input.results.iter();
    for f in &files.figures {
        let name = f.file_name().unwrap().to_str().unwrap();
        let size = if name.starts_with("polar") {
            POLAR_SIZE
        } else if name.starts_with("confusion") {
            let r = confusions.next().unwrap();
            confusion_figure_size(r.confusion.len(), r.confusion[0].len())
        } else {
            FIGURE_SIZE
        };
        check_png(f, size);
        assert!(html.contains(&format!("src=\"{name}\"")), "page does not show {name}");
    }
    assert!(!html.contains("NaN") && !html.contains("inf"), "non-finite number on the page");
}

#[test]
fn writes_a_full_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/report");
    let input = sample();
    let files = write_report(&out, &input).unwrap();
    assert_eq!(confusion_figure_size(20, 21), (960, 850));
    assert_eq!(files.index, out.join("index.html"));
    // 3 confusion matrices, 1 timing, 3 polar, 2 distance figures.
    assert_eq!(files.figures.len(), 9);
    let html = std::fs::read_to_string(&files.index).unwrap();
    check_files(&files, &html, &input);
    assert!(html.contains("&lt;b&gt;&amp;"));
    assert!(!html.contains("<b>&"), "an input string reached the page unescaped");
    assert!(!html.contains("</script><b>"), "the embedded JSON can close its script element");
    assert!(html.contains("86.7%"), "accuracy with rejection missing");
    // The embedded data parses back and carries NaN as null.
    let start = html.find("id=\"report-data\">").unwrap() + "id=\"report-data\">".len();
    let end = html[start..].find("</script>").unwrap() + start;
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(data["results"][2]["classes"][0], "<b>&");
    assert!(data["results"][2]["test_times_ms"][0].is_null());
    // No temporary file is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
    if let Ok(keep) = std::env::var("MUDRA_REPORT_LOOK") {
        write_report(Path::new(&keep), &input).unwrap();
    }
}

#[test]
fn empty_input_gives_a_page_that_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(dir.path(), &ReportInput::default()).unwrap();
    assert!(files.figures.is_empty());
    let html = std::fs::read_to_string(&files.index).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert!(html.contains("No results"));
}

#[test]
fn one_and_twenty_classes_draw() {
    let dir = tempfile::tempdir().unwrap();
    let twenty: Vec<String> = (0..20).map(|i| format!("gesture number {i}")).collect();
    let refs: Vec<&str> = twenty.iter().map(String::as_str).collect();
    let cell = |i: usize, j: usize| {
        if i == j {
            8 + i % 3
        } else if j == (i + 1) % 20 {
            i % 2
        } else if j == 20 {
            usize::from(i.is_multiple_of(5)) * 10
        } else {
            0
        }
    };
    let confusion: Vec<Vec<usize>> = (0..20).map(|i| (0..21).map(|j| cell(i, j)).collect()).collect();
    let mut big = result("trajectory", "DTW 1-NN", &refs, confusion, vec![]);
    big.accuracy_with_rejection = Some(0.9);
    let scores =
        twenty.iter().enumerate().map(|(i, c)| (c.clone(), 10.0 + ((i * 7) % 20) as f64 * 0.37)).collect();
    let many = DistanceEntry {
        test_gesture: "gesture number 3/7".into(),
        true_class: Some("gesture number 3".into()),
        classifier: "DTW 1-NN".into(),
        class_scores: scores,
        score_label: "DTW distance".into(),
        kind: ScoreKind::Distance,
    };
    let input = ReportInput {
        results: vec![result("orientation", "HMM", &["ABOVE"], vec![vec![3]], vec![1.0, 2.0, 3.0]), big],
        distances: vec![many],
        ..ReportInput::default()
    };
    let files = write_report(dir.path(), &input).unwrap();
    assert_eq!(files.figures.len(), 4);
    let html = std::fs::read_to_string(&files.index).unwrap();
    check_files(&files, &html, &input);
    if let Ok(keep) = std::env::var("MUDRA_REPORT_LOOK") {
        write_report(&Path::new(&keep).join("sizes"), &input).unwrap();
    }
}

#[test]
fn polar_plots_of_18_and_36_bins_and_all_zero_bins_draw() {
    let dir = tempfile::tempdir().unwrap();
    let polar = [18usize, 36]
        .into_iter()
        .map(|b| PolarEntry {
            gesture: format!("g{b}"),
            features: "fourier".into(),
            bins: histogram(b, 0.0),
            range: AngleRange::Full,
        })
        .chain([PolarEntry {
            gesture: "empty".into(),
            features: "orientation".into(),
            bins: vec![0.0; 36],
            range: AngleRange::Half,
        }])
        .collect();
    let input = ReportInput { polar, ..ReportInput::default() };
    let files = write_report(dir.path(), &input).unwrap();
    assert_eq!(files.figures.len(), 3);
    let html = std::fs::read_to_string(&files.index).unwrap();
    check_files(&files, &html, &input);
}

#[test]
fn a_confusion_that_does_not_fit_its_classes_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = result("f", "c", &["a", "b"], vec![vec![1, 0], vec![0, 1]], vec![]);
    r.confusion.push(vec![1, 0]);
    r.confusion.push(vec![1, 0]);
    let e =
        write_report(dir.path(), &ReportInput { results: vec![r], ..ReportInput::default() }).unwrap_err();
    assert!(e.to_string().contains("result 1 (f / c)"), "{e}");
}

#[test]
fn an_unwritable_folder_is_named_in_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let target = file.join("report");
    let e = write_report(&target, &ReportInput::default()).unwrap_err();
    assert!(e.to_string().contains(&target.display().to_string()), "{e}");
}
