//! `mudra train DATASET -o MODEL`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use clap::Args;
use mudra::classify::{ClassifierSpec, Labelled};
use mudra::dataset::Dataset;
use mudra::model::{Model, TrainedOn};
use mudra::pipeline::extract_all;
use mudra::presets;
use rayon::prelude::*;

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
    #[arg(long, default_value = "unclassified")]
    pub negative: String,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: &TrainArgs) -> anyhow::Result<ExitCode> {
    let ds = Dataset::open(&a.dataset)?;
    let negatives: Vec<&str> = a.negative.split(',').map(str::trim).collect();
    let keep: Vec<usize> = (0..ds.samples.len())
        .filter(|&i| !negatives.contains(&ds.classes[ds.samples[i].class].as_str()))
        .filter(|&i| ds.given_test.as_ref().is_none_or(|t| !t[i]))
        .collect();
    let series_dim = series_dim(&ds)?;
    let pipes = a.pipeline.pipelines(ds.is_video(), series_dim)?;
    if pipes.len() != 1 && a.pipeline.features.is_some() {
        bail!("a model has one feature stage: give one name to --features");
    }
    // Without --features, the first default stage (orientation for video, path for 2-D series).
    let pipe = pipes.first().ok_or_else(|| anyhow::anyhow!("no feature stage given"))?;
    pipe.validate()?;
    let symbols = match pipe {
        mudra::pipeline::PipelineConfig::Series {
            features: mudra::features::series::SeriesFeature::ChainCode { directions, .. },
        } => Some(*directions),
        _ => None,
    };
    let spec: ClassifierSpec =
        presets::classifier(&a.classifier, symbols)?.with_rejection((!a.no_reject).then_some(a.reject_k));
    spec.validate()?;

    let bar = progress::bar(keep.len(), "features", a.quiet);
    let seqs = keep
        .par_iter()
        .map(|&i| {
            let r = extract_all(std::slice::from_ref(pipe), &ds.samples[i].data)
                .map(|mut v| v.remove(0).sequence);
            bar.inc(1);
            r
        })
        .collect::<mudra::Result<Vec<_>>>()?;
    bar.finish_and_clear();

    // The trained classes, in dataset order.
    let present: Vec<usize> =
        (0..ds.classes.len()).filter(|&c| keep.iter().any(|&i| ds.samples[i].class == c)).collect();
    let classes: Vec<String> = present.iter().map(|&c| ds.classes[c].clone()).collect();
    let labels: Vec<usize> = keep
        .iter()
        .map(|&i| present.iter().position(|&c| c == ds.samples[i].class).expect("kept class is present"))
        .collect();

    let t = std::time::Instant::now();
    let fitted = spec.fit(&Labelled { classes: &classes, sequences: &seqs, labels: &labels })?;
    let train_ms = t.elapsed().as_secs_f64() * 1e3;
    let model = Model::new(pipe.clone(), fitted, TrainedOn { dataset: ds.describe(), samples: seqs.len() });
    model.save(&a.output)?;
    eprintln!(
        "trained {} on {} gestures of {} classes with {} features in {train_ms:.1} ms; wrote {}",
        a.classifier,
        seqs.len(),
        classes.len(),
        pipe.name(),
        a.output.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The vector width of a series dataset (read from its first sample), `None` for video.
pub fn series_dim(ds: &Dataset) -> mudra::Result<Option<usize>> {
    use mudra::dataset::SampleData;
    Ok(match ds.samples.first().map(|s| &s.data) {
        Some(SampleData::SeriesFile(p)) => Some(mudra::dataset::timeseries::read_text_series(p)?.dim()),
        Some(SampleData::Series(s)) => Some(s.dim()),
        _ => None,
    })
}
