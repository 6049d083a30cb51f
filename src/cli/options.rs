//! Options shared by several subcommands: the feature pipeline and its parameters.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use mudra::features::{FeatureConfig, FilterConfig, FilterShape};
use mudra::pipeline::PipelineConfig;
use mudra::preprocess::{BackgroundMode, PreprocessConfig};
use mudra::presets;
use mudra::track::{TrackMethod, TrackerConfig};

/// Background subtraction choices.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Background {
    /// Use frames as they are.
    None,
    /// Subtract the per-pixel median of the sampled frames (dark, static backgrounds).
    Median,
}

/// Fourier filter pass choices.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Pass {
    Low,
    High,
    Notch,
}

/// Fourier filter shapes.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Shape {
    Gaussian,
    Ideal,
    Butterworth,
}

/// Which hand tracker follows the fingertip (tracked features only).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum TrackerKind {
    /// Background subtraction and a per-clip colour model (no model files).
    #[default]
    Classical,
    /// MediaPipe's palm and hand-landmark models, the classical tracker taking over on a clip
    /// where they find no hand (needs scripts/fetch-models.sh once).
    Learned,
    /// The learned landmarks only as often as the hand's motion needs, the classical tracker
    /// watching in between (live: the hand's motion alone; needs scripts/fetch-models.sh once).
    Hybrid,
    /// MediaPipe's Holistic: the body's pose and both hands from it (sign language; the
    /// fingertip of the hand that moves most; needs scripts/fetch-models.sh once).
    Holistic,
}

impl TrackerKind {
    /// The tracker of the fingertip features when no `--tracker` or tracker config is given: the
    /// library's [`mudra::track::default_method`], with its note (once) when the models are missing.
    pub fn default_here() -> TrackerKind {
        static NOTED: std::sync::Once = std::sync::Once::new();
        let (method, note) = mudra::track::default_method();
        if let Some(note) = note {
            NOTED.call_once(|| eprintln!("note: {note} (--tracker classical silences this)"));
        }
        match method {
            TrackMethod::Classical => TrackerKind::Classical,
            TrackMethod::Learned => TrackerKind::Learned,
            TrackMethod::Hybrid => TrackerKind::Hybrid,
            TrackMethod::Holistic => TrackerKind::Holistic,
        }
    }

    /// The library's name for it.
    pub fn method(self) -> TrackMethod {
        match self {
            TrackerKind::Classical => TrackMethod::Classical,
            TrackerKind::Learned => TrackMethod::Learned,
            TrackerKind::Hybrid => TrackMethod::Hybrid,
            TrackerKind::Holistic => TrackMethod::Holistic,
        }
    }
}

/// Sets the tracker of a tracking pipeline (a model's, for `recognize` and `live`); other
/// pipelines are left alone.
pub fn set_tracker(pipeline: &mut PipelineConfig, kind: TrackerKind) {
    if let Some(tracker) = pipeline.tracker_mut() {
        tracker.method = kind.method();
    }
}

/// How a gesture becomes a feature sequence.
#[derive(Args, Debug, Clone)]
pub struct FeatureArgs {
    /// Feature stage(s), comma-separated, or `all`. Video: orientation, orientation36, fourier,
    /// fourier36. Series: raw, znorm, derivative, path, path-trim, path-motion, chain. Both
    /// (videos tracked, trajectory files as they are): fingertip, fingertip-trim,
    /// fingertip-motion. Video, on the tracked hand
    /// cut out of the frame: hand-orientation, hand-fourier. Video, the hand's shape from its 21
    /// landmarks (the learned tracker unless --tracker hybrid; not in `all`): handshape,
    /// handshape-pose (with the palm's orientation and path, for signs). Signs, the body and
    /// both hands (the holistic tracker; not in `all`): sign, or sign:KEY=VALUE:... to weigh
    /// its parts (e.g. sign:fingers=3); sign-keypoints reads MediaPipe Holistic's keypoint files
    /// (`holistic_series.py`). Default: orientation,fourier for video, path,path-trim for 2-D
    /// series, raw,derivative otherwise.
    #[arg(long, value_name = "NAMES")]
    pub features: Option<String>,
    /// Tracker settings for the tracked features (fingertip-*, hand-*) as a JSON file, as
    /// `mudra track --config` reads it (missing fields take their defaults).
    #[arg(long, value_name = "FILE.json")]
    pub tracker_config: Option<PathBuf>,
    /// The hand tracker of the tracked features (overrides the config file's `method`). Without
    /// it or a config file, the fingertip features use the hybrid where the hand models are
    /// installed (scripts/fetch-models.sh), else the classical tracker; the hand-* features use
    /// the classical one and the hand-shape ones the learned one.
    #[arg(long, value_enum)]
    pub tracker: Option<TrackerKind>,
    /// Frames kept per gesture, equally spaced in time (round(i(F-1)/(N-1))).
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub frames: usize,
    /// Frame width after resizing.
    #[arg(long, default_value_t = 150)]
    pub width: usize,
    /// Frame height after resizing.
    #[arg(long, default_value_t = 140)]
    pub height: usize,
    /// Background subtraction.
    #[arg(long, value_enum, default_value_t = Background::None)]
    pub background: Background,
    /// Override the histogram's number of bins (18 or 36 are usual).
    #[arg(long)]
    pub bins: Option<usize>,
    /// Override the gradient-magnitude threshold a pixel must exceed to vote (default 10).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Fourier filter: low-pass, high-pass or notch.
    #[arg(long, value_enum)]
    pub filter: Option<Pass>,
    /// Fourier filter shape (low and high pass).
    #[arg(long, value_enum)]
    pub shape: Option<Shape>,
    /// Fourier cutoff D0 in samples of the zero-padded DFT grid (default 35).
    #[arg(long)]
    pub cutoff: Option<f64>,
    /// Butterworth order.
    #[arg(long, default_value_t = 2)]
    pub order: u32,
    /// Notch centre as `u,v` (repeatable); its mirror (-u,-v) is rejected too.
    #[arg(long = "notch", value_name = "U,V", value_parser = parse_uv)]
    pub notches: Vec<[i64; 2]>,
    /// Notch disc radius.
    #[arg(long, default_value_t = 3.0)]
    pub notch_radius: f64,
}

