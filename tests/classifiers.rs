//! The distance classifiers: Bhattacharyya between Gaussian fits (System A) and nearest neighbour
//! on the frame-mean feature (System B), against closed forms and toy sets.

use mudra::Sequence;
use mudra::classify::bhattacharyya::{
    BhattacharyyaConfig, BhattacharyyaModel, BhattacharyyaVariant, bhattacharyya,
};
use mudra::classify::distance::Metric;
use mudra::classify::gaussian::{Gaussian, Regularisation};
use mudra::classify::nearest::{NearestConfig, NearestModel, NearestTarget};
use mudra::classify::{Classifier, Labelled, ScoreKind};
use mudra::decision::decided;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TINY: Regularisation = Regularisation::AbsoluteRidge { epsilon: 1e-14 };

fn seq(dim: usize, v: &[f64]) -> Sequence {
    Sequence::from_vec(dim, v.to_vec()).unwrap()
}

fn sample_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0))
}

/// Histogram-like rows: non-negative, summing to 1, bin `empty` never votes, class-specific peak.
fn histogram_gesture(rng: &mut ChaCha8Rng, class: usize, frames: usize, bins: usize) -> Sequence {
    let empty = bins - 1;
    let mut data = Vec::new();
    for _ in 0..frames {
        let mut h: Vec<f64> = (0..bins)
            .map(|b| {
                if b == empty {
                    0.0
                } else {
                    let peak = if b % 5 == class { 4.0 } else { 1.0 };
                    peak * (0.5 + rng.random::<f64>())
                }
            })
            .collect();
        let s: f64 = h.iter().sum();
        h.iter_mut().for_each(|v| *v /= s);
        data.extend(h);
    }
    Sequence::from_vec(bins, data).unwrap()
}

fn toy_set(seed: u64, per_class: usize) -> (Vec<String>, Vec<Sequence>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let classes: Vec<String> = ["above", "below", "arise"].iter().map(|s| s.to_string()).collect();
    let mut seqs = Vec::new();
    let mut labels = Vec::new();
    for c in 0..classes.len() {
        for _ in 0..per_class {
            seqs.push(histogram_gesture(&mut rng, c, 30, 18));
            labels.push(c);
        }
    }
    (classes, seqs, labels)
}

#[test]
fn identical_gaussians_are_at_distance_zero() {
    let (_, seqs, _) = toy_set(1, 1);
    for v in [BhattacharyyaVariant::Standard, BhattacharyyaVariant::SystemA] {
        let g = Gaussian::fit(&seqs[0], Regularisation::default()).unwrap();
        assert_eq!(bhattacharyya(&g, &g, v).unwrap(), 0.0);
    }
}

#[test]
fn one_dimensional_closed_form() {
    let a = [0.3, 1.2, -0.7, 2.0, 0.1, 0.9];
    let b = [3.1, 2.2, 4.0, 2.9, 3.6];
    let (m1, v1) = sample_var(&a);
    let (m2, v2) = sample_var(&b);
    let want = (m1 - m2).powi(2) / (4.0 * (v1 + v2)) + 0.5 * ((v1 + v2) / (2.0 * (v1 * v2).sqrt())).ln();
    let ga = Gaussian::fit(&seq(1, &a), TINY).unwrap();
    let gb = Gaussian::fit(&seq(1, &b), TINY).unwrap();
    let got = bhattacharyya(&ga, &gb, BhattacharyyaVariant::Standard).unwrap();
    assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
}

