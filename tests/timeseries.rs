//! Time-series gestures: the `.ts` and text-series readers, series features and DTW 1-NN, on
//! small inline data and (when `../shared` is there) on the real UEA and EgoGestAR files.
//!
//! The accuracy and speed figures come from the ignored tests:
//! `cargo test --release --test integration timeseries:: -- --ignored --nocapture`.

use crate::common;

use std::path::{Path, PathBuf};

use mudra::Sequence;
use mudra::classify::Labelled;
use mudra::classify::dtw::{Band, DtwConfig, dtw_distance, lb_keogh, lb_kim};
use mudra::dataset::timeseries::{parse_ts, read_text_series, read_ts_dataset, read_ts_file};
use mudra::decision::decided;
use mudra::features::series::SeriesFeature;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SMALL_TS: &str = "\
# A two-channel toy problem.
@problemName Toy
@timeStamps false
@missing false
@univariate false
@dimensions 2
@equalLength false
@classLabel true up down
@data
1,2,3:10,20,30:up
# a comment between cases
3,2,1,0:30,20,10,0:down

  4, 5:  40,50 :up
";

#[test]
fn parses_a_small_multivariate_ts_file() {
    let d = parse_ts(SMALL_TS, Path::new("toy.ts")).unwrap();
    assert_eq!(d.problem.as_deref(), Some("Toy"));
    assert_eq!(d.classes, vec!["up", "down"]);
    assert_eq!(d.labels, vec![0, 1, 0]);
    assert_eq!(d.sequences.len(), 3);
    let s = &d.sequences[1];
    assert_eq!((s.len(), s.dim()), (4, 2));
    assert_eq!(s.row(0), &[3.0, 30.0]);
    assert_eq!(s.row(3), &[0.0, 0.0]);
    assert_eq!(d.sequences[2].as_slice(), &[4.0, 40.0, 5.0, 50.0]);
}

#[test]
fn malformed_ts_line_names_file_and_line() {
    let bad = SMALL_TS.replace("3,2,1,0:30", "3,2,x,0:30");
    let e = parse_ts(&bad, Path::new("toy.ts")).unwrap_err().to_string();
    assert!(e.contains("toy.ts") && e.contains("line 12") && e.contains("\"x\""), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.ts");
    std::fs::write(&p, SMALL_TS.replace(":down", "")).unwrap();
    let e = read_ts_file(&p).unwrap_err().to_string();
    assert!(e.contains("bad.ts") && e.contains("line 12"), "{e}");
}

#[test]
fn ts_dataset_merges_classes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("Toy");
    std::fs::create_dir(&d).unwrap();
    std::fs::write(d.join("Toy_TRAIN.ts"), "@classLabel true a b\n@data\n1,2:a\n3,4:b\n").unwrap();
    std::fs::write(d.join("Toy_TEST.ts"), "@classLabel true b c a\n@data\n1,2:a\n3,4:c\n5,6:b\n").unwrap();
    let (train, test) = read_ts_dataset(&d).unwrap();
    assert_eq!(train.classes, vec!["a", "b", "c"]);
    assert_eq!(test.classes, train.classes);
    assert_eq!(train.labels, vec![0, 1]);
    assert_eq!(test.labels, vec![0, 2, 1]);
    assert!(read_ts_dataset(dir.path()).is_err());
}

#[test]
fn text_series_reader() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("3.txt");
    std::fs::write(&p, "3.015000e+02 4.164000e+02\n302.5, 417\n").unwrap();
    let s = read_text_series(&p).unwrap();
    assert_eq!(s.as_slice(), &[301.5, 416.4, 302.5, 417.0]);
    std::fs::write(&p, "1 2\n3 abc\n").unwrap();
    let e = read_text_series(&p).unwrap_err().to_string();
    assert!(e.contains("3.txt") && e.contains("line 2") && e.contains("\"abc\""), "{e}");
    std::fs::write(&p, "").unwrap();
    assert!(read_text_series(&p).unwrap_err().to_string().contains("empty"));
    std::fs::write(&p, "1 2\n3\n").unwrap();
    assert!(read_text_series(&p).is_err());
    assert!(read_text_series(dir.path().join("missing.txt")).is_err());
}

fn naive(a: &Sequence, b: &Sequence, band: Option<usize>) -> f64 {
    let (n, m) = (a.len(), b.len());
    let w = band.map_or(n.max(m), |w| w.max(n.abs_diff(m)));
    let mut dp = vec![vec![f64::INFINITY; m + 1]; n + 1];
    dp[0][0] = 0.0;
    for i in 1..=n {
        for j in 1..=m {
            if i.abs_diff(j) <= w {
                let c: f64 = a.row(i - 1).iter().zip(b.row(j - 1)).map(|(x, y)| (x - y).powi(2)).sum();
                dp[i][j] = c + dp[i - 1][j - 1].min(dp[i - 1][j]).min(dp[i][j - 1]);
            }
        }
    }
    dp[n][m].sqrt()
}

