//! `mudra evaluate --model MODEL --stream VIDEO` / `--stream-folder DIR`: the live engine over a
//! continuous stream, scored against its truth.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use mudra::evaluate::spotting::{SpottingReport, evaluate_stream_with, video_frames};
use mudra::live::truth::truth_path_for;
use mudra::live::{JoinOptions, Joined, Truth};
use mudra::model::Model;
use mudra::source::Input;

/// The options of a stream evaluation.
#[derive(Args, Debug)]
pub struct StreamArgs {
    /// The trained model the live engine spots with (a `mudra train` file).
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// A continuous video to spot gestures in (any ffmpeg input), scored against --truth.
    #[arg(long, value_name = "VIDEO", requires = "model", conflicts_with_all = ["dataset", "train", "stream_folder"])]
    pub stream: Option<String>,
    /// The stream's truth file (default VIDEO.truth.json; `mudra synth --continuous` writes it).
    #[arg(long, value_name = "FILE", requires = "stream")]
    pub truth: Option<PathBuf>,
    /// A class-per-folder set of clips, joined in memory into one stream with pauses of
    /// --pause seconds in a seeded (--seed) random order; `unclassified` clips are non-gestures.
    #[arg(long, value_name = "DIR", requires = "model", conflicts_with_all = ["dataset", "train"])]
    pub stream_folder: Option<PathBuf>,
    /// With --stream-folder: shortest and longest pause before each clip, seconds.
    #[arg(long, value_name = "MIN,MAX", value_delimiter = ',', num_args = 2, default_values_t = [1.0, 3.0])]
    pub pause: Vec<f64>,
    /// With --stream-folder: the joined stream's frame rate (each clip plays at its own).
    #[arg(long, default_value_t = 30.0)]
    pub stream_fps: f64,
    /// The live engine's settings as a JSON object (`mudra live --help` names them); the fields
    /// it names replace the model's defaults.
    #[arg(long, value_name = "FILE.json")]
    pub live_config: Option<PathBuf>,
    /// Also write each spotted event as it comes, one JSON object a line, to this file.
    #[arg(long, value_name = "FILE")]
    pub events: Option<PathBuf>,
    /// With --stream-folder: also write the joined stream's truth (a `mudra-truth` file) here.
    #[arg(long, value_name = "FILE", requires = "stream_folder")]
    pub truth_out: Option<PathBuf>,
}

impl StreamArgs {
    /// True when a stream evaluation was asked for.
    pub fn wanted(&self) -> bool {
        self.stream.is_some() || self.stream_folder.is_some()
    }
}

/// Runs a stream evaluation: prints the metrics (or `--json`).
pub fn run(a: &StreamArgs, seed: u64, json: bool, quiet: bool) -> anyhow::Result<ExitCode> {
    let Some(model_path) = &a.model else { bail!("give the model to spot with: --model MODEL") };
    let model = Model::load(model_path)?;
    let mut engine = super::live::engine_for(model, a.live_config.as_deref())?;
    let mut lines = Vec::new();
    let mut on_event = |e: &mudra::live::SpottedEvent| {
        if !quiet && !json {
            let label = e.label.as_deref().unwrap_or("unknown");
            eprintln!("{:>9.2}-{:<9.2} {label}", e.start, e.end);
        }
        if a.events.is_some() {
            lines.push(serde_json::to_string(e).unwrap_or_default());
        }
    };
    let (what, report) = if let Some(spec) = &a.stream {
        let input = Input::parse(spec);
        let truth_path = a.truth.clone().unwrap_or_else(|| truth_path_for(&input.path()));
        let truth = Truth::load(&truth_path).with_context(|| {
            format!("the stream needs its truth file (--truth FILE, default {})", truth_path.display())
        })?;
        let frames = video_frames(&input, truth.fps)?;
        let r = evaluate_stream_with(&mut engine, frames, &truth.segments, Some(truth.fps), &mut on_event)?;
        (input.to_string(), r)
    } else if let Some(dir) = &a.stream_folder {
        let [lo, hi] = a.pause[..] else { bail!("--pause takes MIN,MAX") };
        let opts = JoinOptions { seed, pause_s: (lo, hi), fps: a.stream_fps, ..JoinOptions::default() };
        let joined = Joined::open(dir, &opts)?;
        if let Some(path) = &a.truth_out {
            joined.truth_file()?.save(path)?;
        }
        let truth = joined.truth();
        let r =
            evaluate_stream_with(&mut engine, joined.frames(), &truth, Some(joined.fps()), &mut on_event)?;
        (format!("{} ({} clips joined, seed {seed})", dir.display(), joined.clips().len()), r)
    } else {
        bail!("give --stream VIDEO or --stream-folder DIR");
    };
    if let Some(path) = &a.events {
        let mut text = lines.join("\n");
        text.push('\n');
        mudra::util::atomic_write(path, text.as_bytes())?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_text(&what, &report);
    }
    Ok(ExitCode::SUCCESS)
}

/// The metrics, then what went wrong.
pub fn print_text(what: &str, r: &SpottingReport) {
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0} ms"));
    println!("stream: {what}");
    println!(
        "        {:.1} min at {:.2} fps: {} gestures, {} other movements",
        r.duration_s / 60.0,
        r.fps,
        r.truth_gestures,
        r.truth_movements
    );
    println!("events: {} ({} with a label, {} unknown)", r.events, r.detections, r.unknown_events);
    println!(
        "event precision {:.3}  recall {:.3}  F1 {:.3}  ({} matched: right label, IoU >= 0.5)",
        r.precision, r.recall, r.f1, r.matched
    );
    println!(
        "mean Jaccard {:.3} (ChaLearn)  Levenshtein accuracy {:.3} (edit distance {})",
        r.mean_jaccard, r.levenshtein_accuracy, r.edit_distance
    );
    println!(
        "latency after the gesture's end: median {}, p95 {}",
        fmt(r.latency_ms_median),
        fmt(r.latency_ms_p95)
    );
    println!(
        "false alarms: {} ({:.2} a minute of non-gesture); {} during {:.2} min of other movements ({:.2} a minute)",
        r.false_alarms,
        r.false_alarms_per_minute,
        r.movement_false_alarms,
        r.movement_minutes,
        r.movement_false_alarms_per_minute
    );
    if let Some(run) = &r.run {
        println!(
            "spotter: {:.2} ms a frame, {:.1}x real time ({} frames)",
            run.frame_us_mean / 1000.0,
            run.realtime_factor,
            run.frames
        );
    }
    let classes: Vec<String> =
        r.per_class_jaccard.iter().map(|c| format!("{} {:.2}", c.class, c.jaccard)).collect();
    println!("Jaccard by class: {}", classes.join(", "));
    for s in &r.missed {
        let from = s.source.as_deref().map(|p| format!("  {p}")).unwrap_or_default();
        println!("  missed {:<12} {:>9.2}-{:.2}{from}", s.label.as_deref().unwrap_or("-"), s.start, s.end);
    }
    for e in &r.wrong {
        println!("  wrong  {:<12} {:>9.2}-{:.2}", e.label.as_deref().unwrap_or("-"), e.start, e.end);
    }
}
