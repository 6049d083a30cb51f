//! The library's recognition entry point fed frame by frame: a `Recognizer` built once from a
//! model recognises synthetic signs pushed one frame at a time, gesture after gesture.

use mudra::classify::Labelled;
use mudra::lexicon::Lexicon;
use mudra::model::{Model, TrainedOn};
use mudra::pipeline::Planned;
use mudra::recognize::Recognizer;
use mudra::synth::{FrameRenderer, Performer, RenderConfig, SampleVariation, render_clip};
use mudra::{RgbFrame, presets};

const GESTURES: [&str; 3] = ["ABOVE", "BELOW", "ACROSS"];

/// Every frame of one rendered sample, in colour at 160x120.
fn frames(gesture: &str, performer: usize, sample: usize) -> Vec<RgbFrame> {
    let lexicon = Lexicon::builtin();
    let g = lexicon.get(gesture).unwrap();
    let variation = SampleVariation::new(3, gesture, performer, sample);
    let clip = render_clip(g, &Performer::new(3, performer), &variation, &RenderConfig::default()).unwrap();
    let mut renderer = FrameRenderer::new(160, 120).unwrap();
    (0..clip.frame_count())
        .map(|i| {
            let mut f = RgbFrame::new(160, 120);
            renderer.render_rgb(&clip, i, &mut f).unwrap();
            f
        })
        .collect()
}

#[test]
fn frames_fed_one_at_a_time_are_recognised() {
    let pipeline = presets::pipeline("orientation", true).unwrap();
    let mut planned = Planned::new(pipeline.clone()).unwrap();
    let (mut sequences, mut labels) = (Vec::new(), Vec::new());
    for (c, g) in GESTURES.iter().enumerate() {
        for sample in 0..4 {
            sequences.push(planned.rgb_frames(&frames(g, sample % 2, sample), 30.0, 0.0).unwrap().sequence);
            labels.push(c);
        }
    }
    let classes: Vec<String> = GESTURES.iter().map(|g| g.to_string()).collect();
    let data = Labelled { classes: &classes, sequences: &sequences, labels: &labels };
    let spec = presets::classifier("bhattacharyya").unwrap();
    let trained_on = TrainedOn { dataset: "rendered".into(), samples: sequences.len() };
    let model = Model::fit(pipeline, &spec, None, &data, trained_on).unwrap();

    let mut recognizer = Recognizer::new(model).unwrap();
    for g in GESTURES {
        let held_out = frames(g, 2, 9);
        for f in &held_out {
            recognizer.push_frame(f.clone()).unwrap();
        }
        assert_eq!(recognizer.frames_fed(), held_out.len());
        let r = recognizer.finish_gesture(30.0).unwrap();
        assert_eq!(r.label.as_deref(), Some(g), "{}", r.verdict(recognizer.model()));
        assert_eq!(recognizer.frames_fed(), 0, "finishing starts the next gesture empty");
    }
    // A gesture's frames share one size; nothing fed is an error, not a panic.
    recognizer.push_frame(RgbFrame::new(160, 120)).unwrap();
    assert!(recognizer.push_frame(RgbFrame::new(80, 60)).is_err());
    recognizer.clear();
    assert!(recognizer.finish_gesture(30.0).is_err());
}
