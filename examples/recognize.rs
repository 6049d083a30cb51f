//! The README's library example: recognise one recording with a trained model, then let the
//! HOAP-2 imitate what was recognised.
//!
//! ```sh
//! mudra train my-gestures -o gestures.json
//! cargo run --release --example recognize -- gestures.json take.mp4 robot/
//! ```

use mudra::lexicon::Lexicon;
use mudra::model::Model;
use mudra::recognize::Recognizer;
use mudra::robot::{Mimicked, mimic_recognised};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, input, robot] = &args[..] else {
        anyhow::bail!("usage: recognize MODEL.json VIDEO ROBOT_DIR (a model from `mudra train`)");
    };
    // The model's feature extractor is planned once; `recognize` can then be called per input,
    // or frames fed one at a time with `push_frame` and `finish_gesture`.
    let mut recognizer = Recognizer::new(Model::load(model.as_ref())?)?;
    let r = recognizer.recognize(input)?;
    println!("{}", r.verdict(recognizer.model())); // the label, or "unknown gesture (why)"
    for (class, score) in r.ranked(recognizer.model()).iter().take(3) {
        println!("  {class:<16} {score:.4}");
    }
    match mimic_recognised(r.label.as_deref(), &Lexicon::builtin(), robot.as_ref(), &Default::default())? {
        Mimicked::Moved(out) => {
            println!("the HOAP-2 imitates it: {} and {}", out.csv.display(), out.gif.display())
        }
        Mimicked::NotInLexicon(label) => println!("{label} is no lexicon sign: the robot stays still"),
        Mimicked::Unknown => println!("unknown gesture: the robot stays still"),
    }
    Ok(())
}