fn parse_uv(s: &str) -> Result<[i64; 2], String> {
    let (u, v) = s.split_once(',').ok_or("give the notch centre as U,V, e.g. 10,0")?;
    Ok([u.trim().parse().map_err(|e| format!("{e}"))?, v.trim().parse().map_err(|e| format!("{e}"))?])
}

impl FeatureArgs {
    /// The pipelines these options describe; `video` selects the video or the series names, and
    /// `series_dim` (the width of a series' vectors, when known) picks the series default.
    pub fn pipelines(&self, video: bool, series_dim: Option<usize>) -> mudra::Result<Vec<PipelineConfig>> {
        self.pipelines_or(video, series_dim, None)
    }

    /// As [`FeatureArgs::pipelines`], with `default` replacing the usual default names.
    pub fn pipelines_or(
        &self,
        video: bool,
        series_dim: Option<usize>,
        default: Option<&str>,
    ) -> mudra::Result<Vec<PipelineConfig>> {
        let default = if let Some(d) = default {
            d
        } else if video {
            "orientation,fourier"
        } else if series_dim == Some(2) {
            "path,path-trim"
        } else {
            "raw,derivative"
        };
        let names = self.features.as_deref().unwrap_or(default);
        let table = if video { presets::VIDEO_FEATURES } else { presets::SERIES_FEATURES };
        let preprocess = PreprocessConfig {
            frames: self.frames,
            width: self.width,
            height: self.height,
            background: match self.background {
                Background::None => BackgroundMode::None,
                Background::Median => BackgroundMode::Median,
            },
        };
        let mut table = table.to_vec();
        table.extend_from_slice(presets::FINGERTIP_FEATURES);
        if video {
            // Not the hand-shape features: `all` must not need the hand models.
            table.extend_from_slice(presets::HAND_FEATURES);
        }
        presets::expand(names, &table)
            .iter()
            .map(|n| {
                if let Some(mut p) = presets::tracking_pipeline(n, |f| self.tune(f))? {
                    if let Some(file) = &self.tracker_config {
                        let cfg = read_tracker_config(file)?;
                        if let Some(tracker) = p.tracker_mut() {
                            *tracker = cfg;
                        }
                    }
                    if let Some(kind) = self.tracker {
                        set_tracker(&mut p, kind);
                    } else if self.tracker_config.is_none() && p.is_fingertip() {
                        set_tracker(&mut p, TrackerKind::default_here());
                    }
                    return Ok(p);
                }
                Ok(if video {
                    PipelineConfig::Video {
                        preprocess: preprocess.clone(),
                        features: self.tune(presets::video_feature(n)?),
                    }
                } else {
                    PipelineConfig::Series { features: presets::series_feature(n)? }
                })
            })
            .collect()
    }

    fn tune(&self, mut f: FeatureConfig) -> FeatureConfig {
        match &mut f {
            FeatureConfig::Orientation(c) => {
                c.bins = self.bins.unwrap_or(c.bins);
                c.threshold = self.threshold.unwrap_or(c.threshold);
            }
            FeatureConfig::Fourier(c) => {
                c.bins = self.bins.unwrap_or(c.bins);
                c.threshold = self.threshold.unwrap_or(c.threshold);
                let shape = match self.shape {
                    None | Some(Shape::Gaussian) => FilterShape::Gaussian,
                    Some(Shape::Ideal) => FilterShape::Ideal,
                    Some(Shape::Butterworth) => FilterShape::Butterworth { order: self.order },
                };
                let cutoff = self.cutoff.unwrap_or(35.0);
                c.filter = match self.filter {
                    None if self.shape.is_none() && self.cutoff.is_none() => c.filter.clone(),
                    None | Some(Pass::Low) => FilterConfig::Low { shape, cutoff },
                    Some(Pass::High) => FilterConfig::High { shape, cutoff },
                    Some(Pass::Notch) => {
                        FilterConfig::Notch { centres: self.notches.clone(), radius: self.notch_radius }
                    }
                };
            }
        }
        f
    }
}

/// Reads a tracker config file (missing fields take their defaults) and checks it.
pub fn read_tracker_config(path: &Path) -> mudra::Result<TrackerConfig> {
    let text = std::fs::read_to_string(path).map_err(|e| mudra::Error::io(path, e))?;
    let cfg: TrackerConfig = serde_json::from_str(&text).map_err(|e| {
        mudra::Error::config(format!(
            "{}: not a tracker config ({e}); see `mudra track --help`",
            path.display()
        ))
    })?;
    cfg.validate()?;
    Ok(cfg)
}
