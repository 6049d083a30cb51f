//! `mudra recognize MODEL INPUT`: the label, every class's score and the time taken.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use mudra::model::Model;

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
}

pub fn run(a: &RecognizeArgs) -> anyhow::Result<ExitCode> {
    let model = Model::load(&a.model)?;
    let r = model.recognize(&a.input)?;
    let mimicked = match (&a.mimic, &r.label) {
        (Some(dir), Some(label)) => {
            let lexicon = mudra::lexicon::Lexicon::builtin();
            match lexicon.get(label) {
                Some(g) => Some(mudra::robot::mimic_to_dir(g, dir, &Default::default())?),
                None => {
                    eprintln!(
                        "'{label}' is not a gesture of the built-in lexicon: the robot has no motion for it"
                    );
                    None
                }
            }
        }
        (Some(_), None) => {
            eprintln!("unknown gesture: the robot does not move");
            None
        }
        _ => None,
    };
    if a.json {
        let scores: serde_json::Map<String, serde_json::Value> = model
            .classes
            .iter()
            .zip(&r.prediction.scores)
            .map(|(c, s)| (c.clone(), json_number(*s)))
            .collect();
        let out = serde_json::json!({
            "input": a.input,
            "label": r.label,
            "best": model.classes[r.prediction.best],
            "score_kind": r.prediction.kind,
            "scores": scores,
            "threshold": r.prediction.threshold,
            "rejected_because": r.rejected_because,
            "hand": r.hand,
            "features": model.pipeline.name(),
            "decode_ms": r.decode_ms,
            "feature_ms": r.feature_ms,
            "classify_ms": r.classify_ms,
            "mimic": mimicked.as_ref().map(|m| serde_json::json!({"csv": m.csv, "gif": m.gif, "rows": m.rows})),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        match &r.label {
            Some(l) => println!("{l}"),
            None if r.rejected_because.is_some() => println!(
                "unknown gesture (nearest: {}; {})",
                model.classes[r.prediction.best],
                r.rejected_because.as_deref().unwrap_or_default()
            ),
            None => match r.prediction.threshold {
                Some(t) => println!(
                    "unknown gesture (nearest: {}, score {:.4} beyond its threshold {t:.4})",
                    model.classes[r.prediction.best], r.prediction.scores[r.prediction.best]
                ),
                None => println!("unknown gesture (nearest: {})", model.classes[r.prediction.best]),
            },
        }
        let better = if r.prediction.kind.lower_is_better() { "lower is better" } else { "higher is better" };
        println!("scores ({:?}, {better}):", r.prediction.kind);
        let mut order: Vec<usize> = (0..model.classes.len()).collect();
        order.sort_by(|&x, &y| {
            let (a, b) = (r.prediction.scores[x], r.prediction.scores[y]);
            if r.prediction.kind.lower_is_better() { a.total_cmp(&b) } else { b.total_cmp(&a) }
        });
        for c in order {
            println!("  {:<16} {:.6}", model.classes[c], r.prediction.scores[c]);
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
        if let Some(m) = &mimicked {
            println!("HOAP-2 imitation: {} ({} rows), {}", m.csv.display(), m.rows, m.gif.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// JSON has no infinities: an impossible class scores null.
fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}
