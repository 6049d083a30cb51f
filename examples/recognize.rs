//! The README's library example: recognise one recording with a trained model, then let the
//! HOAP-2 imitate what was recognised.
//!
//! ```sh
//! mudra train my-gestures -o gestures.json
//! cargo run --release --example recognize -- gestures.json take.mp4 robot/
//! ```

use mudra::model::Model;
use mudra::recognize::Recognizer;
use mudra::robot::{Mimicked, Repertoire, mimic_recognised};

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
    // The robot signs back a sign as the model was taught it, else as the lexicon has it.
    let repertoire = Repertoire::for_model(recognizer.model());
    match mimic_recognised(r.label.as_deref(), &repertoire, robot.as_ref(), &Default::default())? {
        Mimicked::Moved(out, _) => {
            println!("the HOAP-2 imitates it: {} and {}", out.csv.display(), out.gif.display())
        }
        Mimicked::NotInLexicon(label) => println!("the robot has no motion for {label}: it stays still"),
        Mimicked::Unknown => println!("unknown gesture: the robot stays still"),
    }
    Ok(())
}
