use super::dft::{Dft2, Route};
use super::*;

fn frame(w: usize, h: usize, f: impl Fn(usize, usize) -> f64) -> GrayFrame {
    GrayFrame::from_vec(w, h, (0..w * h).map(|i| f(i % w, i / w).round().clamp(0.0, 255.0) as u8).collect())
}

/// Pseudo-random bytes from a 64-bit LCG (Knuth's MMIX constants), its top byte a step.
fn lcg_bytes(mut seed: u64) -> impl FnMut() -> u8 {
    move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 56) as u8
    }
}

/// The padded-DFT filter straight from its definition, O((PQ)^2), in f64.
fn direct(filter: &FilterConfig, img: &GrayFrame) -> Vec<f64> {
    let (m, n) = (img.height, img.width);
    let (p, q) = (2 * m, 2 * n);
    let h = filter.transfer(p, q);
    let tau = std::f64::consts::TAU;
    let mut g = vec![0.0; p * q * 2];
    for u in 0..p {
        for v in 0..q {
            let (mut re, mut im) = (0.0, 0.0);
            for y in 0..m {
                for x in 0..n {
                    let a = -tau * ((u * y) as f64 / p as f64 + (v * x) as f64 / q as f64);
                    let f = img.get(x, y) as f64;
                    re += f * a.cos();
                    im += f * a.sin();
                }
            }
            g[2 * (u * q + v)] = re * h[u * q + v];
            g[2 * (u * q + v) + 1] = im * h[u * q + v];
        }
    }
    let mut out = vec![0.0; m * n];
    for y in 0..m {
        for x in 0..n {
            let mut re = 0.0;
            for u in 0..p {
                for v in 0..q {
                    let a = tau * ((u * y) as f64 / p as f64 + (v * x) as f64 / q as f64);
                    re += g[2 * (u * q + v)] * a.cos() - g[2 * (u * q + v) + 1] * a.sin();
                }
            }
            out[y * n + x] = re / (p * q) as f64;
        }
    }
    out
}

fn all_filters() -> Vec<FilterConfig> {
    vec![
        FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 2.5 },
        FilterConfig::Low { shape: FilterShape::Ideal, cutoff: 3.0 },
        FilterConfig::Low { shape: FilterShape::Butterworth { order: 2 }, cutoff: 2.0 },
        FilterConfig::High { shape: FilterShape::Gaussian, cutoff: 2.0 },
        FilterConfig::High { shape: FilterShape::Ideal, cutoff: 2.0 },
        FilterConfig::Notch { centres: vec![[2, 3], [-1, 4]], radius: 1.5 },
    ]
}

#[test]
fn agrees_with_direct_dft() {
    for (w, h) in [(5, 4), (3, 6), (1, 1), (2, 3)] {
        let img = frame(w, h, |x, y| ((x * 53 + y * 97 + x * y * 31) % 256) as f64);
        for filter in all_filters() {
            let want = direct(&filter, &img);
            let mut f = FourierFilter::new(&filter, w, h).unwrap();
            let got = f.apply(&img).unwrap();
            let scale = want.iter().fold(1e-9f64, |a, &b| a.max(b.abs()));
            for (g, e) in got.iter().zip(&want) {
                assert!((*g as f64 - e).abs() <= 1e-4 * scale, "{w}x{h} {filter:?}: {g} vs {e}");
            }
        }
    }
}

