//! `mudra train DATASET -o MODEL`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use clap::Args;
use mudra::dataset::Dataset;
use mudra::presets;
use mudra::train::{TrainConfig, train};

use super::options::FeatureArgs;
use super::progress;

#[derive(Args, Debug)]
pub struct TrainArgs {
    /// A dataset folder: one sub-folder per class holding videos, frame folders or series files
    /// (a `train/` sub-folder is used when the dataset has `train/` and `test/`).
    pub dataset: PathBuf,
    /// Where to write the model (JSON, written atomically).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub pipeline: FeatureArgs,
    /// The classifier (see `mudra evaluate --help` for the list).
    #[arg(long, default_value = "bhattacharyya")]
    pub classifier: String,
    /// Rejection: a gesture beyond its class's training mean + K standard deviations is unknown.
    #[arg(long, default_value_t = mudra::decision::DEFAULT_REJECTION_K, value_name = "K")]
    pub reject_k: f64,
    /// Never answer "unknown".
    #[arg(long)]
    pub no_reject: bool,
    /// Classes to leave out of training (e.g. `unclassified`), comma-separated.
    #[arg(long, default_value = mudra::dataset::UNCLASSIFIED)]
    pub negative: String,
    /// Train the --negative classes as a null class instead of leaving them out: examples of
    /// what people do between gestures (fidgeting, scratching, a hand passing), so that a
    /// movement nearest to them is "unknown" (GRT's null class). `mudra synth --non-signs N`
    /// renders such examples.
    #[arg(long)]
    pub null_class: bool,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: &TrainArgs) -> anyhow::Result<ExitCode> {
    // Refuse a model path that cannot be written before the training, not after it.
    mudra::util::atomic::check_destination(&a.output)?;
    let ds = Dataset::open(&a.dataset)?;
    let pipes = a.pipeline.pipelines(ds.is_video(), ds.series_dim()?)?;
    if pipes.len() != 1 && a.pipeline.features.is_some() {
        bail!("a model has one feature stage: give one name to --features");
    }
    // Without --features, the first default stage (orientation for video, path for 2-D series).
    let pipeline = pipes.into_iter().next().ok_or_else(|| anyhow::anyhow!("no feature stage given"))?;
    let cfg = TrainConfig {
        pipeline,
        classifier: presets::classifier(&a.classifier)?,
        rejection_k: (!a.no_reject).then_some(a.reject_k),
        ratio_frr: if a.no_reject { None } else { presets::ratio_frr(&a.classifier) },
        negatives: a.negative.split(',').map(|n| n.trim().to_string()).collect(),
        null_class: a.null_class,
    };
    let bar = progress::bar(cfg.training_samples(&ds).len(), "features", a.quiet);
    let trained = train(&ds, &cfg, &|| bar.inc(1))?;
    bar.finish_and_clear();
    trained.model.save(&a.output)?;
    let nulls = trained.model.decision.null_classes.len();
    eprintln!(
        "trained {} on {} gestures of {} classes{} with {} features in {:.1} ms; wrote {}",
        a.classifier,
        trained.model.trained_on.samples,
        trained.model.classes.len() - nulls,
        if nulls > 0 { format!(" and {nulls} null class") } else { String::new() },
        cfg.pipeline.name(),
        trained.fit_ms,
        a.output.display()
    );
    for note in &trained.notes {
        eprintln!("note: {note}");
    }
    Ok(ExitCode::SUCCESS)
}
