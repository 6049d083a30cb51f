//! `mudra train DATASET -o MODEL`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use clap::Args;
use mudra::dataset::Dataset;
use mudra::evaluate::choose::{self, ChooseConfig};
use mudra::model::Chosen;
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
    /// The classifier (see `mudra evaluate --help` for the list). Without it, every classifier
    /// is cross-validated on the training samples (3 folds, at most 30 samples a class) with the
    /// model's rejection, ranked as `mudra evaluate` ranks them, and the best is trained; the
    /// figures are printed and kept in the model's `chosen`.
    #[arg(long)]
    pub classifier: Option<String>,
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
    /// Refuse a sample that cannot be used (a file that cannot be decoded, an empty series, a
    /// clip in which no hand is found), naming every such sample, instead of leaving it out with
    /// a warning.
    #[arg(long)]
    pub strict: bool,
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
    let (classifier, ratio_frr, choose) = match &a.classifier {
        Some(name) => (presets::classifier(name)?, presets::ratio_frr(name), None),
        None => (presets::classifier(choose::FALLBACK)?, None, Some(ChooseConfig::standard()?)),
    };
    let cfg = TrainConfig {
        pipeline,
        classifier,
        rejection_k: (!a.no_reject).then_some(a.reject_k),
        ratio_frr: if a.no_reject { None } else { ratio_frr },
        negatives: a.negative.split(',').map(|n| n.trim().to_string()).collect(),
        null_class: a.null_class,
        choose,
        strict: a.strict,
    };
    let bar = progress::bar(cfg.training_samples(&ds).len(), "features", a.quiet);
    let trained = train(&ds, &cfg, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let model = &trained.model;
    if !model.left_out.is_empty() {
        let tried = model.trained_on.samples + model.left_out.len();
        eprintln!("{}", mudra::dataset::left_out_warning(&model.left_out, tried, "training"));
    }
    if let Some(chosen) = &model.chosen {
        print_choice(chosen, trained.choose_ms);
    }
    model.save(&a.output)?;
    let nulls = model.decision.null_classes.len();
    let name = match (&a.classifier, &model.chosen) {
        (Some(name), _) => name.as_str(),
        (None, Some(chosen)) => chosen.classifier.as_str(),
        (None, None) => choose::FALLBACK,
    };
    eprintln!(
        "trained {name} on {} gestures of {} classes{} with {} features in {:.1} ms; wrote {}",
        model.trained_on.samples,
        model.classes.len() - nulls,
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

/// What was chosen and why: every candidate's cross-validated figures, best first.
fn print_choice(chosen: &Chosen, ms: f64) {
    eprintln!("chose {} (--classifier NAME forces one): {}; {:.1} s", chosen.classifier, chosen.by, ms / 1e3);
    let mut ranked: Vec<&mudra::model::CandidateScore> = chosen.candidates.iter().collect();
    ranked.sort_by(|x, y| {
        (y.error.is_none(), y.accuracy_with_rejection, y.accuracy)
            .partial_cmp(&(x.error.is_none(), x.accuracy_with_rejection, x.accuracy))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    if !ranked.is_empty() {
        eprintln!("  {:<16} {:>9} {:>8}", "classifier", "with-rej", "accuracy");
    }
    for c in ranked {
        match &c.error {
            Some(e) => eprintln!("  {:<16} failed: {e}", c.classifier),
            None => eprintln!(
                "  {:<16} {:>8.1}% {:>7.1}%",
                c.classifier,
                100.0 * c.accuracy_with_rejection,
                100.0 * c.accuracy
            ),
        }
    }
}
