//! `mudra synth`: render a synthetic ISL-like gesture dataset.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use mudra::lexicon::Lexicon;
use mudra::synth::{DatasetSpec, OutputFormat, Protocol, RenderConfig, write_dataset};

/// Render a class-per-folder dataset of synthetic sign videos.
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Output folder (must not exist or be empty, unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Recording protocol: a = System A (5 gestures, 3 performers, 10 samples each),
    /// b = System B (16 gestures, 5 performers, 35 samples each).
    #[arg(long, value_parser = ["a", "b"], default_value = "a")]
    pub protocol: String,
    /// Seed of all variation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Samples per gesture (default: the protocol's).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Number of performers (default: the protocol's).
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
    let protocol = if args.protocol == "b" { Protocol::B } else { Protocol::A };
    let mut spec = DatasetSpec::protocol(protocol);
    spec.seed = args.seed;
    if let Some(k) = args.samples {
        spec.samples = k;
    }
    if let Some(p) = args.performers {
        spec.performers = p;
    }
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
    eprintln!(
        "wrote {} samples of {} gestures ({} frames, {how}) to {}",
        summary.samples,
        spec.gestures.len(),
        summary.frames,
        args.out.display()
    );
    Ok(())
}
