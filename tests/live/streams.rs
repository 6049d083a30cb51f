//! Test streams for the live engine, built in the test: held-out synthetic signs of System A
//! joined by still pauses (the last frame held), rendered frame by frame so that memory stays
//! small, with their truth; and their scoring by the shipped scorer.

// Each test file that includes this module uses only some of it.
#![allow(dead_code)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use mudra::RgbFrame;
use mudra::classify::Labelled;
use mudra::demo::{protocol_split, render_protocol};
use mudra::evaluate::spotting::{self, ScoreOptions, SpottingReport};
use mudra::lexicon::Lexicon;
use mudra::live::{Segment, SpottedEvent, Truth};
use mudra::model::{Model, TrainedOn};
use mudra::synth::{
    FrameRenderer, Performer, Protocol, RenderConfig, SampleSpec, SampleVariation, render_clip,
};

/// A System A model (orientation histograms, Bhattacharyya, rejection at k = 3) trained on the
/// paper's 7 of 10 samples a gesture, and the 15 held-out samples, in a mixed order.
pub fn system_a() -> &'static (Model, Vec<SampleSpec>) {
    static MODEL: OnceLock<(Model, Vec<SampleSpec>)> = OnceLock::new();
    MODEL.get_or_init(|| {
        let lex = Lexicon::builtin();
        let pipe = mudra::presets::pipeline("orientation", true).unwrap();
        let r = render_protocol(&lex, Protocol::A, 0, std::slice::from_ref(&pipe), &|| {}).unwrap();
        let fold = protocol_split(Protocol::A, 0).folds(&r.dataset, &[]).unwrap().remove(0);
        let seqs: Vec<_> = fold.train.iter().map(|&i| r.extracted[i][0].sequence.clone()).collect();
        let labels: Vec<usize> = fold.train.iter().map(|&i| r.dataset.samples[i].class).collect();
        let data = Labelled { classes: &r.dataset.classes, sequences: &seqs, labels: &labels };
        let spec = mudra::presets::classifier("bhattacharyya").unwrap();
        let on = TrainedOn { dataset: "synthetic System A".into(), samples: seqs.len() };
        let model = Model::fit(pipe, &spec, Some(3.0), &data, on).unwrap();
        // Gestures interleaved (ABOVE, BELOW, ... then the second take of each), not in blocks.
        let mut held: Vec<SampleSpec> = fold.test.iter().map(|&i| r.specs[i].clone()).collect();
        held.sort_by_key(|s| (s.sample, s.performer, s.gesture.clone()));
        (model, held)
    })
}

/// Renders `specs` at `size` and `fps`, each clip followed by `pause_s` of its last frame held,
/// calling `each(frame, t)` for every frame; returns the truth: the stream's rate and length, and
/// each sign's movement (the clip without its rest lead-in and lead-out).
pub fn render_signs(
    specs: &[SampleSpec],
    size: (usize, usize),
    fps: f64,
    pause_s: f64,
    mut each: impl FnMut(&RgbFrame, f64),
) -> Truth {
    let lex = Lexicon::builtin();
    let mut renderer = FrameRenderer::new(size.0, size.1).unwrap();
    let mut frame = RgbFrame::new(size.0, size.1);
    let (mut n, mut truth) = (0usize, Vec::new());
    for s in specs {
        let g = lex.get(&s.gesture).unwrap();
        let v = SampleVariation::new(0, &s.gesture, s.performer, s.sample);
        let clip =
            render_clip(g, &Performer::new(0, s.performer), &v, &RenderConfig::new(640, 480, fps)).unwrap();
        let t0 = n as f64 / fps;
        truth.push(Segment {
            start: t0 + v.lead_in_s,
            end: t0 + clip.duration_s() - v.lead_out_s,
            label: Some(s.gesture.clone()),
            source: None,
        });
        let frames = clip.frame_count() + (pause_s * fps).round() as usize;
        for i in 0..frames {
            if i < clip.frame_count() {
                renderer.render_rgb(&clip, i, &mut frame).unwrap();
            }
            each(&frame, n as f64 / fps);
            n += 1;
        }
    }
    Truth::new(fps, n as f64 / fps, truth).expect("a valid truth")
}

/// Encodes the stream of [`render_signs`] as an MP4 file (libx264 or mpeg4) through ffmpeg.
pub fn write_signs_mp4(
    path: &Path,
    specs: &[SampleSpec],
    size: (usize, usize),
    fps: f64,
    pause_s: f64,
) -> Truth {
    let encoder = mudra::synth::dataset::find_encoder().unwrap();
    let mut child = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s"])
        .arg(format!("{}x{}", size.0, size.1))
        .args(["-r", &fps.to_string(), "-i", "-", "-c:v", &encoder, "-pix_fmt", "yuv420p", "-g", "30"])
        .arg(path)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let truth = render_signs(specs, size, fps, pause_s, |f, _| stdin.write_all(&f.data).unwrap());
    drop(stdin);
    assert!(child.wait().unwrap().success(), "ffmpeg could not encode the test stream");
    truth
}

/// `events` scored against `truth` by the shipped scorer, as `mudra evaluate` scores a stream.
pub fn score(events: &[SpottedEvent], truth: &Truth) -> SpottingReport {
    spotting::score(events, &truth.segments, &ScoreOptions::new(truth.fps, truth.duration_s))
        .expect("a stream built here scores")
}

/// A report's counts in one line, for an assertion's message.
pub fn summary(r: &SpottingReport) -> String {
    format!(
        "{} true gestures, {} events: {} matched, {} unknown, {} unmatched detections ({} false alarms); \
         F1 {:.3}, mean Jaccard {:.3}, median latency {:?} ms",
        r.truth_gestures,
        r.events,
        r.matched,
        r.unknown_events,
        r.wrong.len(),
        r.false_alarms,
        r.f1,
        r.mean_jaccard,
        r.latency_ms_median.map(f64::round)
    )
}
