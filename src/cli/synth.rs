//! `mudra synth`: render a synthetic ISL-like gesture dataset, or (`--continuous`) one long
//! stream of signs, rests and non-sign movements with its truth file.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use mudra::lexicon::Lexicon;
use mudra::live::truth::truth_path_for;
use mudra::synth::continuous::{ContinuousSpec, write_continuous};
use mudra::synth::{DatasetSpec, OutputFormat, Protocol, RenderConfig, write_dataset};

/// Render a class-per-folder dataset of synthetic sign videos, or with --continuous one long
/// video of signs separated by rests and non-sign movements, with its truth file.
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Output folder (must not exist or be empty, unless --force); with --continuous, the MP4
    /// file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Render one continuous stream (an MP4 and its truth file OUT.truth.json) instead of a
    /// dataset: signs of the protocol (or --gestures) in a seeded random order, performers
    /// taking turns, separated by rests and by fidgeting, scratching and a hand passing.
    #[arg(long)]
    pub continuous: bool,
    /// With --continuous: length of the stream in minutes.
    #[arg(long, default_value_t = 10.0, requires = "continuous")]
    pub minutes: f64,
    /// With --continuous: where to write the truth file (default OUT.truth.json).
    #[arg(long, value_name = "FILE", requires = "continuous")]
    pub truth: Option<PathBuf>,
    /// With --continuous: share of movements that are no sign, in [0, 1).
    #[arg(long, default_value_t = 0.25, value_name = "SHARE", requires = "continuous")]
    pub distractors: f64,
    /// With --continuous: scale of the performers' tremor against the datasets' 0.2-1 degree,
    /// in [0, 1] (a relaxed arm held for minutes trembles far less).
    #[arg(long, default_value_t = 0.1, value_name = "SCALE", requires = "continuous")]
    pub tremor: f64,
    /// With --continuous: shortest and longest rest between movements, seconds.
    #[arg(long, value_name = "MIN,MAX", value_delimiter = ',', num_args = 2, default_values_t = [1.0, 3.0], requires = "continuous")]
    pub rest: Vec<f64>,
    /// Recording protocol: a = System A (5 gestures, 3 performers, 10 samples each),
    /// b = System B (16 gestures, 5 performers, 35 samples each).
    #[arg(long, value_parser = ["a", "b"], default_value = "a")]
    pub protocol: String,
    /// Seed of all variation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Samples per gesture (default: the protocol's).
    #[arg(long, conflicts_with = "continuous")]
    pub samples: Option<usize>,
    /// Also render this many movements that are no sign (fidgeting, scratching, a hand passing,
    /// in turn) into `unclassified/`: examples for `mudra train --null-class`, or negatives that
    /// `mudra evaluate` expects to be rejected.
    #[arg(long, value_name = "N", default_value_t = 0, conflicts_with = "continuous")]
    pub non_signs: usize,
    /// Number of performers (default: the protocol's; 3 with --continuous).
    #[arg(long)]
    pub performers: Option<usize>,
    /// Comma-separated gesture names (default: the protocol's).
    #[arg(long, value_delimiter = ',')]
    pub gestures: Option<Vec<String>>,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 640)]
    pub width: usize,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    /// Frames per second.
    #[arg(long, default_value_t = 15.0)]
    pub fps: f64,
    /// Storage: frames (folders of PNG) or mp4 (needs ffmpeg).
    #[arg(long, value_parser = ["frames", "mp4"], default_value = "frames")]
    pub format: String,
    /// Leave out sensor noise (PNG frames then compress about tenfold).
    #[arg(long)]
    pub no_noise: bool,
    /// Leave out the lighting variation (gain, gradient, flicker).
    #[arg(long)]
    pub no_lighting: bool,
    /// Replace a non-empty output folder.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mudra synth`.
pub fn run(args: &SynthArgs) -> anyhow::Result<()> {
    if args.continuous {
        return run_continuous(args);
    }
    let protocol = if args.protocol == "b" { Protocol::B } else { Protocol::A };
    let mut spec = DatasetSpec::protocol(protocol);
    spec.seed = args.seed;
    if let Some(k) = args.samples {
        spec.samples = k;
    }
    if let Some(p) = args.performers {
        spec.performers = p;
    }
    spec.non_signs = args.non_signs;
    if let Some(g) = &args.gestures {
        spec.gestures = g.iter().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
    }
    spec.render = RenderConfig {
        noise: !args.no_noise,
        lighting: !args.no_lighting,
        ..RenderConfig::new(args.width, args.height, args.fps)
    };
    spec.format = if args.format == "mp4" { OutputFormat::Mp4 } else { OutputFormat::Frames };
    let lexicon = Lexicon::builtin();
    let total = spec.plan(&lexicon)?.len();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {pos}/{len} samples ({eta} left)")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    let summary =
        write_dataset(&lexicon, &spec, &args.out, args.force, &|done, _| bar.set_position(done as u64));
    bar.finish_and_clear();
    let summary = summary?;
    let how = summary.encoder.map(|e| format!("MP4 ({e})")).unwrap_or_else(|| "PNG frames".to_string());
    let non_signs = match spec.non_signs {
        0 => String::new(),
        n => format!(" and {n} movements that are no sign"),
    };
    eprintln!(
        "wrote {} samples of {} gestures{non_signs} ({} frames, {how}) to {}",
        summary.samples,
        spec.gestures.len(),
        summary.frames,
        args.out.display()
    );
    Ok(())
}

/// `mudra synth --continuous`.
fn run_continuous(args: &SynthArgs) -> anyhow::Result<()> {
    let protocol = if args.protocol == "b" { Protocol::B } else { Protocol::A };
    let gestures = match &args.gestures {
        Some(g) => g.iter().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect(),
        None => DatasetSpec::protocol(protocol).gestures,
    };
    let mut spec = ContinuousSpec::new(gestures, args.minutes);
    spec.seed = args.seed;
    spec.distractors = args.distractors;
    spec.tremor = args.tremor;
    if let [lo, hi] = args.rest[..] {
        spec.rest_s = (lo, hi);
    }
    if let Some(p) = args.performers {
        spec.performers = p;
    }
    spec.render = RenderConfig {
        noise: !args.no_noise,
        lighting: !args.no_lighting,
        ..RenderConfig::new(args.width, args.height, args.fps)
    };
    let truth = args.truth.clone().unwrap_or_else(|| truth_path_for(&args.out));
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {pos}/{len} frames ({eta} left)")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    let lexicon = Lexicon::builtin();
    let summary = write_continuous(&lexicon, &spec, &args.out, &truth, args.force, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let s = summary?;
    eprintln!(
        "wrote {:.1} minutes ({} frames, MP4 ({})): {} signs and {} other movements to {}; truth in {}",
        s.duration_s / 60.0,
        s.frames,
        s.encoder,
        s.signs,
        s.movements,
        args.out.display(),
        truth.display()
    );
    Ok(())
}
