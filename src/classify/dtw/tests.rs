use super::*;
use crate::decision::decided;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn naive(a: &Sequence, b: &Sequence, band: Option<usize>) -> f64 {
    let (n, m) = (a.len(), b.len());
    let w = band.map_or(n.max(m), |w| w.max(n.abs_diff(m))) as isize;
    let mut dp = vec![vec![f64::INFINITY; m + 1]; n + 1];
    dp[0][0] = 0.0;
    for i in 1..=n {
        for j in 1..=m {
            if (i as isize - j as isize).abs() > w {
                continue;
            }
            let c: f64 = a.row(i - 1).iter().zip(b.row(j - 1)).map(|(x, y)| (x - y) * (x - y)).sum();
            dp[i][j] = c + dp[i - 1][j - 1].min(dp[i - 1][j]).min(dp[i][j - 1]);
        }
    }
    dp[n][m].sqrt()
}

fn random_seq(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Sequence {
    Sequence::from_vec(d, (0..n * d).map(|_| rng.random_range(-1.0..1.0)).collect()).unwrap()
}

#[test]
fn matches_naive_on_random_cases() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for case in 0..300 {
        let d = 1 + case % 4;
        let (n, m) = (rng.random_range(1..25), rng.random_range(1..25));
        let (a, b) = (random_seq(&mut rng, n, d), random_seq(&mut rng, m, d));
        for band in [None, Some(0), Some(1), Some(3), Some(40)] {
            let (got, want) = (dtw_distance(&a, &b, band), naive(&a, &b, band));
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1.0),
                "case {case} {n}x{m} band {band:?}: {got} vs {want}"
            );
            if band.is_none() {
                assert!(lb_kim(&a, &b) <= got + 1e-12);
                if n == m {
                    assert!(lb_keogh(&a, &b, None) <= got + 1e-12);
                }
            } else if n == m {
                assert!(lb_keogh(&a, &b, band) <= got + 1e-12, "keogh {band:?}");
            }
        }
    }
}

#[test]
fn hand_cases() {
    let s = |v: &[f64]| Sequence::from_vec(1, v.to_vec()).unwrap();
    // [0 1 2] vs [0 0 1 2]: the repeated 0 warps for free.
    assert_eq!(dtw_distance(&s(&[0.0, 1.0, 2.0]), &s(&[0.0, 0.0, 1.0, 2.0]), None), 0.0);
    // [0 0] vs [1 1 1]: every path has at least 3 cells of cost 1.
    assert_eq!(dtw_distance(&s(&[0.0, 0.0]), &s(&[1.0, 1.0, 1.0]), None), 3f64.sqrt());
    // Band 0 on equal lengths is the Euclidean distance.
    assert_eq!(dtw_distance(&s(&[0.0, 1.0, 0.0]), &s(&[1.0, 0.0, 0.0]), Some(0)), 2f64.sqrt());
    assert_eq!(dtw_distance(&s(&[0.0, 1.0, 0.0]), &s(&[1.0, 0.0, 0.0]), None), 1.0);
    // Two channels: cost is the squared Euclidean distance of the vectors.
    let a = Sequence::from_vec(2, vec![0.0, 0.0]).unwrap();
    let b = Sequence::from_vec(2, vec![3.0, 4.0]).unwrap();
    assert_eq!(dtw_distance(&a, &b, None), 5.0);
    assert_eq!(dtw_distance(&a, &s(&[1.0]), None), f64::INFINITY);
}

#[test]
fn identity_symmetry_and_wide_band() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..50 {
        let (n, m) = (rng.random_range(1..20), rng.random_range(1..20));
        let (a, b) = (random_seq(&mut rng, n, 3), random_seq(&mut rng, m, 3));
        assert_eq!(dtw_distance(&a, &a, None), 0.0);
        assert_eq!(dtw_distance(&a, &a, Some(0)), 0.0);
        assert_eq!(dtw_distance(&a, &b, None), dtw_distance(&b, &a, None));
        assert_eq!(dtw_distance(&a, &b, Some(2)), dtw_distance(&b, &a, Some(2)));
        assert_eq!(dtw_distance(&a, &b, Some(n.max(m))), dtw_distance(&a, &b, None));
    }
}

/// Brute force class minima through `dtw_distance`, for checking the pruned model.
fn brute(model: &DtwModel, q: &Sequence) -> Vec<f64> {
    let mut q = q.clone();
    if model.config.znormalise {
        q = crate::features::series::znormalise(&q);
    }
    let mut best = vec![f64::INFINITY; model.classes.len()];
    for (t, l) in model.templates.iter().zip(&model.labels) {
        let n = q.len().max(t.len());
        let band = model.config.band.map(|b| b.radius(q.len(), t.len()).min(n));
        best[*l] = best[*l].min(dtw_distance(&q, t, band));
    }
    best
}