#[test]
fn two_dimensional_hand_computed() {
    // S1 = [[2,1],[1,2]], S2 = [[2,-1],[-1,2]], S = 2 I, m1 - m2 = (1, 2):
    // Mahalanobis = 5/2, det S = 4, det S1 = det S2 = 3.
    let g1 = Gaussian::new(vec![0.0, 0.0], &[2.0, 1.0, 1.0, 2.0]).unwrap();
    let g2 = Gaussian::new(vec![-1.0, -2.0], &[2.0, -1.0, -1.0, 2.0]).unwrap();
    let logdet = 0.5 * (4.0f64 / 3.0).ln();
    let std = bhattacharyya(&g1, &g2, BhattacharyyaVariant::Standard).unwrap();
    assert!((std - (2.5 / 8.0 + logdet)).abs() < 1e-14);
    let sys_a = bhattacharyya(&g1, &g2, BhattacharyyaVariant::SystemA).unwrap();
    assert!((sys_a - (2.5 + logdet)).abs() < 1e-14);
}

#[test]
fn symmetric_and_system_a_relation() {
    let (_, seqs, _) = toy_set(2, 2);
    let gs: Vec<Gaussian> =
        seqs.iter().map(|s| Gaussian::fit(s, Regularisation::default()).unwrap()).collect();
    for a in &gs {
        for b in &gs {
            let ab = bhattacharyya(a, b, BhattacharyyaVariant::Standard).unwrap();
            let ba = bhattacharyya(b, a, BhattacharyyaVariant::Standard).unwrap();
            assert!((ab - ba).abs() <= 1e-10 * ab.max(1e-300), "{ab} vs {ba}");
            // Standard = M/8 + L and SystemA = M + L; L is the distance once b is moved onto a's mean.
            let sa = bhattacharyya(a, b, BhattacharyyaVariant::SystemA).unwrap();
            let b_at_a = Gaussian::new(a.mean().to_vec(), &b.covariance()).unwrap();
            let ld = bhattacharyya(a, &b_at_a, BhattacharyyaVariant::Standard).unwrap();
            let maha8 = ab - ld;
            assert!((sa - (8.0 * maha8 + ld)).abs() < 1e-9 * sa.max(1.0), "{sa} {ab} {ld}");
        }
    }
}

#[test]
fn singular_covariances_stay_finite() {
    let (_, seqs, _) = toy_set(3, 2);
    // A constant column next to varying ones, a one-frame gesture, an all-zero gesture.
    let constant_col = seq(3, &[0.5, 0.2, 0.3, 0.5, 0.4, 0.1, 0.5, 0.1, 0.4, 0.5, 0.3, 0.2]);
    let one_frame = seq(3, &[0.2, 0.3, 0.5]);
    let zeros = seq(3, &[0.0; 12]);
    for reg in [
        Regularisation::default(),
        Regularisation::AbsoluteRidge { epsilon: 1e-6 },
        Regularisation::Shrinkage { lambda: 0.2 },
    ] {
        let g: Vec<Gaussian> =
            [&constant_col, &one_frame, &zeros].iter().map(|s| Gaussian::fit(s, reg).unwrap()).collect();
        for a in &g {
            for b in &g {
                for v in [BhattacharyyaVariant::Standard, BhattacharyyaVariant::SystemA] {
                    let d = bhattacharyya(a, b, v).unwrap();
                    assert!(d.is_finite() && d >= 0.0, "{d}");
                }
            }
        }
        // Histograms summing to one with a never-voting bin (covariance singular twice over).
        let h: Vec<Gaussian> = seqs.iter().map(|s| Gaussian::fit(s, reg).unwrap()).collect();
        let d = bhattacharyya(&h[0], &h[3], BhattacharyyaVariant::Standard).unwrap();
        assert!(d.is_finite() && d > 0.0);
    }
}

