//! The command line end to end: synth -> train -> recognize on frame folders and MP4 files, and
//! every bad input giving a clear error and a non-zero exit, never a panic.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{have_ffmpeg, mudra, stderr, stdout};

/// A failure must exit non-zero with `needle` in its message and no panic.
fn fails_with(o: &Output, needle: &str) {
    let e = stderr(o);
    assert!(!o.status.success(), "expected failure, got success: {}", stdout(o));
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
    assert!(!e.contains("panicked"), "panicked: {e}");
}

fn synth(dir: &Path, format: &str) {
    synth_of(dir, format, "ABOVE,ACROSS,ARISE", "4", &[]);
}

/// `mudra synth` of `gestures`, `samples` each, by the two small performers of seed 3, and `extra`.
fn synth_of(dir: &Path, format: &str, gestures: &str, samples: &str, extra: &[&str]) {
    let out = dir.to_str().unwrap();
    let mut args =
        vec!["synth", "--out", out, "--gestures", gestures, "--samples", samples, "--performers", "2"];
    args.extend(["--width", "160", "--height", "120", "--no-noise", "--format", format, "--seed", "3"]);
    args.extend_from_slice(extra);
    let o = mudra(&args);
    assert!(o.status.success(), "synth failed: {}", stderr(&o));
}

/// `mudra train DATA -o MODEL --features orientation -q` and `extra`.
fn train(data: &Path, model: &Path, extra: &[&str]) -> Output {
    let (data, model) = (data.to_str().unwrap(), model.to_str().unwrap());
    let mut args = vec!["train", data, "-o", model, "--features", "orientation", "-q"];
    args.extend_from_slice(extra);
    mudra(&args)
}

