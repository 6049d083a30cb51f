//! `mudra recognize MODEL INPUT`: the label, every class's score and the time taken.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use mudra::model::Model;
use mudra::recognize::Recognizer;
use mudra::robot::{Mimicked, Repertoire, mimic_recognised};
use mudra::track::hand_shape::ShapeSummary;

#[derive(Args, Debug)]
pub struct RecognizeArgs {
    /// A model written by `mudra train`.
    pub model: PathBuf,
    /// A video file, frame folder, URL or camera (e.g. `v4l2:/dev/video0`), or a series text file
    /// for a series model.
    pub input: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Then make the HOAP-2 imitate the recognised gesture: write DIR/<GESTURE>.csv (Webots motion
    /// file) and DIR/<GESTURE>.gif. Nothing is written for an unknown gesture.
    #[arg(long, value_name = "DIR")]
    pub mimic: Option<PathBuf>,
    /// Track the hand with this tracker instead of the model's (tracked models only).
    #[arg(long, value_enum)]
    pub tracker: Option<super::options::TrackerKind>,
}

pub fn run(a: &RecognizeArgs) -> anyhow::Result<ExitCode> {
    let mut model = Model::load(&a.model)?;
    if let Some(kind) = a.tracker {
        super::options::set_tracker(&mut model.pipeline, kind);
    }
    let mut recognizer = Recognizer::new(model)?;
    let r = recognizer.recognize(&a.input)?;
    let model = recognizer.model();
    let mimicked = match &a.mimic {
        Some(dir) => {
            mimic_recognised(r.label.as_deref(), &Repertoire::for_model(model), dir, &Default::default())?
        }
        None => Mimicked::Unknown,
    };
    match (&mimicked, &a.mimic) {
        (Mimicked::NotInLexicon(l), _) => {
            eprintln!(
                "'{l}' is not a gesture of the built-in lexicon and the model keeps no taught motion for it: the robot has no motion for it"
            )
        }
        (Mimicked::Unknown, Some(_)) => eprintln!("unknown gesture: the robot does not move"),
        _ => {}
    }
    let moved = match &mimicked {
        Mimicked::Moved(m, source) => Some((m, source)),
        _ => None,
    };
    if a.json {
        let mut out = r.to_json(model);
        out["input"] = serde_json::json!(a.input);
        out["hand_shape"] = serde_json::json!(r.track.as_ref().and_then(ShapeSummary::of));
        out["mimic"] = serde_json::json!(moved.map(
            |(m, source)| serde_json::json!({"csv": m.csv, "gif": m.gif, "rows": m.rows, "source": source})
        ));
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", r.verdict(model));
    let better = if r.prediction.kind.lower_is_better() { "lower is better" } else { "higher is better" };
    println!("scores ({:?}, {better}):", r.prediction.kind);
    for (class, score) in r.ranked(model) {
        println!("  {class:<16} {score:.6}");
    }
    let features = if r.hand.is_some() { "tracking and features" } else { "features" };
    println!(
        "time: decode {:.1} ms, {features} {:.2} ms, classify {:.3} ms",
        r.decode_ms, r.feature_ms, r.classify_ms
    );
    if let Some(h) = &r.hand {
        println!(
            "hand: {} frames tracked, one fingertip in {:.0}% of them, tip width {:.3} of the frame",
            h.frames,
            100.0 * h.pointing_share,
            h.median_tip_width
        );
    }
    if let Some(shape) = r.track.as_ref().and_then(ShapeSummary::of) {
        println!("hand shape (21 landmarks): {shape}");
    }
    if let Some((m, source)) = moved {
        let how = match source {
            mudra::robot::MotionSource::Taught => "as its takes taught it",
            mudra::robot::MotionSource::Lexicon => "the lexicon's motion",
        };
        println!("HOAP-2 imitation ({how}): {} ({} rows), {}", m.csv.display(), m.rows, m.gif.display());
    }
    Ok(ExitCode::SUCCESS)
}