#[test]
fn pruned_model_equals_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let classes: Vec<String> = (0..3).map(|c| format!("c{c}")).collect();
    let mut seqs = Vec::new();
    let mut labels = Vec::new();
    // 9 of length 12 and 34 of length 15: full and half-width blocks of both lengths.
    for i in 0..43 {
        let c = i % 3;
        let n = if i % 5 == 0 { 12 } else { 15 };
        let s: Vec<f64> =
            (0..n * 2).map(|k| (k as f64 * 0.3 + c as f64).sin() + rng.random_range(-0.3..0.3)).collect();
        seqs.push(Sequence::from_vec(2, s).unwrap());
        labels.push(c);
    }
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    for cfg in [
        DtwConfig::default(),
        DtwConfig { band: Some(Band::Steps(2)), ..Default::default() },
        DtwConfig { band: Some(Band::Fraction(0.1)), znormalise: true },
    ] {
        let model = decided(cfg.fit(&data).unwrap(), &data, Some(3.0)).unwrap();
        for _ in 0..20 {
            let n = rng.random_range(10..18);
            let q = random_seq(&mut rng, n, 2);
            assert_eq!(model.class_distances(&q).unwrap(), brute(&model, &q), "{cfg:?}");
        }
        for (s, l) in seqs.iter().zip(&labels).take(6) {
            let p = model.predict(s).unwrap();
            assert_eq!(p.best, *l);
            assert_eq!(p.scores[*l], 0.0);
            let (t, d) = model.nearest(s).unwrap();
            assert_eq!(d, 0.0);
            assert_eq!(labels[t], *l);
        }
        let back: DtwModel = serde_json::from_str(&serde_json::to_string(&model.model).unwrap()).unwrap();
        assert_eq!(back.class_distances(&seqs[7]).unwrap(), model.class_distances(&seqs[7]).unwrap());
    }
}

#[test]
fn leave_one_out_rejection() {
    let classes = vec!["flat".to_string(), "ramp".to_string()];
    let mk = |v: Vec<f64>| Sequence::from_vec(1, v).unwrap();
    let seqs = vec![
        mk(vec![0.0, 0.0, 0.0]),
        mk(vec![0.1, 0.0, 0.0]),
        mk(vec![0.0, 0.0, 0.3]),
        mk(vec![0.0, 1.0, 2.0]),
        mk(vec![0.0, 1.0, 2.2]),
    ];
    let labels = vec![0, 0, 0, 1, 1];
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &labels };
    let model = decided(DtwConfig::default().fit(&data).unwrap(), &data, Some(1.0)).unwrap();
    let own = model.leave_one_out();
    // Nearest same-class neighbours: 0.1, 0.1, 0.3 (to [0 0 0]); 0.2 and 0.2.
    assert!(
        (own[0][0] - 0.1).abs() < 1e-12 && (own[0][1] - 0.1).abs() < 1e-12 && (own[0][2] - 0.3).abs() < 1e-12
    );
    assert!((own[1][0] - 0.2).abs() < 1e-12 && (own[1][1] - 0.2).abs() < 1e-12);
    let p = model.predict(&mk(vec![5.0, -5.0, 5.0])).unwrap();
    assert_eq!(p.label, None);
    assert_eq!(model.predict(&mk(vec![0.0, 0.05, 0.0])).unwrap().label, Some(0));
}

#[test]
fn bad_inputs_are_errors() {
    let classes = vec!["a".to_string()];
    let seqs = vec![Sequence::from_vec(2, vec![0.0, 1.0]).unwrap()];
    assert!(
        DtwConfig::default().fit(&Labelled { classes: &classes, sequences: &seqs, labels: &[1] }).is_err()
    );
    assert!(DtwConfig::default().fit(&Labelled { classes: &classes, sequences: &[], labels: &[] }).is_err());
    let cfg = DtwConfig { band: Some(Band::Fraction(1.5)), ..Default::default() };
    assert!(matches!(cfg.validate(), Err(Error::Config(_))));
    let data = Labelled { classes: &classes, sequences: &seqs, labels: &[0] };
    let model = decided(DtwConfig::default().fit(&data).unwrap(), &data, None).unwrap();
    assert!(model.predict(&Sequence::from_vec(3, vec![0.0; 3]).unwrap()).is_err());
    assert!(model.predict(&Sequence::new(2)).is_err());
    assert!(model.predict(&Sequence::from_vec(2, vec![f64::NAN, 0.0]).unwrap()).is_err());
}
