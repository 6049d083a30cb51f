//! Named configurations for the command line and the demo: `orientation`, `fourier`, `path`, ...
//! for the feature stage, `bhattacharyya`, `nn-euclidean`, `hmm`, `dtw`, ... for the classifier.
//! Every name maps to a full configuration that is written into the model file, so a preset is
//! only a shorthand, never hidden state.

use crate::classify::bhattacharyya::{BhattacharyyaConfig, BhattacharyyaVariant};
use crate::classify::distance::Metric;
use crate::classify::dtw::{Band, DtwConfig};
use crate::classify::dtw_path::DtwPathConfig;
use crate::classify::hmm::{HmmConfig, HmmDecision};
use crate::classify::nearest::{NearestConfig, NearestTarget};
use crate::classify::{ClassifierSpec, NamedClassifier};
use crate::features::handshape::HandShapeFeature;
use crate::features::series::SeriesFeature;
use crate::features::sign::SignFeature;
use crate::features::{FeatureConfig, FilterConfig, FilterShape, FourierConfig, OrientationConfig};
use crate::pipeline::PipelineConfig;
use crate::track::{TrackMethod, TrackerConfig};
use crate::{Error, Result};

/// Feature names for video data, with a one-line description each.
pub const VIDEO_FEATURES: &[(&str, &str)] = &[
    ("orientation", "System A: Sobel orientation histogram, 18 bins over [-90, 90) degrees"),
    ("orientation36", "the orientation histogram with 36 bins"),
    ("fourier", "System B: Gaussian low-pass (D0 = 35) FFT filter, then an 18-bin atan2 angle histogram"),
    ("fourier36", "the Fourier angle histogram with 36 bins"),
];

/// Feature names for series data.
pub const SERIES_FEATURES: &[(&str, &str)] = &[
    ("raw", "the vectors as they are"),
    ("znorm", "every channel z-normalised over time"),
    ("derivative", "every channel with its derivative (for derivative DTW)"),
    ("path", "2-D path centred, scaled to unit size and resampled to 32 points by arc length"),
    (
        "path-trim",
        "the path cut to one take: repeats (retraced within 0.1) and transit strokes (steps beyond 12 median steps) removed",
    ),
    ("path-motion", "the normalised path plus direction and speed per point"),
    ("chain", "8-direction chain codes of the resampled path (symbols for the HMM)"),
    (
        "sign-keypoints",
        "Holistic keypoint files (7 pose points, both hands) as the sign feature: hands in body coordinates, \
         shape, orientation, motion, left-handed signers mirrored",
    ),
];

/// Feature names that read both videos (the fingertip is tracked) and fingertip trajectory files.
pub const FINGERTIP_FEATURES: &[(&str, &str)] = &[
    ("fingertip", "the tracked fingertip's path (videos) or the trajectory file's, normalised, 32 points"),
    ("fingertip-motion", "the same path plus direction and speed per point"),
    (
        "fingertip-trim",
        "the fingertip's path cut to one take as path-trim cuts it (repeats and transit strokes removed)",
    ),
];

/// Feature names for videos that compute a frame feature on the tracked hand alone.
pub const HAND_FEATURES: &[(&str, &str)] = &[
    ("hand-orientation", "the orientation histogram of the tracked hand, cut out onto black, per frame"),
    ("hand-fourier", "the Fourier angle histogram of the tracked hand, cut out onto black, per frame"),
];

/// Feature names for videos that read the hand's shape from its 21 landmarks (the learned
/// tracker by default; `--tracker hybrid` also gives them).
pub const SHAPE_FEATURES: &[(&str, &str)] = &[
    (
        "handshape",
        "the hand's shape from its 21 landmarks, 16 frames: each finger's extension, its joints' bends, the spread",
    ),
    ("handshape-pose", "the hand's shape plus the palm's orientation and its path in hand sizes (for signs)"),
    (
        "sign",
        "signs from the body and both hands (the holistic tracker's body frames): the sign-keypoints feature on video",
    ),
];

/// The tracking pipeline called `name` (a fingertip, hand or hand-shape feature), if it is one. A hand
/// feature's frame feature goes through `tune` (the command line's bin and filter options).
pub fn tracking_pipeline(
    name: &str,
    tune: impl FnOnce(FeatureConfig) -> FeatureConfig,
) -> Result<Option<PipelineConfig>> {
    let features = match name {
        "fingertip" => SeriesFeature::Path { points: 32 },
        "fingertip-motion" => SeriesFeature::PathMotion { points: 32 },
        "fingertip-trim" => series_feature("path-trim")?,
        "handshape" | "handshape-pose" => {
            let tracker = TrackerConfig { method: TrackMethod::Learned, ..TrackerConfig::default() };
            let features = HandShapeFeature { pose: name == "handshape-pose", ..HandShapeFeature::default() };
            return Ok(Some(PipelineConfig::HandShape { tracker, features }));
        }
        _ if name == "sign" || name.starts_with("sign:") => {
            let features = sign_options(name.strip_prefix("sign").unwrap_or("").trim_start_matches(':'))?;
            let tracker = TrackerConfig { method: TrackMethod::Holistic, ..TrackerConfig::default() };
            return Ok(Some(PipelineConfig::Sign { tracker, features }));
        }
        _ => {
            let Some(frame) = name.strip_prefix("hand-") else { return Ok(None) };
            if !HAND_FEATURES.iter().any(|(n, _)| *n == name) {
                return Err(unknown("hand feature", name, HAND_FEATURES));
            }
            return Ok(Some(PipelineConfig::HandRegion {
                tracker: Default::default(),
                window: Default::default(),
                features: tune(video_feature(frame)?),
            }));
        }
    };
    Ok(Some(PipelineConfig::Fingertip { tracker: Default::default(), features }))
}

