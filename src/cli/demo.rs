//! `mudra demo`: the embedded default, with no files to prepare.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, ValueEnum};
use mudra::demo::{evaluate_protocol, protocol_name, recognise_held_out, render_protocol, write_index};
use mudra::lexicon::Lexicon;
use mudra::pipeline::PipelineConfig;
use mudra::presets;
use mudra::robot::{ImitateOptions, Mimicked, mimic_recognised};
use mudra::synth::Protocol;

use super::evaluate::print_text;
use super::progress;

/// Which protocols to run.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Which {
    /// System A: 5 gestures x 3 performers, 10 samples a gesture, 7 train / 3 test.
    A,
    /// System B: 16 gestures, 35 samples a gesture, 25 train / 10 test.
    B,
    /// Both.
    Both,
}

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Folder for the reports, models, held-out videos and robot animations.
    #[arg(long, default_value = "mudra-demo")]
    pub out: PathBuf,
    /// Seed of the performers, the samples and the splits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Protocols to run.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    pub protocol: Which,
    /// Classifiers, comma-separated, or `all`.
    #[arg(long, default_value = "all")]
    pub classifier: String,
    /// Skip the HOAP-2 imitation.
    #[arg(long)]
    pub no_robot: bool,
    /// No progress bars.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: &DemoArgs) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let lexicon = Lexicon::builtin();
    let pipelines: Vec<PipelineConfig> = ["orientation", "fourier"]
        .iter()
        .map(|n| {
            Ok(PipelineConfig::Video { preprocess: Default::default(), features: presets::video_feature(n)? })
        })
        .collect::<mudra::Result<_>>()?;
    let classifiers = presets::classifiers(&a.classifier)?;
    let protocols = match a.protocol {
        Which::A => vec![Protocol::A],
        Which::B => vec![Protocol::B],
        Which::Both => vec![Protocol::A, Protocol::B],
    };
    std::fs::create_dir_all(&a.out)?;
    let mut index = Vec::new();
    for p in protocols {
        let name = protocol_name(p);
        let dir = a.out.join(name);
        let n = mudra::synth::DatasetSpec::protocol(p).plan(&lexicon)?.len();
        let bar = progress::bar(n, "render", a.quiet);
        let rendered = render_protocol(&lexicon, p, a.seed, &pipelines, &|| bar.inc(1))?;
        bar.finish_and_clear();
        let (cfg, report) =
            evaluate_protocol(&rendered, &pipelines, &classifiers, mudra::decision::DEFAULT_REJECTION_K)?;
        println!(
            "==== {name}: {} gestures rendered in {:.1} s ====",
            rendered.dataset.samples.len(),
            rendered.render_s
        );
        print_text(&report);

        // The held-out videos go to the evaluation's best feature x classifier.
        let best = report.best().ok_or_else(|| anyhow::anyhow!("no classifier could be trained"))?;
        let features = pipelines.iter().position(|q| q.name() == best.features).unwrap_or(0);
        let classifier = classifiers
            .iter()
            .find(|c| c.name == best.classifier)
            .ok_or_else(|| anyhow::anyhow!("the best classifier is not one of those evaluated"))?;
        let (model, held) = recognise_held_out(&lexicon, &rendered, &pipelines, features, classifier, &dir)?;
        println!();
        println!(
            "held-out videos recognised through decoding ({} + {}, model {}):",
            pipelines[features].name(),
            classifier.name,
            model.display()
        );
        let mut right = 0;
        for h in &held {
            let got = h.recognised.as_deref().unwrap_or("unknown");
            right += usize::from(got == h.gesture);
            let via = h
                .video
                .as_ref()
                .map_or("in memory (ffmpeg not installed)".to_string(), |v| v.display().to_string());
            println!("  {:<10} -> {:<10} {:>7.1} ms  {via}", h.gesture, got, h.total_ms);
        }
        println!("  {right}/{} right", held.len());

        super::report::write(&dir, &report, &cfg)?;
        println!("report: {}", dir.join("index.html").display());
        println!();
        index.push((name, report));

        if p == Protocol::A && !a.no_robot {
            let robot = a.out.join("robot");
            let repertoire = mudra::robot::Repertoire::new(lexicon.clone(), Default::default());
            println!("HOAP-2 imitating the recognised System A gestures:");
            for h in &held {
                match mimic_recognised(
                    h.recognised.as_deref(),
                    &repertoire,
                    &robot,
                    &ImitateOptions::default(),
                )? {
                    Mimicked::Moved(out, _) => {
                        let name = h.recognised.as_deref().unwrap_or_default();
                        println!(
                            "  {name:<10} {} ({} rows), {}",
                            out.csv.display(),
                            out.rows,
                            out.gif.display()
                        )
                    }
                    _ => println!("  {}: unknown gesture, no motion", h.gesture),
                }
            }
            println!();
        }
    }
    write_index(&a.out, &index)?;
    println!(
        "everything is in {} (open {}); {:.1} s in all",
        a.out.display(),
        a.out.join("index.html").display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
