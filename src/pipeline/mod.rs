//! From a sample to the [`Sequence`] a classifier reads: source -> preprocess -> features,
//! configured once and stored in the model file, so that recognising with a model reproduces its
//! training pipeline exactly.
//!
//! [`tracked`] holds the pipelines that track the hand in a video first (fingertip paths, and
//! histograms of the hand cut out of the frame).

mod planned;
mod track_cache;
pub mod tracked;

pub use track_cache::TRACK_CACHE_ENV;

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::dataset::SampleData;
use crate::dataset::timeseries::read_text_series;
use crate::features::handshape::HandShapeFeature;
use crate::features::series::SeriesFeature;
use crate::features::sign::SignFeature;
use crate::features::{FeatureConfig, FrameFeature};
use crate::frame::GrayFrame;
use crate::preprocess::{PreprocessConfig, load_clip};
use crate::sequence::Sequence;
use crate::source::Input;
use crate::track::{ShapeCue, Track, TrackerConfig};

use crate::{Error, Result};
pub use planned::Planned;
pub use tracked::HandWindow;

/// How a gesture becomes a sequence of feature vectors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "input", rename_all = "snake_case")]
pub enum PipelineConfig {
    /// Videos and frame folders: decode, resample to N frames, resize, optionally subtract the
    /// background, then one feature vector per frame.
    Video { preprocess: PreprocessConfig, features: FeatureConfig },
    /// Series (gloves, accelerometers, fingertip paths): one vector per time step, transformed.
    Series { features: SeriesFeature },
    /// Fingertip paths, from either kind of sample: a video is tracked ([`crate::track`]) into the
    /// fingertip's path in frame pixels, a series file is taken as such a path already; then the
    /// series feature (a normalised path). Trains on trajectory files, recognises videos.
    Fingertip { tracker: TrackerConfig, features: SeriesFeature },
    /// A frame feature of the hand alone: the video is tracked, and in every frame of the kept
    /// path a square window around the fingertip, with everything outside the hand region set
    /// to black (the papers' dark backdrop), gives one feature vector.
    HandRegion { tracker: TrackerConfig, window: HandWindow, features: FeatureConfig },
    /// The hand's shape from its 21 landmarks (a learned or hybrid tracker), frame by frame:
    /// which fingers are extended, each joint's bend, the fingers' spread, and optionally the
    /// palm's orientation and path ([`crate::features::handshape`]). For signs, where the hand's
    /// shape is half the meaning.
    HandShape { tracker: TrackerConfig, features: HandShapeFeature },
    /// A sign from the body and both hands (a body-and-hands tracker's [`Track::body`]), frame
    /// by frame: the hands' places, shapes, orientations and motion in body coordinates, a
    /// left-handed signer brought to the right-handed form ([`crate::features::sign`]).
    Sign { tracker: TrackerConfig, features: SignFeature },
}

/// A sample's sequence and what it cost.
#[derive(Clone, Debug)]
pub struct Extracted {
    pub sequence: Sequence,
    /// Decoding, resampling, resizing and background subtraction (or reading a series file), ms.
    pub decode_ms: f64,
    /// The feature stage alone (for tracked videos, tracking included), ms.
    pub feature_ms: f64,
    /// The tracked hand's shape, for videos through a tracking pipeline.
    pub hand: Option<ShapeCue>,
    /// The whole track the sequence came from (every frame's hand box and fingertip, the path),
    /// for videos through a tracking pipeline: what an overlay draws.
    pub track: Option<Track>,
}

impl Extracted {
    /// A sequence with its costs and no hand.
    pub fn new(sequence: Sequence, decode_ms: f64, feature_ms: f64) -> Extracted {
        Extracted { sequence, decode_ms, feature_ms, hand: None, track: None }
    }
}