/// The sign feature with `options`: `KEY=VALUE` pairs separated by `:` (`frames`, `mirror`, and
/// the weights `presence`, `position`, `face`, `elbow`, `orientation`, `shape`, `motion`), e.g.
/// `frames=16:shape=0.5:face=1` of `--features sign-keypoints:frames=16:shape=0.5:face=1`.
pub fn sign_options(options: &str) -> Result<SignFeature> {
    let mut f = SignFeature::default();
    for pair in options.split(':').filter(|p| !p.is_empty()) {
        let bad =
            || Error::config(format!("sign option '{pair}': give KEY=VALUE, e.g. frames=16 or shape=0.5"));
        let (key, value) = pair.split_once('=').ok_or_else(bad)?;
        let number = || value.parse::<f64>().map_err(|_| bad());
        let w = &mut f.weights;
        match key {
            "frames" => f.frames = value.parse().map_err(|_| bad())?,
            "mirror" => f.mirror = value.parse().map_err(|_| bad())?,
            "presence" => w.presence = number()?,
            "position" => w.position = number()?,
            "face" => w.face = number()?,
            "elbow" => w.elbow = number()?,
            "orientation" => w.orientation = number()?,
            "shape" => w.shape = number()?,
            "motion" => w.motion = number()?,
            "fingers" => w.fingers = number()?,
            "heading" => w.heading = number()?,
            "reach" => w.reach = number()?,
            _ => {
                return Err(Error::config(format!(
                    "unknown sign option '{key}': choose frames, mirror, presence, position, face, elbow, \
                     orientation, shape, motion, fingers, heading or reach"
                )));
            }
        }
    }
    f.validate()?;
    Ok(f)
}

/// Classifier names, with a one-line description each.
pub const CLASSIFIERS: &[(&str, &str)] = &[
    ("bhattacharyya", "Bhattacharyya distance between Gaussian fits of the gestures, nearest gesture wins"),
    ("bhattacharyya-a", "the same with System A's printed formula (mean term without the 1/8)"),
    ("nn-euclidean", "nearest training gesture by the Euclidean distance of frame-mean features (System B)"),
    ("nn-cityblock", "the same with the city-block distance"),
    ("nn-minkowski", "the same with the Minkowski distance, p = 3"),
    ("nn-chebyshev", "the same with the Chebyshev distance"),
    ("mean-euclidean", "nearest class mean of frame-mean features, Euclidean"),
    ("mean-cityblock", "nearest class mean, city-block"),
    ("mean-chebyshev", "nearest class mean, Chebyshev"),
    (
        "hmm",
        "LBG codebook of 16 symbols, one 5-state left-right discrete HMM per gesture, highest likelihood",
    ),
    (
        "hmm-viterbi",
        "the HMMs with System A's rule: Viterbi-path agreement with a training sample, at least 60%",
    ),
    ("dtw", "dynamic time warping 1-NN, multivariate, unconstrained"),
    ("dtw-band", "DTW 1-NN with a Sakoe-Chiba band of 10% of the length"),
    ("dtw-z", "DTW 1-NN on z-normalised sequences"),
    (
        "dtw-ratio",
        "DTW 1-NN, rejecting by the best/second-best class distance ratio, cross-validated on train to 1% false rejections",
    ),
    ("dtw-band-ratio", "DTW 1-NN with a 10% band, rejecting by the ratio rule of dtw-ratio"),
    (
        "dtw-path",
        "DTW 1-NN summing plain (not squared) row distances along the path: carries better to new signers",
    ),
    ("dtw-path-ratio", "dtw-path, rejecting by the ratio rule of dtw-ratio"),
];

/// The feature stage called `name` for video data.
pub fn video_feature(name: &str) -> Result<FeatureConfig> {
    let fourier = |bins| FourierConfig {
        bins,
        threshold: 10.0,
        filter: FilterConfig::Low { shape: FilterShape::Gaussian, cutoff: 35.0 },
    };
    Ok(match name {
        "orientation" => FeatureConfig::Orientation(OrientationConfig { bins: 18, threshold: 10.0 }),
        "orientation36" => FeatureConfig::Orientation(OrientationConfig { bins: 36, threshold: 10.0 }),
        "fourier" => FeatureConfig::Fourier(fourier(18)),
        "fourier36" => FeatureConfig::Fourier(fourier(36)),
        _ => return Err(unknown("video feature", name, VIDEO_FEATURES)),
    })
}