#[test]
fn bhattacharyya_classifies_toy_set_and_rejects_far_gesture() {
    let (classes, seqs, labels) = toy_set(4, 8);
    let (train, test): (Vec<usize>, Vec<usize>) = (0..seqs.len()).partition(|i| i % 8 < 6);
    let tr_seqs: Vec<Sequence> = train.iter().map(|&i| seqs[i].clone()).collect();
    let tr_labels: Vec<usize> = train.iter().map(|&i| labels[i]).collect();
    let data = Labelled { classes: &classes, sequences: &tr_seqs, labels: &tr_labels };
    for variant in [BhattacharyyaVariant::Standard, BhattacharyyaVariant::SystemA] {
        // k = 10: with 6 training gestures a class's spread is a rough estimate, and an
        // in-class gesture may lie just beyond mean + 3 sd.
        let model = decided(
            BhattacharyyaConfig { variant, ..Default::default() }.fit(&data).unwrap(),
            &data,
            Some(10.0),
        )
        .unwrap();
        assert_eq!(model.classes(), &classes[..]);
        for &i in &test {
            let p = model.predict(&seqs[i]).unwrap();
            assert_eq!(p.kind, ScoreKind::Distance);
            assert_eq!(p.best, labels[i]);
            assert_eq!(p.label, Some(labels[i]), "{p:?}");
            let all = model.template_distances(&seqs[i]).unwrap();
            assert_eq!(all.len(), tr_seqs.len());
            // The batched kernel (18 templates: two batches of 8, one padded batch of 4) agrees
            // with the one-pair function.
            let g = Gaussian::fit(&seqs[i], Regularisation::default()).unwrap();
            for (t, d) in model.templates().iter().zip(&all) {
                let single = bhattacharyya(&g, t, variant).unwrap();
                assert!((single - d).abs() <= 1e-12 * single.max(1.0), "{single} vs {d}");
            }
            for (c, s) in p.scores.iter().enumerate() {
                let min = all
                    .iter()
                    .zip(&tr_labels)
                    .filter(|(_, l)| **l == c)
                    .map(|(d, _)| *d)
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(*s, min);
            }
        }
        // A gesture from elsewhere: one bin carries everything.
        let mut far = vec![0.0; 30 * 18];
        far.chunks_exact_mut(18).enumerate().for_each(|(k, r)| {
            r[17] = 0.9 + 0.001 * k as f64;
            r[0] = 0.1 - 0.001 * k as f64;
        });
        let p = model.predict(&seq(18, &far)).unwrap();
        assert_eq!(p.label, None, "{p:?}");
        assert!(p.threshold.is_some());
        let always = BhattacharyyaConfig { variant, ..Default::default() }.fit(&data).unwrap();
        let p = decided(always, &data, None).unwrap().predict(&seq(18, &far)).unwrap();
        assert!(p.label.is_some());
    }
}

#[test]
fn nearest_classifies_toy_set_and_rejects_far_gesture() {
    let (classes, seqs, labels) = toy_set(5, 8);
    let (train, test): (Vec<usize>, Vec<usize>) = (0..seqs.len()).partition(|i| i % 8 < 6);
    let tr_seqs: Vec<Sequence> = train.iter().map(|&i| seqs[i].clone()).collect();
    let tr_labels: Vec<usize> = train.iter().map(|&i| labels[i]).collect();
    let data = Labelled { classes: &classes, sequences: &tr_seqs, labels: &tr_labels };
    let mut far = vec![0.0; 30 * 18];
    far.chunks_exact_mut(18).for_each(|r| r[17] = 1.0);
    for metric in [Metric::Euclidean, Metric::CityBlock, Metric::Minkowski { p: 3.0 }, Metric::Chebyshev] {
        for target in [NearestTarget::Sample, NearestTarget::ClassMean] {
            let model =
                decided(NearestConfig { metric, target }.fit(&data).unwrap(), &data, Some(10.0)).unwrap();
            for &i in &test {
                let p = model.predict(&seqs[i]).unwrap();
                assert_eq!(p.label, Some(labels[i]), "{metric:?} {target:?} {p:?}");
            }
            let p = model.predict(&seq(18, &far)).unwrap();
            assert_eq!(p.label, None, "{metric:?} {target:?} {p:?}");
            let d = model.distances(&seqs[test[0]]).unwrap();
            let n = if target == NearestTarget::Sample { tr_seqs.len() } else { classes.len() };
            assert_eq!(d.len(), n);
        }
    }
}