impl PipelineConfig {
    /// Checks every stage's parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            PipelineConfig::Video { preprocess, features } => {
                preprocess.validate()?;
                features.validate()
            }
            PipelineConfig::Series { features } => features.validate(),
            PipelineConfig::Fingertip { tracker, features } => {
                tracker.validate()?;
                features.validate()
            }
            PipelineConfig::HandRegion { tracker, window, features } => {
                tracker.validate()?;
                window.validate()?;
                features.validate()
            }
            PipelineConfig::HandShape { tracker, features } => {
                tracker.validate()?;
                if !tracker.uses_hand_models() {
                    return Err(Error::config(format!(
                        "{} reads the hand's 21 landmarks, which only the hand models give: use \
                         --tracker learned or hybrid (scripts/fetch-models.sh fetches the models)",
                        features.name()
                    )));
                }
                features.validate()
            }
            PipelineConfig::Sign { tracker, features } => {
                tracker.validate()?;
                features.validate()
            }
        }
    }

    /// The feature stage's name (`orientation`, `fourier`, `path`, ...).
    pub fn name(&self) -> String {
        match self {
            PipelineConfig::Video { features, .. } => features.name().to_string(),
            PipelineConfig::Series { features } => features.name().to_string(),
            PipelineConfig::Fingertip { features, .. } => format!("fingertip-{}", features.name()),
            PipelineConfig::HandRegion { features, .. } => format!("hand-{}", features.name()),
            PipelineConfig::HandShape { features, .. } => features.name().to_string(),
            PipelineConfig::Sign { features, .. } => features.name().to_string(),
        }
    }

    /// The tracker, for pipelines that track the hand.
    pub fn tracker(&self) -> Option<&TrackerConfig> {
        match self {
            PipelineConfig::Fingertip { tracker, .. }
            | PipelineConfig::HandRegion { tracker, .. }
            | PipelineConfig::HandShape { tracker, .. }
            | PipelineConfig::Sign { tracker, .. } => Some(tracker),
            _ => None,
        }
    }

    /// The tracker, to change, for pipelines that track the hand.
    pub fn tracker_mut(&mut self) -> Option<&mut TrackerConfig> {
        match self {
            PipelineConfig::Fingertip { tracker, .. }
            | PipelineConfig::HandRegion { tracker, .. }
            | PipelineConfig::HandShape { tracker, .. }
            | PipelineConfig::Sign { tracker, .. } => Some(tracker),
            _ => None,
        }
    }

    /// True for the fingertip-path pipelines, whose decisions on tracked videos the hand rule
    /// reviews (`crate::decision::hand`).
    pub fn is_fingertip(&self) -> bool {
        matches!(self, PipelineConfig::Fingertip { .. })
    }

    /// The alphabet size when the series feature produces symbols (chain codes), for
    /// [`crate::classify::ClassifierSpec::for_symbols`].
    pub fn symbols(&self) -> Option<usize> {
        match self {
            PipelineConfig::Series { features: SeriesFeature::ChainCode { directions, .. } } => {
                Some(*directions)
            }
            _ => None,
        }
    }

    /// True for the pipelines that read video only.
    pub fn is_video(&self) -> bool {
        matches!(
            self,
            PipelineConfig::Video { .. }
                | PipelineConfig::HandRegion { .. }
                | PipelineConfig::HandShape { .. }
                | PipelineConfig::Sign { .. }
        )
    }

    /// Runs the pipeline on one dataset sample.
    pub fn extract(&self, data: &SampleData) -> Result<Extracted> {
        let mut v = extract_all(std::slice::from_ref(self), data)?;
        Ok(v.remove(0))
    }

    /// Runs the pipeline on an input named on the command line: for the video pipeline anything
    /// [`Input::parse`] understands (a file, a frame folder, a URL, a camera), for the series
    /// pipeline a text file of vectors. (A [`Planned`] pipeline does the same and keeps its
    /// extractor for the next input.)
    pub fn extract_input(&self, spec: &str) -> Result<Extracted> {
        Planned::new(self.clone())?.input(spec)
    }
}

/// One feature vector per frame. Frames must all have one size.
pub fn frame_features(features: &FeatureConfig, frames: &[GrayFrame]) -> Result<Sequence> {
    FrameFeatures::new(features.clone()).sequence(frames)
}

/// A frame feature planned once and kept: its extractor (FFT plans, scratch buffers) is built for
/// the first frame size it sees and rebuilt only when the size changes, so that a stream of
/// gestures of one size plans once.
pub struct FrameFeatures {
    config: FeatureConfig,
    planned: Option<((usize, usize), Box<dyn FrameFeature>)>,
}

impl FrameFeatures {
    /// Nothing is planned until the first frames arrive.
    pub fn new(config: FeatureConfig) -> FrameFeatures {
        FrameFeatures { config, planned: None }
    }

