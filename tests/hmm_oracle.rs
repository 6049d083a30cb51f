//! mudra's discrete HMM against hmmlearn 0.3.3's `CategoricalHMM`, through the values stored in
//! `../shared/oracles/hmm_categorical.json`: forward log-likelihood, Viterbi path and
//! log-probability, posteriors, and one Baum-Welch iteration over all sequences of a case, to 1e-9
//! relative.

use crate::common;

use mudra::classify::hmm::discrete::DiscreteHmm;
use serde_json::Value;

const REL: f64 = 1e-9;

fn vec_f(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn mat_f(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vec_f).collect()
}

fn vec_u(v: &Value) -> Vec<usize> {
    v.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect()
}

fn close(what: &str, got: f64, want: f64) {
    let tol = REL * got.abs().max(want.abs());
    assert!((got - want).abs() <= tol, "{what}: mudra {got:e}, hmmlearn {want:e}");
}

fn close_all(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        close(&format!("{what}[{i}]"), *g, *w);
    }
}

#[test]
fn matches_hmmlearn_categorical() {
    let Some(oracle) = common::shared_json("oracles/hmm_categorical.json") else { return };
    let cases = oracle["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let h =
            DiscreteHmm::new(vec_f(&case["start"]), mat_f(&case["transitions"]), mat_f(&case["emissions"]))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(h.n_states() as u64, case["n_states"].as_u64().unwrap());
        assert_eq!(h.n_symbols() as u64, case["n_symbols"].as_u64().unwrap());

        let mut sequences = Vec::new();
        let mut total = 0.0;
        for (k, s) in case["sequences"].as_array().unwrap().iter().enumerate() {
            let what = format!("{name} sequence {k}");
            let obs = vec_u(&s["obs"]);
            let ll = h.score(&obs).unwrap();
            close(&format!("{what} log-likelihood"), ll, s["log_likelihood"].as_f64().unwrap());
            total += ll;

            let (path, lp) = h.decode(&obs).unwrap();
            assert_eq!(path, vec_u(&s["viterbi_path"]), "{what} Viterbi path");
            close(&format!("{what} Viterbi log-probability"), lp, s["viterbi_log_prob"].as_f64().unwrap());

            let post = h.predict_proba(&obs).unwrap();
            let want = mat_f(&s["posteriors"]);
            assert_eq!(post.len(), want.len());
            for (t, (g, w)) in post.iter().zip(&want).enumerate() {
                close_all(&format!("{what} posteriors at t={t}"), g, w);
            }
            sequences.push(obs);
        }
        close(&format!("{name} total log-likelihood"), total, case["total_log_likelihood"].as_f64().unwrap());

        let (fitted, report) = h.fit(&sequences, 1, 0.0).unwrap();
        assert_eq!(report.iterations, 1);
        close(&format!("{name} log-likelihood before the M-step"), report.log_likelihoods[0], total);
        let after = &case["after_one_baum_welch"];
        close_all(&format!("{name} Baum-Welch start"), fitted.start(), &vec_f(&after["start"]));
        let want_t: Vec<f64> = mat_f(&after["transitions"]).concat();
        close_all(&format!("{name} Baum-Welch transitions"), fitted.transitions(), &want_t);
        let want_e: Vec<f64> = mat_f(&after["emissions"]).concat();
        close_all(&format!("{name} Baum-Welch emissions"), fitted.emissions(), &want_e);
    }
}