#[test]
fn nearest_scores_are_distances_to_means() {
    let classes = vec!["a".to_string(), "b".to_string()];
    // Frame means: (0,0), (2,0) for class a; (10,0) for class b.
    let seqs = vec![seq(2, &[-1.0, 0.0, 1.0, 0.0]), seq(2, &[2.0, 0.0]), seq(2, &[10.0, 1.0, 10.0, -1.0])];
    let labels = vec![0, 0, 1];
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let q = seq(2, &[4.0, 0.0]);
    let sample = NearestConfig::default().fit(&data).unwrap();
    assert_eq!(sample.score(&q).unwrap(), vec![2.0, 6.0]);
    let mean =
        NearestConfig { target: NearestTarget::ClassMean, metric: Metric::CityBlock }.fit(&data).unwrap();
    assert_eq!(mean.score(&q).unwrap(), vec![3.0, 6.0]);
    // Class b has a single sample: it trains, without a threshold.
    let with_rej = decided(NearestConfig::default().fit(&data).unwrap(), &data, Some(3.0)).unwrap();
    assert_eq!(with_rej.decision.thresholds.as_ref().unwrap().thresholds[1], None);
    let bh = decided(BhattacharyyaConfig::default().fit(&data).unwrap(), &data, Some(3.0)).unwrap();
    assert_eq!(bh.decision.thresholds.as_ref().unwrap().thresholds[1], None);
    assert_eq!(bh.predict(&seq(2, &[10.0, 0.5, 10.0, -0.5])).unwrap().label, Some(1));
}

#[test]
fn metrics_on_known_vectors() {
    let a = [1.0, 2.0, 3.0, -1.0];
    let b = [2.0, 0.0, 3.5, 1.0];
    // |diffs| = 1, 2, 0.5, 2
    assert_eq!(Metric::CityBlock.distance(&a, &b).unwrap(), 5.5);
    assert_eq!(Metric::Euclidean.distance(&a, &b).unwrap(), 9.25f64.sqrt());
    assert_eq!(Metric::Chebyshev.distance(&a, &b).unwrap(), 2.0);
    let m4 = Metric::Minkowski { p: 4.0 }.distance(&a, &b).unwrap();
    assert!((m4 - (1.0f64 + 16.0 + 0.0625 + 16.0).powf(0.25)).abs() < 1e-12);
    assert_eq!(
        Metric::Minkowski { p: 1.0 }.distance(&a, &b).unwrap(),
        Metric::CityBlock.distance(&a, &b).unwrap()
    );
    assert_eq!(
        Metric::Minkowski { p: 2.0 }.distance(&a, &b).unwrap(),
        Metric::Euclidean.distance(&a, &b).unwrap()
    );
    let m_big = Metric::Minkowski { p: 200.0 }.distance(&a, &b).unwrap();
    assert!((2.0..2.01).contains(&m_big));
    assert!(Metric::Minkowski { p: 0.5 }.validate().is_err());
    assert!(Metric::Minkowski { p: f64::INFINITY }.validate().is_err());
}