    /// One feature vector per frame. Frames must all have one size.
    pub fn sequence(&mut self, frames: &[GrayFrame]) -> Result<Sequence> {
        let first = frames.first().ok_or_else(|| Error::data("no frames to compute features of"))?;
        let size = (first.width, first.height);
        let extractor = match &mut self.planned {
            Some((s, e)) if *s == size => e,
            planned => &mut planned.insert((size, self.config.build(size.0, size.1)?)).1,
        };
        let dim = extractor.dim();
        let mut data = vec![0.0; dim * frames.len()];
        for (f, out) in frames.iter().zip(data.chunks_exact_mut(dim)) {
            extractor.extract(f, out)?;
        }
        Sequence::from_vec(dim, data)
    }
}

/// Runs several pipelines on one sample, decoding it once for all video pipelines that share
/// their preprocessing (evaluation compares features on the same decoded frames).
pub fn extract_all(pipes: &[PipelineConfig], data: &SampleData) -> Result<Vec<Extracted>> {
    let mut out: Vec<Option<Extracted>> = vec![None; pipes.len()];
    match data {
        SampleData::Video(p) | SampleData::Frames(p) => {
            let input = if matches!(data, SampleData::Frames(_)) {
                Input::Images(p.clone())
            } else {
                Input::File(p.clone())
            };
            for i in 0..pipes.len() {
                if out[i].is_some() {
                    continue;
                }
                // Track once for every pipeline with the same tracker.
                if let Some(tracker) = pipes[i].tracker() {
                    // Kept between runs (MUDRA_TRACK_CACHE) unless a feature reads the frames.
                    let same = |j: &usize| pipes[*j].tracker() == Some(tracker);
                    let frames_read = (i..pipes.len())
                        .filter(same)
                        .any(|j| matches!(pipes[j], PipelineConfig::HandRegion { .. }));
                    let clip = match track_cache::folder().filter(|_| !frames_read) {
                        Some(dir) => track_cache::cached(&dir, &input, tracker, || {
                            tracked::track_input(&input, tracker)
                        })?,
                        None => tracked::track_input(&input, tracker)?,
                    };
                    for j in i..pipes.len() {
                        if pipes[j].tracker() == Some(tracker) {
                            out[j] = Some(tracked::extract(&pipes[j], &clip, None)?);
                        }
                    }
                    continue;
                }
                let PipelineConfig::Video { preprocess, .. } = &pipes[i] else {
                    return Err(Error::input(p, "is a video, but this pipeline reads series files"));
                };
                let t = Instant::now();
                let clip = load_clip(&input, preprocess)?;
                let decode_ms = ms(t);
                for j in i..pipes.len() {
                    if let PipelineConfig::Video { preprocess: pj, features } = &pipes[j]
                        && pj == preprocess
                    {
                        let t = Instant::now();
                        let sequence = frame_features(features, &clip.frames)?;
                        out[j] = Some(Extracted::new(sequence, decode_ms, ms(t)));
                    }
                }
            }
        }
        SampleData::Provided => {
            return Err(Error::data("this sample's features were to be supplied by the caller"));
        }
        SampleData::SeriesFile(_) | SampleData::Series(_) => {
            let t = Instant::now();
            let raw = match data {
                SampleData::SeriesFile(p) => read_text_series(p)?,
                SampleData::Series(s) => s.clone(),
                _ => unreachable!("matched above"),
            };
            let decode_ms = ms(t);
            for (o, pipe) in out.iter_mut().zip(pipes) {
                let (PipelineConfig::Series { features } | PipelineConfig::Fingertip { features, .. }) = pipe
                else {
                    let name = data.path().map_or_else(|| "series".into(), Path::to_path_buf);
                    return Err(Error::input(name, "is a series, but this pipeline reads video"));
                };
                let t = Instant::now();
                let sequence = features.apply(&raw).map_err(|e| match (e, data.path()) {
                    // A keypoint file's own faults (no usable pose) name the file.
                    (Error::Data(m), Some(p)) if matches!(features, SeriesFeature::SignKeypoints(_)) => {
                        Error::input(p, m)
                    }
                    (e, _) => e,
                })?;
                *o = Some(Extracted::new(sequence, decode_ms, ms(t)));
            }
        }
    }
    Ok(out.into_iter().map(|e| e.expect("every pipeline ran")).collect())
}

pub(crate) use crate::util::ms;