/// The feature stage called `name` for series data.
pub fn series_feature(name: &str) -> Result<SeriesFeature> {
    Ok(match name {
        "raw" => SeriesFeature::Raw,
        "znorm" => SeriesFeature::ZNormalised,
        "derivative" => SeriesFeature::WithDerivative,
        "path" => SeriesFeature::Path { points: 32 },
        "path-motion" => SeriesFeature::PathMotion { points: 32 },
        "path-trim" => SeriesFeature::PathTrimmed {
            points: 32,
            jump: crate::features::transit::DEFAULT_JUMP,
            retrace: crate::features::transit::DEFAULT_RETRACE,
        },
        "chain" => SeriesFeature::ChainCode { directions: 8, points: 32 },
        "sign-keypoints" => SeriesFeature::SignKeypoints(SignFeature::default()),
        _ if name.starts_with("sign-keypoints:") => {
            SeriesFeature::SignKeypoints(sign_options(&name["sign-keypoints:".len()..])?)
        }
        _ => return Err(unknown("series feature", name, SERIES_FEATURES)),
    })
}

/// The classifier called `name` (for features that are symbols already, adapt it with
/// [`ClassifierSpec::for_symbols`]).
pub fn classifier(name: &str) -> Result<ClassifierSpec> {
    let nn = |metric, target| ClassifierSpec::Nearest(NearestConfig { metric, target });
    let hmm = |decision| ClassifierSpec::Hmm(HmmConfig { decision, ..HmmConfig::default() });
    let dtw = |band, znormalise| ClassifierSpec::Dtw(DtwConfig { band, znormalise });
    Ok(match name {
        "bhattacharyya" => ClassifierSpec::Bhattacharyya(BhattacharyyaConfig::default()),
        "bhattacharyya-a" => ClassifierSpec::Bhattacharyya(BhattacharyyaConfig {
            variant: BhattacharyyaVariant::SystemA,
            ..BhattacharyyaConfig::default()
        }),
        "nn-euclidean" => nn(Metric::Euclidean, NearestTarget::Sample),
        "nn-cityblock" => nn(Metric::CityBlock, NearestTarget::Sample),
        "nn-minkowski" => nn(Metric::Minkowski { p: 3.0 }, NearestTarget::Sample),
        "nn-chebyshev" => nn(Metric::Chebyshev, NearestTarget::Sample),
        "mean-euclidean" => nn(Metric::Euclidean, NearestTarget::ClassMean),
        "mean-cityblock" => nn(Metric::CityBlock, NearestTarget::ClassMean),
        "mean-chebyshev" => nn(Metric::Chebyshev, NearestTarget::ClassMean),
        "hmm" => hmm(HmmDecision::LogLikelihood),
        "hmm-viterbi" => hmm(HmmDecision::ViterbiAgreement { min_share: 0.6 }),
        "dtw" => dtw(None, false),
        "dtw-band" => dtw(Some(Band::Fraction(0.1)), false),
        "dtw-z" => dtw(None, true),
        "dtw-path" => ClassifierSpec::DtwPath(DtwPathConfig::default()),
        // The ratio-rejecting names score as their base classifier; see `ratio_frr`.
        "dtw-ratio" | "dtw-band-ratio" | "dtw-path-ratio" => {
            return classifier(name.trim_end_matches("-ratio"));
        }
        _ => return Err(unknown("classifier", name, CLASSIFIERS)),
    })
}

/// The false-rejection rate the classifier called `name` calibrates its best/second-best ratio
/// rule to, if it rejects that way (the `-ratio` names).
pub fn ratio_frr(name: &str) -> Option<f64> {
    name.ends_with("-ratio").then_some(crate::decision::ratio::DEFAULT_FRR)
}

/// The pipeline called `name` with default settings: a video feature (for `video` datasets), a
/// series feature, or a tracking one (`fingertip`, `hand-orientation`, ...).
pub fn pipeline(name: &str, video: bool) -> Result<PipelineConfig> {
    if let Some(p) = tracking_pipeline(name, |f| f)? {
        return Ok(p);
    }
    Ok(if video {
        PipelineConfig::Video { preprocess: Default::default(), features: video_feature(name)? }
    } else {
        PipelineConfig::Series { features: series_feature(name)? }
    })
}

/// The classifiers of a comma-separated list of names (`all`: every one), each with its name.
pub fn classifiers(list: &str) -> Result<Vec<NamedClassifier>> {
    expand(list, CLASSIFIERS)
        .into_iter()
        .map(|name| Ok(NamedClassifier { spec: classifier(&name)?, ratio_frr: ratio_frr(&name), name }))
        .collect()
}

/// Expands a comma-separated list of names, where `all` stands for every name in `table`.
pub fn expand(list: &str, table: &[(&str, &str)]) -> Vec<String> {
    let mut out = Vec::new();
    for n in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        if n == "all" {
            out.extend(table.iter().map(|(n, _)| n.to_string()));
        } else {
            out.push(n.to_string());
        }
    }
    out.dedup();
    out
}

fn unknown(what: &str, name: &str, table: &[(&str, &str)]) -> Error {
    let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
    Error::config(format!("unknown {what} '{name}': choose one of {}", names.join(", ")))
}
