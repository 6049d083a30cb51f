//! The feature stage against `../shared/oracles/features.json` (NumPy FFT + OpenCV Sobel under
//! the conventions of DESIGN.md): raw-image orientation histograms exactly; for every filter, the
//! filtered image to 1e-4 of its largest absolute value and the angle histograms within one vote a
//! bin.

use crate::common;

use mudra::GrayFrame;
use mudra::features::{
    FilterConfig, FilterShape, FourierConfig, FourierHistogram, OrientationConfig, OrientationHistogram,
};
use serde_json::Value;

fn frame(case: &Value) -> GrayFrame {
    let rows = case["pixels"].as_array().expect("pixels is a list of rows");
    let (h, w) = (rows.len(), rows[0].as_array().unwrap().len());
    let data =
        rows.iter().flat_map(|r| r.as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as u8)).collect();
    GrayFrame::from_vec(w, h, data)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn filter(f: &Value) -> FilterConfig {
    let shape = || match f["kind"].as_str().unwrap() {
        "gaussian" => FilterShape::Gaussian,
        "ideal" => FilterShape::Ideal,
        "butterworth" => FilterShape::Butterworth { order: f["order"].as_u64().unwrap() as u32 },
        other => panic!("unknown filter kind {other}"),
    };
    match f["pass"].as_str().unwrap() {
        "low" => FilterConfig::Low { shape: shape(), cutoff: f["cutoff"].as_f64().unwrap() },
        "high" => FilterConfig::High { shape: shape(), cutoff: f["cutoff"].as_f64().unwrap() },
        "notch" => FilterConfig::Notch {
            centres: f["centres"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| [c[0].as_i64().unwrap(), c[1].as_i64().unwrap()])
                .collect(),
            radius: f["radius"].as_f64().unwrap(),
        },
        other => panic!("unknown filter pass {other}"),
    }
}

#[test]
fn orientation_histograms_match_exactly() {
    let Some(oracle) = common::shared_json("oracles/features.json") else { return };
    let cases = oracle["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    for case in cases {
        let img = frame(case);
        for bins in [18usize, 36] {
            let want = floats(&case["orientation_hist"][bins.to_string()]);
            let mut e =
                OrientationHistogram::new(OrientationConfig { bins, threshold: 10.0 }, img.width, img.height)
                    .unwrap();
            let counts = e.counts(&img).unwrap().to_vec();
            let votes: u64 = counts.iter().sum();
            for (k, (&c, &w)) in counts.iter().zip(&want).enumerate() {
                // Counts are integers: the oracle's normalised value times our vote total.
                assert!(
                    (c as f64 - w * votes as f64).abs() < 1e-9,
                    "{} {bins} bins, bin {k}: {c} of {votes} votes, oracle {w}",
                    case["image"]
                );
            }
            if votes == 0 {
                assert!(want.iter().all(|&w| w == 0.0));
            }
        }
    }
}

#[test]
fn fourier_filtered_images_and_angle_histograms_match() {
    let Some(oracle) = common::shared_json("oracles/features.json") else { return };
    let mut checked = 0;
    for case in oracle["cases"].as_array().unwrap() {
        let img = frame(case);
        let (w, h) = (img.width, img.height);
        for fc in case["fourier"].as_array().unwrap() {
            let filt = filter(&fc["filter"]);
            let want: Vec<f64> = fc["filtered"].as_array().unwrap().iter().flat_map(floats).collect();
            assert_eq!(want.len(), w * h);
            let scale = want.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-12);
            for bins in [18usize, 36] {
                let cfg = FourierConfig { bins, threshold: 10.0, filter: filt.clone() };
                let mut e = FourierHistogram::new(cfg, w, h).unwrap();
                let counts = e.counts(&img).unwrap().to_vec();
                for (i, (&g, &o)) in e.filtered().iter().zip(&want).enumerate() {
                    assert!(
                        (g as f64 - o).abs() <= 1e-4 * scale,
                        "{} {:?} pixel {i}: {g} vs {o}",
                        case["image"],
                        filt
                    );
                }
                let votes: u64 = counts.iter().sum();
                let hist = floats(&fc["angle_hist"][bins.to_string()]);
                for (k, (&c, &o)) in counts.iter().zip(&hist).enumerate() {
                    // The oracle's count, rebuilt with our vote total (equal to within a vote).
                    let theirs = o * votes as f64;
                    assert!(
                        (c as f64 - theirs).abs() <= 1.0 + 1e-9,
                        "{} {:?} {bins} bins, bin {k}: {c} votes vs oracle {theirs:.2} of {votes}",
                        case["image"],
                        filt
                    );
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 50);
}