fn random_seq(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Sequence {
    Sequence::from_vec(d, (0..n * d).map(|_| rng.random_range(0.0..1.0)).collect()).unwrap()
}

#[test]
fn dtw_against_naive_and_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let d = rng.random_range(1..6);
        let (n, m) = (rng.random_range(1..40), rng.random_range(1..40));
        let (a, b) = (random_seq(&mut rng, n, d), random_seq(&mut rng, m, d));
        for band in [None, Some(0), Some(2), Some(5), Some(n.max(m))] {
            let got = dtw_distance(&a, &b, band);
            let want = naive(&a, &b, band);
            assert!((got - want).abs() <= 1e-12 * want.max(1.0), "{n}x{m} {band:?}: {got} vs {want}");
            assert!(lb_kim(&a, &b) <= got);
        }
        assert_eq!(dtw_distance(&a, &b, Some(n.max(m))), dtw_distance(&a, &b, None));
        let b2 = random_seq(&mut rng, n, d);
        for band in [None, Some(1), Some(4)] {
            assert!(lb_keogh(&a, &b2, band) <= dtw_distance(&a, &b2, band) * (1.0 + 1e-12));
        }
    }
}

#[test]
fn one_nn_toy_classification() {
    // Sines and ramps of varying length and phase.
    let classes = vec!["sine".to_string(), "ramp".to_string()];
    let mk = |c: usize, n: usize, shift: f64| {
        let v: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                if c == 0 { (6.0 * t + shift).sin() } else { 2.0 * t - 1.0 + 0.1 * shift }
            })
            .collect();
        Sequence::from_vec(1, v).unwrap()
    };
    let mut seqs = Vec::new();
    let mut labels = Vec::new();
    for k in 0..6 {
        for c in 0..2 {
            seqs.push(mk(c, 20 + 3 * k, 0.1 * k as f64));
            labels.push(c);
        }
    }
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let model = decided(
        DtwConfig { band: Some(Band::Fraction(0.2)), ..Default::default() }.fit(&data).unwrap(),
        &data,
        None,
    )
    .unwrap();
    assert_eq!(model.predict(&mk(0, 27, 0.25)).unwrap().label, Some(0));
    assert_eq!(model.predict(&mk(1, 33, 0.25)).unwrap().label, Some(1));
}

#[test]
fn series_features_properties() {
    let path: Vec<Vec<f64>> =
        (0..40).map(|i| vec![(i as f64 * 0.2).cos() * 50.0, (i as f64 * 0.2).sin() * 30.0]).collect();
    let moved: Vec<Vec<f64>> = path.iter().map(|p| vec![p[0] * 0.3 + 200.0, p[1] * 0.3 + 7.0]).collect();
    let f = SeriesFeature::Path { points: 32 };
    let a = f.apply(&Sequence::from_rows(&path).unwrap()).unwrap();
    let b = f.apply(&Sequence::from_rows(&moved).unwrap()).unwrap();
    assert!(a.as_slice().iter().zip(b.as_slice()).all(|(x, y)| (x - y).abs() < 1e-12));
    let line: Vec<Vec<f64>> = (0..10).map(|i| vec![3.0 * i as f64, 5.0]).collect();
    let codes = SeriesFeature::ChainCode { directions: 8, points: 16 }
        .apply(&Sequence::from_rows(&line).unwrap())
        .unwrap();
    assert_eq!((codes.len(), codes.dim()), (16, 1));
    assert!(codes.as_slice().iter().all(|v| *v == 0.0));
    let flat = Sequence::from_rows(&[vec![2.0, 1.0], vec![2.0, 5.0]]).unwrap();
    let z = SeriesFeature::ZNormalised.apply(&flat).unwrap();
    assert_eq!(z.as_slice(), &[0.0, -1.0, 0.0, 1.0]);
}

#[test]
fn gunpoint_counts() {
    let Some(data) = common::shared("data") else { return };
    let (train, test) = read_ts_dataset(data.join("uea/GunPoint")).unwrap();
    assert_eq!((train.sequences.len(), test.sequences.len()), (50, 150));
    assert_eq!(train.classes.len(), 2);
    assert_eq!(train.sequences[0].len(), 150);
    assert_eq!(train.sequences[0].dim(), 1);
    let (train, _) = read_ts_dataset(data.join("uea/BasicMotions")).unwrap();
    assert_eq!((train.sequences.len(), train.classes.len(), train.sequences[0].dim()), (40, 4, 6));
}

