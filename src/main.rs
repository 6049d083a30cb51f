//! `mudra`: the command-line shell over the mudra library. Every subcommand parses its arguments,
//! calls the library and prints; the work is done in the library.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Recognise dynamic hand gestures (Indian Sign Language and any other) from video on a CPU, and
/// make a simulated HOAP-2 humanoid imitate them.
///
/// Start with `mudra demo`: it renders its own sign videos, trains every classifier, recognises
/// held-out videos and writes a report, with no files to prepare.
#[derive(Parser)]
#[command(name = "mudra", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render synthetic ISL videos of both papers' protocols, train and test every classifier,
    /// recognise held-out videos, let the HOAP-2 imitate them and write a report. No files needed.
    Demo(cli::demo::DemoArgs),
    /// Spot and recognise gestures in a camera or stream as they happen, one line per gesture;
    /// the HOAP-2 answers each (--mimic).
    Live(cli::live::LiveArgs),
    /// Print the per-frame feature matrix of a video, frame folder or series file (CSV or NPY).
    Features(cli::features::FeaturesArgs),
    /// Train a model on a class-per-folder dataset and write it as one versioned JSON file.
    Train(cli::train::TrainArgs),
    /// Recognise the gesture in a video, frame folder or series file with a trained model.
    Recognize(cli::recognize::RecognizeArgs),
    /// Evaluate features x classifiers on a dataset (accuracy, per-class metrics, confusion, timings), or the live engine on a continuous stream (--model, --stream / --stream-folder).
    Evaluate(Box<cli::evaluate::EvaluateArgs>),
    /// Time every stage on the peer benchmark's workload (compare with ../shared/tools/peer_bench.py).
    Bench(cli::bench::BenchArgs),
    /// Render a synthetic ISL gesture dataset (class-per-folder frame folders or MP4 files).
    Synth(cli::synth::SynthArgs),
    /// Make the HOAP-2 robot imitate a lexicon gesture: Webots motion file, animated GIF, PNG sheet.
    Mimic(cli::mimic::MimicArgs),
    /// Check or play a Webots HOAP-2 motion file.
    Motion(cli::motion::MotionArgs),
    /// Track the hand and fingertip through an egocentric video; draw what the tracker saw.
    Track(cli::track::TrackArgs),
    /// A local web page: the webcam recognised live with the HOAP-2 imitating, video uploads,
    /// teaching new gestures (127.0.0.1 by default).
    Serve(cli::serve::ServeArgs),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Live(a) => cli::live::run(&a),
        Command::Demo(a) => cli::demo::run(&a),
        Command::Features(a) => cli::features::run(&a),
        Command::Train(a) => cli::train::run(&a),
        Command::Recognize(a) => cli::recognize::run(&a),
        Command::Evaluate(a) => cli::evaluate::run(&a),
        Command::Bench(a) => cli::bench::run(&a),
        Command::Synth(a) => cli::synth::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Mimic(a) => {
            cli::mimic::run(&a, &mudra::lexicon::Lexicon::builtin()).map(|()| ExitCode::SUCCESS)
        }
        Command::Motion(a) => cli::motion::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Track(a) => cli::track::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Serve(a) => cli::serve::run(&a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Rust ignores SIGPIPE, so `println!` panics when the reader of the output has gone
/// (`mudra track VIDEO | head`); command-line tools should end quietly instead, as with the
/// default action.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