#[test]
fn train_then_recognize_frame_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    synth(&data, "frames");
    let model = tmp.path().join("m.json");
    let o = train(&data, &model, &["--classifier", "nn-euclidean"]);
    assert!(o.status.success(), "train failed: {}", stderr(&o));
    // A model file into a folder that does not exist: said once, with the folder and what to do.
    let missing = tmp.path().join("missing-folder");
    let o = train(&data, &missing.join("m.json"), &["--classifier", "nn-euclidean"]);
    fails_with(&o, &format!("the folder {} does not exist", missing.display()));
    let e = stderr(&o);
    assert!(e.contains("mkdir -p") && !e.contains(".m.json.") && !e.contains("No such file"), "{e}");
    let sample = data.join("ACROSS").join("p2_02");
    let o = mudra(&["recognize", model.to_str().unwrap(), sample.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "recognize failed: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["best"], "ACROSS", "{v}");
    assert_eq!(v["scores"].as_object().unwrap().len(), 3);

    // Features as CSV: a header and one row per sampled frame.
    let o = mudra(&["features", sample.to_str().unwrap(), "--features", "orientation"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 31);

    // Evaluate runs every classifier and writes JSON with a `results` list.
    let o = mudra(&[
        "evaluate",
        data.to_str().unwrap(),
        "--folds",
        "2",
        "--features",
        "orientation",
        "--json",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let results = v["results"].as_array().unwrap();
    assert!(results.len() >= 10);
    for r in results {
        assert!(r["features"].is_string() && r["classifier"].is_string() && r["accuracy"].is_number(), "{r}");
    }
}

#[test]
fn a_null_class_of_non_signs_makes_them_unknown() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    synth(&data, "frames");
    let model = tmp.path().join("m.json");
    // No non-signs yet: said, with how to make some.
    fails_with(&train(&data, &model, &["--classifier", "dtw", "--null-class"]), "--non-signs");
    let with = tmp.path().join("with");
    let d = data.to_str().unwrap();
    synth_of(&with, "frames", "ABOVE", "1", &["--non-signs", "6"]);
    std::fs::rename(with.join("unclassified"), data.join("unclassified")).unwrap();
    let o = train(&data, &model, &["--classifier", "dtw", "--null-class"]);
    assert!(o.status.success() && stderr(&o).contains("3 classes and 1 null class"), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(m["decision"]["null_classes"], serde_json::json!([3]), "{}", m["classes"]);
    let recognise = |take: &str| {
        let o = mudra(&["recognize", model.to_str().unwrap(), &format!("{d}/{take}"), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let fidget = recognise("unclassified/p1_01");
    assert!(fidget["label"].is_null() && fidget["best"] == "unclassified", "{fidget}");
    assert!(fidget["rejected_because"].as_str().unwrap().contains("no gesture"), "{fidget}");
    assert_eq!(recognise("ARISE/p1_02")["label"], "ARISE");
}

#[test]
fn recognize_mp4_and_mimic() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    synth(&data, "mp4");
    let model = tmp.path().join("m.json");
    let o = train(&data, &model, &[]);
    assert!(o.status.success(), "train failed: {}", stderr(&o));
    let video = data.join("ARISE").join("p1_01.mp4");
    let robot = tmp.path().join("robot");
    let o = mudra(&[
        "recognize",
        model.to_str().unwrap(),
        video.to_str().unwrap(),
        "--mimic",
        robot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "recognize failed: {}", stderr(&o));
    assert!(stdout(&o).starts_with("ARISE"), "{}", stdout(&o));
    assert!(robot.join("ARISE.csv").is_file() && robot.join("ARISE.gif").is_file());
    let o = mudra(&["motion", "check", robot.join("ARISE.csv").to_str().unwrap()]);
    assert!(o.status.success(), "motion check failed: {}", stderr(&o));
}

#[test]
fn bad_models_are_refused_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |n: &str| tmp.path().join(n).to_string_lossy().into_owned();
    std::fs::write(p("video.mp4"), b"").unwrap();
    fails_with(&mudra(&["recognize", &p("missing.json"), &p("video.mp4")]), "missing.json");
    std::fs::write(p("text.json"), "hello").unwrap();
    fails_with(&mudra(&["recognize", &p("text.json"), &p("video.mp4")]), "not a mudra model file");
    std::fs::write(p("other.json"), r#"{"format":"mudra-model","version":99}"#).unwrap();
    fails_with(&mudra(&["recognize", &p("other.json"), &p("video.mp4")]), "version 99");
    std::fs::write(p("cut.json"), r#"{"format":"mudra-model","version":1,"classes":[]}"#).unwrap();
    fails_with(&mudra(&["recognize", &p("cut.json"), &p("video.mp4")]), "corrupt");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |n: &str| tmp.path().join(n).to_string_lossy().into_owned();
    fails_with(&mudra(&["evaluate", &p("nowhere")]), "not found");
    std::fs::create_dir_all(tmp.path().join("empty")).unwrap();
    fails_with(&mudra(&["evaluate", &p("empty")]), "no class folders");
    std::fs::create_dir_all(tmp.path().join("oneclass/A")).unwrap();
    fails_with(&mudra(&["train", &p("oneclass"), "-o", &p("m.json")]), "holds no samples");
    fails_with(&mudra(&["features", &p("nothing.mp4")]), "nothing.mp4");
    fails_with(&mudra(&["features", "x.mp4", "--bins", "0"]), "bins");
    fails_with(&mudra(&["features", "x.mp4", "--features", "fourier", "--cutoff", "0"]), "cutoff");
    // Hand shapes need the hand models' landmarks, which the classical tracker has not.
    fails_with(
        &mudra(&["features", "x.mp4", "--features", "handshape", "--tracker", "classical"]),
        "--tracker learned",
    );
    // A bench too short for the live figures fails before any timing runs.
    let started = std::time::Instant::now();
    fails_with(&mudra(&["bench", "--live-seconds", "5"]), "give at least 10");
    assert!(started.elapsed().as_secs() < 5, "the bench timed stages before refusing its argument");
    fails_with(&mudra(&["train", &p("nowhere"), "-o", &p("m.json"), "--classifier", "nope"]), "not found");
    // A series class with a single sample cannot be cross-validated.
    for (c, n) in [("A", 2), ("B", 1)] {
        std::fs::create_dir_all(tmp.path().join("series").join(c)).unwrap();
        for i in 0..n {
            std::fs::write(tmp.path().join(format!("series/{c}/{i}.txt")), "1 2\n3 4\n5 6\n").unwrap();
        }
    }
    fails_with(&mudra(&["evaluate", &p("series"), "--folds", "2"]), "class 'B' has 1 sample");
    // A text series with a non-number names the line.
    std::fs::write(p("bad.txt"), "1 2\n3 x\n").unwrap();
    fails_with(&mudra(&["features", &p("bad.txt")]), "line 2");
    // Tracker settings files: missing, not JSON, a field out of range.
    let series = p("series");
    let tracked =
        |cfg: &str| mudra(&["evaluate", &series, "--features", "fingertip", "--tracker-config", cfg]);
    fails_with(&tracked(&p("none.json")), "none.json");
    std::fs::write(p("t1.json"), "{\"diff_radius\": ").unwrap();
    fails_with(&tracked(&p("t1.json")), "not a tracker config");
    std::fs::write(p("t2.json"), "{\"hand_candidates\": 0}").unwrap();
    fails_with(&tracked(&p("t2.json")), "hand_candidates");
    std::fs::write(p("t3.json"), "{\"diff_radius\": 9}").unwrap();
    fails_with(&tracked(&p("t3.json")), "diff_radius");
}

#[test]
fn evaluate_refuses_a_single_class_unless_negatives_are_tested() {
    let tmp = tempfile::tempdir().unwrap();
    let write = |class: &str, n: usize| {
        std::fs::create_dir_all(tmp.path().join("one").join(class)).unwrap();
        for i in 0..n {
            let rows: String = (0..6).map(|t| format!("{} {}\n", t * (i + 1), 2 * t + i)).collect();
            std::fs::write(tmp.path().join(format!("one/{class}/{i}.txt")), rows).unwrap();
        }
    };
    write("WAVE", 4);
    let dir = tmp.path().join("one").to_string_lossy().into_owned();
    let o = mudra(&["evaluate", &dir, "--classifier", "nn-euclidean,dtw", "-q"]);
    fails_with(&o, "only one class (WAVE): a recogniser needs at least two classes to tell apart");
    assert!(!stdout(&o).contains("100"), "printed a result: {}", stdout(&o));
    // Named negatives do not count as a second class...
    write("noise", 2);
    let o = mudra(&["evaluate", &dir, "--classifier", "dtw", "--negative", "noise", "-q"]);
    assert!(o.status.success(), "one class with negatives to reject is a test of rejection: {}", stderr(&o));
    assert!(stdout(&o).contains("noise"), "{}", stdout(&o));
    // ...and without --negative a second folder is a second class.
    let o = mudra(&["evaluate", &dir, "--classifier", "dtw", "-q"]);
    assert!(o.status.success(), "two classes: {}", stderr(&o));
}

#[test]
fn a_class_of_one_sample_trains_with_a_note_or_a_clear_refusal() {
    let tmp = tempfile::tempdir().unwrap();
    for (class, n) in [("WAVE", 1), ("CIRCLE", 3)] {
        std::fs::create_dir_all(tmp.path().join("d").join(class)).unwrap();
        for i in 0..n {
            let rows: String = (0..8).map(|t| format!("{} {}\n", t * (i + 1), (t * t) % 5 + i)).collect();
            std::fs::write(tmp.path().join(format!("d/{class}/{i}.txt")), rows).unwrap();
        }
    }
    let (dir, model) = (tmp.path().join("d"), tmp.path().join("m.json"));
    let (dir, model) = (dir.to_str().unwrap(), model.to_str().unwrap());
    // Per-class thresholds: the model is written, and the class that has none is named.
    let o = mudra(&["train", dir, "-o", model, "--classifier", "dtw"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("note: class `WAVE` has 1 training sample") && !e.contains("`CIRCLE`"), "{e}");
    // Without rejection there is nothing to note.
    let o = mudra(&["train", dir, "-o", model, "--classifier", "dtw", "--no-reject"]);
    assert!(o.status.success() && !stderr(&o).contains("note:"), "{}", stderr(&o));
    // The cross-validated ratio rule cannot be calibrated: refused, with the class and the way out.
    let o = mudra(&["train", dir, "-o", model, "--classifier", "dtw-ratio"]);
    fails_with(&o, "class `WAVE` has 1): add samples to it, or train without rejection (`--no-reject`)");
    // Cross-validation cannot test it either, and says what to do instead.
    fails_with(&mudra(&["evaluate", dir, "--classifier", "dtw", "-q"]), "add samples to it, or test on");
    // With a second sample it can: the best pair is the best a trained model (with its rejection) does.
    std::fs::copy(tmp.path().join("d/CIRCLE/1.txt"), tmp.path().join("d/WAVE/1.txt")).unwrap();
    let o = mudra(&["evaluate", dir, "--classifier", "nn-euclidean,dtw", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let best = stdout(&o).lines().find(|l| l.starts_with("best: ")).map(str::to_owned);
    assert!(best.as_ref().is_some_and(|l| l.contains("% with rejection, ")), "{}", stdout(&o));
}

/// A series dataset of `UP` and `DOWN` strokes (`n` of each, 2-D points), in `dir`.
fn strokes(dir: &Path, n: usize) {
    for (class, sign) in [("UP", 1.0), ("DOWN", -1.0)] {
        std::fs::create_dir_all(dir.join(class)).unwrap();
        for i in 0..n {
            let wobble = 0.02 * i as f64;
            let rows: String =
                (0..20).map(|t| format!("{:.3} {:.3}\n", wobble * (t % 3) as f64, sign * t as f64)).collect();
            std::fs::write(dir.join(format!("{class}/{i}.txt")), rows).unwrap();
        }
    }
}

#[test]
fn unusable_series_are_left_out_by_name_or_refused_with_strict() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("d");
    strokes(&data, 4);
    // The first sample of UP is unreadable (bytes that are no numbers), one of DOWN empty.
    std::fs::write(data.join("UP/0-corrupt.txt"), [0xff, 0xfe, 0x00, 0x12, b'\n', 0x80]).unwrap();
    std::fs::write(data.join("DOWN/empty.txt"), "").unwrap();
    let (dir, model) = (data.to_str().unwrap(), tmp.path().join("m.json"));
    let model = model.to_str().unwrap();
    let o = mudra(&["train", dir, "-o", model, "--features", "path", "-q"]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("warning: 2 of 10 training samples could not be used and were left out"), "{e}");
    assert!(e.contains("left out UP/0-corrupt.txt: ") && e.contains("left out DOWN/empty.txt: "), "{e}");
    // No --classifier: the choice is printed with the candidates' figures and kept in the model,
    // and it is one that tells an upward stroke from a downward one.
    assert!(e.contains("chose ") && e.contains("bhattacharyya"), "{e}");
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(model).unwrap()).unwrap();
    assert_eq!(m["left_out"].as_array().map(Vec::len), Some(2), "{}", m["left_out"]);
    assert_eq!(m["trained_on"]["samples"], 8);
    let chosen = m["chosen"]["classifier"].as_str().unwrap();
    let figures = m["chosen"]["candidates"].as_array().unwrap();
    let of = |name: &str| figures.iter().find(|c| c["classifier"] == name).unwrap()["accuracy"].as_f64();
    assert_eq!(of(chosen), Some(1.0), "{figures:?}");
    assert!(of("bhattacharyya").unwrap() < 1.0, "the Gaussian of the points cannot tell up from down");
    let o = mudra(&["recognize", model, data.join("DOWN/2.txt").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["best"], "DOWN", "{v}");
    // --strict refuses, naming both.
    let o = mudra(&["train", dir, "-o", model, "--features", "path", "--classifier", "dtw", "--strict"]);
    fails_with(&o, "2 of 10 training samples could not be used (mend or remove them)");
    assert!(
        stderr(&o).contains("UP/0-corrupt.txt") && stderr(&o).contains("DOWN/empty.txt"),
        "{}",
        stderr(&o)
    );
    // evaluate leaves them out too, and its JSON lists them.
    let o = mudra(&["evaluate", dir, "--features", "path", "--classifier", "dtw", "--json", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("left out UP/0-corrupt.txt"), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> =
        r["left_out"].as_array().unwrap().iter().map(|l| l["sample"].as_str().unwrap()).collect();
    assert_eq!(names, ["DOWN/empty.txt", "UP/0-corrupt.txt"]);
    assert_eq!(r["results"][0]["accuracy"], 1.0, "{}", r["results"][0]);
    let o = mudra(&["evaluate", dir, "--features", "path", "--classifier", "dtw", "--strict", "-q"]);
    fails_with(&o, "2 of 10 dataset samples could not be used");
    // A class left with no usable sample is named, with what to do.
    std::fs::create_dir_all(data.join("FLAT")).unwrap();
    std::fs::write(data.join("FLAT/0.txt"), "").unwrap();
    let o = mudra(&["train", dir, "-o", model, "--features", "path", "--classifier", "dtw"]);
    fails_with(&o, "`FLAT` has 0 usable of 1; mend the samples named above, add samples to the class");
}

#[test]
fn unusable_videos_are_left_out_by_name_or_refused_with_strict() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    synth_of(&data, "mp4", "ABOVE,ACROSS", "2", &[]);
    // A file that is no video, and an empty one.
    std::fs::write(data.join("ABOVE/corrupt.mp4"), b"this is not an mp4 file at all").unwrap();
    std::fs::write(data.join("ACROSS/empty.mp4"), b"").unwrap();
    let model = tmp.path().join("m.json");
    let o = train(&data, &model, &["--classifier", "nn-euclidean"]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("warning: 2 of 6 training samples could not be used and were left out"), "{e}");
    assert!(e.contains("left out ABOVE/corrupt.mp4: ") && e.contains("left out ACROSS/empty.mp4: "), "{e}");
    let o = train(&data, &model, &["--classifier", "nn-euclidean", "--strict"]);
    fails_with(&o, "2 of 6 training samples could not be used (mend or remove them)");
    assert!(stderr(&o).contains("corrupt.mp4") && stderr(&o).contains("empty.mp4"), "{}", stderr(&o));
}

#[test]
fn features_of_a_tracked_video_keep_its_track_in_the_track_cache() {
    if !have_ffmpeg() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    synth_of(&data, "mp4", "ABOVE", "1", &[]);
    let video = std::fs::read_dir(data.join("ABOVE")).unwrap().next().unwrap().unwrap().path();
    let cache = tmp.path().join("cache");
    let args = ["features", video.to_str().unwrap(), "--features", "fingertip", "--tracker", "classical"];
    let run = |cache: Option<&Path>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_mudra"));
        c.args(args).env_remove(mudra::pipeline::TRACK_CACHE_ENV);
        if let Some(dir) = cache {
            c.env(mudra::pipeline::TRACK_CACHE_ENV, dir);
        }
        let o = c.output().expect("mudra runs");
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let plain = run(None);
    assert_eq!(run(Some(&cache)), plain, "the features are the same through the cache");
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1, "one track kept");
    assert_eq!(run(Some(&cache)), plain, "and the same when read back");
}
