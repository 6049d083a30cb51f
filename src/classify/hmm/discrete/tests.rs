use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn toy() -> DiscreteHmm {
    DiscreteHmm::new(
        vec![0.6, 0.3, 0.1],
        vec![vec![0.7, 0.2, 0.1], vec![0.1, 0.8, 0.1], vec![0.3, 0.3, 0.4]],
        vec![vec![0.5, 0.4, 0.1], vec![0.1, 0.3, 0.6], vec![0.3, 0.3, 0.4]],
    )
    .unwrap()
}

fn left_right(n: usize, m: usize, seed: u64) -> DiscreteHmm {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DiscreteHmm::left_right(0.6, 0.4, random_rows(n, m, 0.05, &mut rng)).unwrap()
}

/// Every state path of a tiny model enumerated: the joint log-probability of each.
fn brute_force(h: &DiscreteHmm, obs: &[usize]) -> (Vec<usize>, f64, f64) {
    let (n, t_len) = (h.n_states(), obs.len());
    let mut best = (vec![], f64::NEG_INFINITY);
    let mut total = 0.0;
    for code in 0..n.pow(t_len as u32) {
        let path: Vec<usize> = (0..t_len).map(|t| (code / n.pow(t as u32)) % n).collect();
        let mut p = h.start()[path[0]] * h.emission_row(path[0])[obs[0]];
        for t in 1..t_len {
            p *= h.transition_row(path[t - 1])[path[t]] * h.emission_row(path[t])[obs[t]];
        }
        total += p;
        if p.ln() > best.1 {
            best = (path, p.ln());
        }
    }
    (best.0, best.1, total.ln())
}

#[test]
fn viterbi_and_forward_match_brute_force() {
    let h = toy();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for len in 1..=6 {
        let (obs, _) = h.sample(len, &mut rng);
        let (path, lp) = h.decode(&obs).unwrap();
        let (bpath, blp, bll) = brute_force(&h, &obs);
        assert_eq!(path, bpath);
        assert!((lp - blp).abs() < 1e-12, "{lp} vs {blp}");
        assert!((h.score(&obs).unwrap() - bll).abs() < 1e-12);
        let fl = h.forward_log(&obs).unwrap();
        let total: f64 = fl[len - 1].iter().map(|v| v.exp()).sum::<f64>().ln();
        assert!((total - bll).abs() < 1e-12);
        // Posteriors: each row sums to 1 and agrees with alpha * beta / P.
        let bl = h.backward_log(&obs).unwrap();
        let post = h.predict_proba(&obs).unwrap();
        for t in 0..len {
            assert!((post[t].iter().sum::<f64>() - 1.0).abs() < 1e-12);
            for i in 0..3 {
                assert!((post[t][i] - (fl[t][i] + bl[t][i] - bll).exp()).abs() < 1e-12);
            }
        }
    }
    let lr = left_right(4, 3, 1);
    let obs = [0, 2, 1, 1, 0];
    let (path, lp) = lr.decode(&obs).unwrap();
    let (bpath, blp, bll) = brute_force(&lr, &obs);
    assert_eq!(path, bpath);
    assert!((lp - blp).abs() < 1e-12);
    assert!((lr.score(&obs).unwrap() - bll).abs() < 1e-12);
}