fn accuracy(cfg: &DtwConfig, train: Labelled, test: Labelled) -> f64 {
    let model = decided(cfg.fit(&train).unwrap(), &train, None).unwrap();
    let right =
        test.sequences.iter().zip(test.labels).filter(|(s, l)| model.predict(s).unwrap().best == **l).count();
    right as f64 / test.sequences.len() as f64
}

#[test]
#[ignore = "measurement: run with --release -- --ignored --nocapture"]
fn report_uea_accuracy() {
    let Some(data) = common::shared("data") else { return };
    for name in ["GunPoint", "BasicMotions"] {
        let (train, test) = read_ts_dataset(data.join("uea").join(name)).unwrap();
        for znormalise in [false, true] {
            for band in [
                None,
                Some(Band::Steps(0)),
                Some(Band::Fraction(0.03)),
                Some(Band::Fraction(0.05)),
                Some(Band::Fraction(0.1)),
                Some(Band::Fraction(0.2)),
            ] {
                let cfg = DtwConfig { band, znormalise };
                let t = std::time::Instant::now();
                let acc = accuracy(&cfg, train.labelled(), test.labelled());
                println!(
                    "{name} znorm={znormalise} band={band:?}: accuracy {acc:.4} ({:.2} s)",
                    t.elapsed().as_secs_f64()
                );
            }
        }
    }
}

/// Stratified k-fold assignment with a seed: each class's samples are shuffled and dealt out.
fn stratified_folds(labels: &[usize], k: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut fold = vec![0; labels.len()];
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    for c in 0..classes {
        let mut idx: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        idx.shuffle(&mut rng);
        for (r, i) in idx.into_iter().enumerate() {
            fold[i] = r % k;
        }
    }
    fold
}

#[test]
#[ignore = "measurement: run with --release -- --ignored --nocapture"]
fn report_egogestar_cv() {
    let Some(data) = common::shared("data") else { return };
    let root = data.join("egogestar/trajectories/train");
    let mut classes: Vec<String> =
        std::fs::read_dir(&root).unwrap().filter_map(|e| e.ok()?.file_name().into_string().ok()).collect();
    classes.sort();
    let mut raw = Vec::new();
    let mut labels = Vec::new();
    for (c, name) in classes.iter().enumerate() {
        let mut files: Vec<PathBuf> =
            std::fs::read_dir(root.join(name)).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            raw.push(read_text_series(&f).unwrap());
            labels.push(c);
        }
    }
    println!("EgoGestAR: {} trajectories, {} classes", raw.len(), classes.len());
    let folds = stratified_folds(&labels, 5, 42);
    for feature in [SeriesFeature::Path { points: 32 }, SeriesFeature::PathMotion { points: 32 }] {
        let seqs: Vec<Sequence> = raw.iter().map(|s| feature.apply(s).unwrap()).collect();
        for band in [None, Some(Band::Steps(2)), Some(Band::Steps(4)), Some(Band::Steps(8))] {
            let cfg = DtwConfig { band, znormalise: false };
            let t = std::time::Instant::now();
            let mut right = 0;
            for k in 0..5 {
                let pick = |test: bool| -> (Vec<Sequence>, Vec<usize>) {
                    (0..seqs.len())
                        .filter(|&i| (folds[i] == k) == test)
                        .map(|i| (seqs[i].clone(), labels[i]))
                        .unzip()
                };
                let (trs, trl) = pick(false);
                let (tes, tel) = pick(true);
                let training = Labelled { classes: &classes, sequences: &trs, labels: &trl };
                let model = decided(cfg.fit(&training).unwrap(), &training, None).unwrap();
                right += tes.iter().zip(&tel).filter(|(s, l)| model.predict(s).unwrap().best == **l).count();
            }
            println!(
                "EgoGestAR 5-fold (seed 42) {feature:?} band={band:?}: accuracy {:.4} ({:.2} s)",
                right as f64 / seqs.len() as f64,
                t.elapsed().as_secs_f64()
            );
        }
    }
}

#[test]
#[ignore = "measurement: run with --release -- --ignored --nocapture"]
fn report_dtw_speed() {
    let mut v: Vec<f64> = (0..7).map(|_| mudra::bench::dtw::dtw_us()).collect();
    println!("dtw_us runs: {v:?}");
    println!("dtw_us median of 7: {:.2}", mudra::util::stats::median(&mut v));
}