#[test]
fn serde_round_trip_predicts_identically() {
    let (classes, seqs, labels) = toy_set(6, 4);
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let bh = BhattacharyyaConfig {
        variant: BhattacharyyaVariant::SystemA,
        regularisation: Regularisation::Shrinkage { lambda: 0.1 },
    }
    .fit(&data)
    .unwrap();
    let json = serde_json::to_string(&bh).unwrap();
    assert!(json.contains("\"system_a\"") && json.contains("\"kind\":\"shrinkage\""), "{json:.300}");
    let back: BhattacharyyaModel = serde_json::from_str(&json).unwrap();
    let nn = NearestConfig { metric: Metric::Minkowski { p: 3.0 }, ..Default::default() }.fit(&data).unwrap();
    let json_nn = serde_json::to_string(&nn).unwrap();
    assert!(json_nn.contains("\"kind\":\"minkowski\""));
    let back_nn: NearestModel = serde_json::from_str(&json_nn).unwrap();
    for s in &seqs {
        assert_eq!(bh.score(s).unwrap(), back.score(s).unwrap());
        assert_eq!(nn.score(s).unwrap(), back_nn.score(s).unwrap());
    }
    // Configs read from hand-written JSON, defaults filled in (a version-1 `rejection_k` is
    // ignored: rejection is the decision stage's now).
    let cfg: BhattacharyyaConfig = serde_json::from_str(r#"{"variant": "standard"}"#).unwrap();
    assert_eq!(cfg, BhattacharyyaConfig::default());
    let cfg: NearestConfig = serde_json::from_str(
        r#"{"metric": {"kind": "chebyshev"}, "target": "class_mean", "rejection_k": null}"#,
    )
    .unwrap();
    assert_eq!((cfg.metric, cfg.target), (Metric::Chebyshev, NearestTarget::ClassMean));
    // A corrupt file is an error, not a later panic.
    let broken = json.replacen("\"dim\":18", "\"dim\":17", 1);
    assert!(serde_json::from_str::<BhattacharyyaModel>(&broken).is_err());
}

#[test]
fn bad_inputs_are_errors() {
    let classes = vec!["a".to_string(), "b".to_string()];
    let s2 = seq(2, &[0.0, 1.0, 1.0, 0.0]);
    let s3 = seq(3, &[0.0, 1.0, 1.0]);
    let fit_both = |seqs: &[Sequence], labels: &[usize]| -> Vec<String> {
        let data = Labelled { classes: &classes, sequences: seqs, labels };
        vec![
            BhattacharyyaConfig::default().fit(&data).unwrap_err().to_string(),
            NearestConfig::default().fit(&data).unwrap_err().to_string(),
        ]
    };
    for e in fit_both(&[], &[]) {
        assert!(e.contains("empty"), "{e}");
    }
    for e in fit_both(&[s2.clone(), s2.clone()], &[0, 2]) {
        assert!(e.contains("label 2"), "{e}");
    }
    for e in fit_both(&[s2.clone(), s2.clone()], &[0, 0]) {
        assert!(e.contains("class b"), "{e}");
    }
    for e in fit_both(&[s2.clone(), s3.clone()], &[0, 1]) {
        assert!(e.contains("values"), "{e}");
    }
    for e in fit_both(&[s2.clone(), Sequence::new(2)], &[0, 1]) {
        assert!(e.contains("empty sequence"), "{e}");
    }
    for e in fit_both(&[s2.clone(), seq(2, &[f64::NAN, 0.0])], &[0, 1]) {
        assert!(e.contains("non-finite"), "{e}");
    }
    let data = Labelled { classes: &classes, sequences: &[s2.clone(), s2.clone()], labels: &[0, 1] };
    let bh = BhattacharyyaConfig::default().fit(&data).unwrap();
    let nn = NearestConfig::default().fit(&data).unwrap();
    let models: [&dyn Classifier; 2] = [&bh, &nn];
    for m in models {
        assert!(m.score(&s3).unwrap_err().to_string().contains("trained on 2"));
        assert!(m.score(&Sequence::new(2)).is_err());
    }
    assert!(bh.template_distances(&s3).is_err());
    assert!(decided(bh.clone(), &data, Some(-1.0)).is_err());
    assert!(
        BhattacharyyaConfig { regularisation: Regularisation::Ridge { epsilon: 0.0 }, ..Default::default() }
            .validate()
            .is_err()
    );
    assert!(
        NearestConfig { metric: Metric::Minkowski { p: f64::NAN }, ..Default::default() }.fit(&data).is_err()
    );
    assert!(Gaussian::new(vec![0.0, 0.0], &[1.0, 2.0, 2.0, 1.0]).is_err());
    assert!(Gaussian::new(vec![0.0], &[1.0, 0.0]).is_err());
}