#[test]
fn long_sequences_stay_finite() {
    let h = left_right(5, 16, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (obs, _) = h.sample(5000, &mut rng);
    let ll = h.score(&obs).unwrap();
    assert!(ll.is_finite() && ll < -5000.0, "{ll}");
    let fl = h.forward_log(&obs).unwrap();
    // The lazily scaled score agrees with the fully scaled pass's log alpha.
    let top = fl[4999].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let direct = top + fl[4999].iter().map(|v| (v - top).exp()).sum::<f64>().ln();
    assert!((direct - ll).abs() < 1e-12 * ll.abs(), "{direct} vs {ll}");
    let (_, lp) = h.decode(&obs).unwrap();
    assert!(lp.is_finite() && lp <= ll);
    let post = h.predict_proba(&obs).unwrap();
    assert!(post.iter().flatten().all(|p| p.is_finite()));
    let (fitted, rep) = h.fit(&[&obs[..]], 3, 0.0).unwrap();
    assert!(rep.log_likelihoods.iter().all(|v| v.is_finite()));
    assert!(fitted.score(&obs).unwrap() >= ll);
}

#[test]
fn tiny_probabilities_do_not_underflow() {
    // Each step multiplies the likelihood by about 1e-250: every step needs a rescale.
    let h = DiscreteHmm::new(
        vec![0.5, 0.5],
        vec![vec![0.5, 0.5], vec![0.5, 0.5]],
        vec![vec![1.0 - 1e-250, 1e-250], vec![1.0 - 2e-250, 2e-250]],
    )
    .unwrap();
    let obs = vec![1; 40];
    let ll = h.score(&obs).unwrap();
    let want = 40.0 * (1.5e-250f64).ln();
    assert!((ll - want).abs() < 1e-12 * want.abs(), "{ll} vs {want}");
    let post = h.predict_proba(&obs).unwrap();
    assert!((post[20][1] - 2.0 / 3.0).abs() < 1e-12);
}

#[test]
fn left_right_zeros_survive_baum_welch() {
    let h = DiscreteHmm::uniform(5, 4, Topology::LeftRight { jump: 2 }).unwrap();
    // Break the symmetry of uniform emissions, or EM has nothing to separate.
    let seed = left_right(5, 4, 9);
    let h = DiscreteHmm::from_flat(5, 4, h.start.clone(), h.trans.clone(), seed.emit.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let seqs: Vec<Vec<usize>> = (0..6).map(|_| (0..20).map(|_| rng.random_range(0..4)).collect()).collect();
    let (fitted, rep) = h.fit(&seqs, 30, 0.0).unwrap();
    assert!(rep.iterations >= 2);
    let topo = Topology::LeftRight { jump: 2 };
    for i in 0..5 {
        for j in 0..5 {
            if !topo.allows(i, j) {
                assert_eq!(fitted.transition_row(i)[j], 0.0, "a[{i}][{j}]");
            }
        }
    }
    assert_eq!(&fitted.start()[1..], &[0.0; 4]);
    // The likelihood never decreases under EM.
    for w in rep.log_likelihoods.windows(2) {
        assert!(w[1] >= w[0] - 1e-9, "{w:?}");
    }
}

#[test]
fn unvisited_states_keep_valid_rows() {
    // Start forced to state 0 and state 0 absorbing: states 1 and 2 are never visited.
    let h = DiscreteHmm::new(
        vec![1.0, 0.0, 0.0],
        vec![vec![1.0, 0.0, 0.0], vec![0.2, 0.5, 0.3], vec![0.0, 0.5, 0.5]],
        vec![vec![0.5, 0.5], vec![0.9, 0.1], vec![0.1, 0.9]],
    )
    .unwrap();
    let (fitted, _) = h.fit(&[vec![0, 1, 1, 0], vec![1, 1]], 5, 0.0).unwrap();
    for i in 0..3 {
        assert!((fitted.transition_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((fitted.emission_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
    assert_eq!(fitted.transition_row(1), h.transition_row(1));
    assert_eq!(fitted.emission_row(2), h.emission_row(2));
    // A state seen only at the last step has emission counts but no transition counts.
    let h = DiscreteHmm::uniform(3, 2, Topology::LeftRight { jump: 1 }).unwrap();
    let (fitted, _) = h.fit(&[vec![0, 1]], 3, 0.0).unwrap();
    for i in 0..3 {
        assert!((fitted.transition_row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn sampling_then_fitting_recovers_the_model() {
    let truth = DiscreteHmm::new(
        vec![0.8, 0.2],
        vec![vec![0.9, 0.1], vec![0.2, 0.8]],
        vec![vec![0.8, 0.15, 0.05], vec![0.05, 0.25, 0.7]],
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let seqs: Vec<Vec<usize>> = (0..40).map(|_| truth.sample(200, &mut rng).0).collect();
    let init = DiscreteHmm::new(
        vec![0.5, 0.5],
        vec![vec![0.6, 0.4], vec![0.4, 0.6]],
        vec![vec![0.5, 0.3, 0.2], vec![0.2, 0.3, 0.5]],
    )
    .unwrap();
    let (fitted, rep) = init.fit(&seqs, 200, 1e-8).unwrap();
    assert!(rep.converged);
    for (a, b) in fitted.transitions().iter().zip(truth.transitions()) {
        assert!((a - b).abs() < 0.03, "{:?}", fitted.transitions());
    }
    for (a, b) in fitted.emissions().iter().zip(truth.emissions()) {
        assert!((a - b).abs() < 0.03, "{:?}", fitted.emissions());
    }
}

#[test]
fn sampled_symbols_follow_the_emissions() {
    let h = toy();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (sym, st) = h.sample(20000, &mut rng);
    let mut count = [[0usize; 3]; 3];
    for (s, o) in st.iter().zip(&sym) {
        count[*s][*o] += 1;
    }
    for (i, row) in count.iter().enumerate() {
        let tot: usize = row.iter().sum();
        for (c, p) in row.iter().zip(h.emission_row(i)) {
            assert!((*c as f64 / tot as f64 - p).abs() < 0.03);
        }
    }
    let mut a = ChaCha8Rng::seed_from_u64(1);
    let mut b = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(h.sample(50, &mut a), h.sample(50, &mut b));
}

#[test]
fn impossible_and_bad_input() {
    let h = DiscreteHmm::new(
        vec![1.0, 0.0],
        vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        vec![vec![1.0, 0.0], vec![0.0, 1.0]],
    )
    .unwrap();
    assert_eq!(h.score(&[0, 1]).unwrap(), f64::NEG_INFINITY);
    assert_eq!(h.score(&[1]).unwrap(), f64::NEG_INFINITY);
    assert_eq!(h.decode(&[0, 1]).unwrap().1, f64::NEG_INFINITY);
    assert!(h.predict_proba(&[0, 1]).is_err());
    assert!(h.fit(&[vec![0, 1]], 1, 0.0).is_err());
    assert!(h.score(&[]).is_err());
    assert!(h.score(&[2]).is_err());
    assert!(h.decode(&[5]).is_err());
    assert!(h.fit::<Vec<usize>>(&[], 1, 0.0).is_err());
    assert!(DiscreteHmm::new(vec![], vec![], vec![]).is_err());
    assert!(DiscreteHmm::new(vec![1.0], vec![vec![0.5]], vec![vec![1.0]]).is_err());
    assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![]]).is_err());
    assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![f64::NAN, 1.0]]).is_err());
    assert!(DiscreteHmm::uniform(0, 3, Topology::Ergodic).is_err());
    assert!(DiscreteHmm::uniform(3, 3, Topology::LeftRight { jump: 0 }).is_err());
}

#[test]
fn emission_floor_makes_unseen_symbols_possible() {
    let h = DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![1.0, 0.0, 0.0]]).unwrap();
    assert_eq!(h.score(&[1]).unwrap(), f64::NEG_INFINITY);
    let f = h.with_emission_floor(1e-3).unwrap();
    assert!((f.emission_row(0)[1] - 1e-3 / 1.002).abs() < 1e-15);
    assert!(f.score(&[1, 2, 0]).unwrap().is_finite());
}

#[test]
fn serde_round_trip_and_validation() {
    let h = left_right(5, 16, 3);
    let json = serde_json::to_string(&h).unwrap();
    let back: DiscreteHmm = serde_json::from_str(&json).unwrap();
    // serde_json's default float parser may be one ulp off (its `float_roundtrip` feature is off).
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-15 * x.abs());
    assert_eq!((back.n_states(), back.n_symbols()), (5, 16));
    assert!(close(back.start(), h.start()));
    assert!(close(back.transitions(), h.transitions()));
    assert!(close(back.emissions(), h.emissions()));
    let bad = r#"{"start":[0.5,0.4],"transitions":[[1,0],[0,1]],"emissions":[[1],[1]]}"#;
    assert!(serde_json::from_str::<DiscreteHmm>(bad).is_err());
}