/// The Gaussian's separable route against the general 2-D route on random frames: odd and
/// even sizes (a lone last column or row in a pair), narrow and wide cutoffs.
#[test]
fn separable_gaussian_equals_general_route() {
    let mut rnd = lcg_bytes(12345u64);
    for (w, h) in [(1, 1), (2, 3), (3, 2), (7, 5), (16, 9), (33, 40), (150, 140)] {
        let img = GrayFrame::from_vec(w, h, (0..w * h).map(|_| rnd()).collect());
        for cutoff in [0.3, 2.0, 7.5, 35.0, 400.0] {
            {
                let cfg = FilterConfig::Low { shape: FilterShape::Gaussian, cutoff };
                let mut f = FourierFilter::new(&cfg, w, h).unwrap();
                assert!(matches!(f.route, Route::Separable(_)));
                let got = f.apply(&img).unwrap().to_vec();
                let mut want = vec![0.0; w * h];
                Dft2::new(&cfg, w, h).apply(&img.data, h, w, &mut want).unwrap();
                let scale = want.iter().fold(1.0f32, |a, &b| a.max(b.abs()));
                for (i, (g, e)) in got.iter().zip(&want).enumerate() {
                    assert!((g - e).abs() <= 2e-5 * scale, "{w}x{h} {cfg:?} pixel {i}: {g} vs {e}");
                }
            }
        }
    }
    // Every other filter keeps the general route.
    for cfg in all_filters() {
        let f = FourierFilter::new(&cfg, 8, 6).unwrap();
        let gaussian = matches!(cfg, FilterConfig::Low { shape: FilterShape::Gaussian, .. });
        assert_eq!(matches!(f.route, Route::Separable(_)), gaussian, "{cfg:?}");
    }
}

#[test]
fn low_pass_removes_period_two_stripes_and_keeps_slow_ramp() {
    let (w, h) = (32, 32);
    // A slow ramp plus stripes of period 2 along x.
    let ramp = |x: usize| 100.0 + 2.0 * x as f64;
    let img = frame(w, h, |x, _| ramp(x) + if x % 2 == 0 { 40.0 } else { -40.0 });
    let mut f =
        FourierFilter::new(&FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 6.0 }, w, h).unwrap();
    let g = f.apply(&img).unwrap();
    for y in 10..22 {
        for x in 10..22 {
            let v = g[y * w + x] as f64;
            // The stripes' mean over a period is the ramp, which a low-pass keeps.
            assert!((v - ramp(x) + 1.0).abs() < 1.5, "({x},{y}): {v} vs ramp {}", ramp(x));
            let next = g[y * w + x + 1] as f64;
            assert!((next - v - 2.0).abs() < 1.0, "stripes left at ({x},{y}): {v} {next}");
        }
    }
}

#[test]
fn high_pass_of_flat_image_is_zero_inside() {
    let (w, h) = (32, 32);
    let img = frame(w, h, |_, _| 77.0);
    let mut f =
        FourierFilter::new(&FilterConfig::High { shape: FilterShape::Gaussian, cutoff: 4.0 }, w, h).unwrap();
    let g = f.apply(&img).unwrap();
    for y in 12..20 {
        for x in 12..20 {
            assert!(g[y * w + x].abs() < 1e-2, "({x},{y}): {}", g[y * w + x]);
        }
    }
}

#[test]
fn histogram_of_flat_or_tiny_frames_is_zeros() {
    for (w, h) in [(1, 1), (2, 2), (2, 7), (10, 10)] {
        let mut e = FourierHistogram::new(FourierConfig::default(), w, h).unwrap();
        let mut out = vec![f64::NAN; 18];
        e.extract(&frame(w, h, |_, _| 50.0), &mut out).unwrap();
        if w < 3 || h < 3 {
            assert!(out.iter().all(|&v| v == 0.0), "{w}x{h}: {out:?}");
        } else {
            assert!(out.iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn histogram_sums_to_one_and_edge_directions_are_full_circle() {
    // Bright right half: gx > 0 at the edge, theta = 0 (the border of the padding adds others).
    let (w, h) = (24, 20);
    let cfg = FourierConfig {
        filter: FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 20.0 },
        ..Default::default()
    };
    let mut e = FourierHistogram::new(cfg.clone(), w, h).unwrap();
    let mut out = vec![0.0; 18];
    e.extract(&frame(w, h, |x, _| if x < 12 { 30.0 } else { 220.0 }), &mut out).unwrap();
    assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // Float rounding leaves gy at +-1e-5 along the edge, so theta = +-0: bins 8 and 9.
    assert!(out[8] + out[9] > 0.6, "{out:?}");
    // Bright left half: theta = pi, around the -pi/pi seam (not folded as in System A).
    e.extract(&frame(w, h, |x, _| if x < 12 { 220.0 } else { 30.0 }), &mut out).unwrap();
    assert!(out[17] + out[0] > 0.6 && out[8] + out[9] < 0.2, "{out:?}");
}

#[test]
fn wrong_size_is_an_error() {
    let mut e = FourierHistogram::new(FourierConfig::default(), 12, 10).unwrap();
    let mut out = vec![0.0; 18];
    assert!(e.extract(&GrayFrame::new(10, 12), &mut out).is_err());
    assert!(e.extract(&GrayFrame::new(12, 10), &mut [0.0; 3]).is_err());
    let mut f = FourierFilter::new(&FilterConfig::default(), 12, 10).unwrap();
    assert!(f.apply(&GrayFrame::new(13, 10)).is_err());
}

#[test]
fn bad_configs_are_errors() {
    let low = |shape, cutoff| FilterConfig::Low { shape, cutoff };
    let bad_filters = [
        low(FilterShape::Gaussian, 0.0),
        low(FilterShape::Gaussian, -3.0),
        low(FilterShape::Ideal, f64::NAN),
        FilterConfig::High { shape: FilterShape::Gaussian, cutoff: f64::INFINITY },
        low(FilterShape::Butterworth { order: 0 }, 5.0),
        FilterConfig::Notch { centres: vec![], radius: 2.0 },
        FilterConfig::Notch { centres: vec![[1, 2]], radius: 0.0 },
        FilterConfig::Notch { centres: vec![[1, 2]], radius: f64::NAN },
    ];
    for filter in bad_filters {
        let cfg = FourierConfig { filter, ..Default::default() };
        assert!(cfg.validate().is_err(), "{cfg:?}");
        assert!(FourierHistogram::new(cfg.clone(), 8, 8).is_err());
        assert!(FourierFilter::new(&cfg.filter, 8, 8).is_err());
    }
    for (bins, threshold) in [(0, 10.0), (18, -0.5), (18, f64::NAN), (361, 10.0)] {
        let cfg = FourierConfig { bins, threshold, ..Default::default() };
        assert!(cfg.validate().is_err(), "{cfg:?}");
    }
    assert!(FourierHistogram::new(FourierConfig::default(), 0, 5).is_err());
    assert!(FourierHistogram::new(FourierConfig::default(), 5, 0).is_err());
}

#[test]
fn transfer_is_symmetric_and_notch_hits_centre_and_mirror() {
    let (p, q) = (12, 10);
    let filt = FilterConfig::Notch { centres: vec![[2, 3]], radius: 1.0 };
    let h = filt.transfer(p, q);
    assert_eq!(h[2 * q + 3], 0.0);
    assert_eq!(h[(p - 2) * q + (q - 3)], 0.0);
    assert_eq!(h[3 * q + 3], 0.0); // distance 1 <= radius
    assert_eq!(h[4 * q + 3], 1.0);
    for f in all_filters() {
        let h = f.transfer(p, q);
        for u in 0..p {
            for v in 0..q {
                assert_eq!(h[u * q + v], h[((p - u) % p) * q + (q - v) % q], "{f:?} {u} {v}");
            }
        }
    }
}

/// At the benchmark's size and filter, the separable route's histograms equal the general
/// route's to within one vote a bin (f32 rounding may move a pixel across the threshold or a
/// bin boundary, as the oracle allows), and its images to f32 rounding.
#[test]
fn separable_route_keeps_the_histograms() {
    let mut rnd = lcg_bytes(7u64);
    let (w, h) = (150, 140);
    let cfg = FilterConfig::default();
    let mut fast = FourierFilter::new(&cfg, w, h).unwrap();
    let mut general = Dft2::new(&cfg, w, h);
    let (mut ha, mut hb) =
        (AngleHistogram::new(18, 10.0, w).unwrap(), AngleHistogram::new(18, 10.0, w).unwrap());
    let mut want = vec![0.0; w * h];
    for _ in 0..4 {
        let img = GrayFrame::from_vec(w, h, (0..w * h).map(|_| rnd()).collect());
        let got = fast.apply(&img).unwrap().to_vec();
        general.apply(&img.data, h, w, &mut want).unwrap();
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-6 * 255.0, "{a} vs {b}");
        }
        let a = ha.counts(&got, w, h).unwrap();
        let b = hb.counts(&want, w, h).unwrap();
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(x.abs_diff(*y) <= 1, "bin {k}: {x} vs {y}");
        }
    }
}
