//! The embedded default: render both papers' protocols as synthetic sign videos, train and test
//! every classifier on both features, recognise one held-out video per gesture through the real
//! video path (MP4 through ffmpeg, where installed), and let the HOAP-2 imitate what was recognised.
//!
//! Rendering happens in memory and only the frames the temporal sampler keeps are drawn, so the
//! demo costs seconds, not minutes; the held-out videos are written as real MP4 files and go back
//! through decoding, exactly as a user's file would.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use crate::classify::{Labelled, NamedClassifier};
use crate::dataset::{Dataset, Sample, SampleData, SplitSpec, UNCLASSIFIED};
use crate::decision::DEFAULT_REJECTION_K;
use crate::evaluate::{EvalReport, EvaluateConfig, evaluate_extracted};
use crate::frame::{GrayFrame, RgbFrame};
use crate::lexicon::Lexicon;
use crate::model::{Model, TrainedOn};
use crate::pipeline::{Extracted, FrameFeatures, PipelineConfig};
use crate::preprocess::preprocess_frames;
use crate::recognize::Recognizer;
use crate::source::rgb_to_gray;
use crate::synth::{DatasetSpec, FrameRenderer, Performer, Protocol, SampleVariation, render_clip};
use crate::{Error, Result};

/// One protocol's synthetic dataset with its features.
pub struct Rendered {
    pub protocol: Protocol,
    pub dataset: Dataset,
    /// `extracted[sample][pipeline]`.
    pub extracted: Vec<Vec<Extracted>>,
    /// The render specifications, in sample order (to render a sample again in full).
    pub specs: Vec<crate::synth::SampleSpec>,
    pub seed: u64,
    pub render_s: f64,
}

/// The split a protocol's paper used: System A 7 train / 3 test, System B 25 / 10 per gesture.
pub fn protocol_split(p: Protocol, seed: u64) -> SplitSpec {
    match p {
        Protocol::A => SplitSpec::Count { train: 7, test: Some(3), seed },
        Protocol::B => SplitSpec::Count { train: 25, test: Some(10), seed },
    }
}

/// Short name of a protocol for folders and titles.
pub fn protocol_name(p: Protocol) -> &'static str {
    match p {
        Protocol::A => "system-a",
        Protocol::B => "system-b",
    }
}

/// Renders every sample of protocol `p` (only the sampled frames, at the pipelines' size) and
/// computes every pipeline's features. All `pipelines` must be video pipelines of one preprocessing.
pub fn render_protocol(
    lexicon: &Lexicon,
    p: Protocol,
    seed: u64,
    pipelines: &[PipelineConfig],
    on_sample: &(dyn Fn() + Sync),
) -> Result<Rendered> {
    let spec = DatasetSpec { seed, ..DatasetSpec::protocol(p) };
    render_dataset(lexicon, p, &spec, false, pipelines, on_sample)
}

/// As [`render_protocol`], for any dataset `spec` of protocol `p`'s signs (more performers,
/// more samples). With `camera`, frames are drawn at the spec's native render size and then
/// shrunk to the preprocessing's, as a camera's are; a model that will watch a camera should
/// learn from those (drawn at the small size directly, the edges differ enough to cost it signs).
pub fn render_dataset(
    lexicon: &Lexicon,
    p: Protocol,
    spec: &DatasetSpec,
    camera: bool,
    pipelines: &[PipelineConfig],
    on_sample: &(dyn Fn() + Sync),
) -> Result<Rendered> {
    let seed = spec.seed;
    let preprocess = match pipelines.first() {
        Some(PipelineConfig::Video { preprocess, .. }) => preprocess.clone(),
        _ => return Err(Error::config("the demo needs video feature pipelines")),
    };
    if pipelines.iter().any(|q| !matches!(q, PipelineConfig::Video { preprocess: r, .. } if *r == preprocess))
    {
        return Err(Error::config("the demo's pipelines must share one preprocessing"));
    }
    let specs = spec.plan(lexicon)?;
    let t = Instant::now();
    let (w, h) =
        if camera { (spec.render.width, spec.render.height) } else { (preprocess.width, preprocess.height) };
    let extracted = specs
        .par_iter()
        .map_init(
            // Per worker: a renderer and every pipeline's feature, planned once.
            || {
                let planned: Vec<FrameFeatures> = pipelines
                    .iter()
                    .filter_map(|q| match q {
                        PipelineConfig::Video { features, .. } => Some(FrameFeatures::new(features.clone())),
                        _ => None,
                    })
                    .collect();
                (FrameRenderer::new(w, h), planned)
            },
            |(renderer, planned), s| {
                let renderer = renderer.as_mut().map_err(|e| Error::config(e.to_string()))?;
                let (g, passing) = spec.movement(lexicon, s)?;
                let t = Instant::now();
                let clip = render_clip(
                    &g,
                    &Performer::new(seed, s.performer),
                    &SampleVariation::new(seed, &g.name, s.performer, s.sample),
                    &spec.render,
                )?;
                let mut frames = Vec::with_capacity(preprocess.frames);
                for i in clip.sample_indices(preprocess.frames) {
                    let mut f = GrayFrame::new(w, h);
                    match &passing {
                        None => renderer.render_gray(&clip, i, &mut f)?,
                        // A hand passing over a non-sign is drawn in colour, then made gray.
                        Some(hand) => {
                            let mut rgb = RgbFrame::new(w, h);
                            renderer.render_rgb(&clip, i, &mut rgb)?;
                            hand.draw_over(&clip, i, &mut rgb);
                            rgb_to_gray(&rgb.data, &mut f.data);
                        }
                    }
                    frames.push(f);
                }
                let frames = preprocess_frames(&frames, &preprocess)?.frames;
                let decode_ms = t.elapsed().as_secs_f64() * 1e3;
                let out = planned
                    .iter_mut()
                    .map(|stage| {
                        let t = Instant::now();
                        let sequence = stage.sequence(&frames)?;
                        Ok(Extracted::new(sequence, decode_ms, t.elapsed().as_secs_f64() * 1e3))
                    })
                    .collect::<Result<Vec<_>>>();
                on_sample();
                out
            },
        )
        .collect::<Result<Vec<_>>>()?;
    let mut classes: Vec<String> = spec.gestures.clone();
    if spec.non_signs > 0 {
        classes.push(UNCLASSIFIED.to_string());
    }
    let samples = specs
        .iter()
        .map(|s| Sample {
            name: format!("{}/{}", s.gesture, s.name),
            class: classes.iter().position(|c| *c == s.gesture).expect("planned gesture"),
            data: SampleData::Provided,
        })
        .collect();
    let dataset = Dataset {
        root: PathBuf::from(format!("synthetic {} protocol (seed {seed})", protocol_name(p))),
        classes,
        samples,
        given_test: None,
    };
    Ok(Rendered { protocol: p, dataset, extracted, specs, seed, render_s: t.elapsed().as_secs_f64() })
}

/// Evaluates every classifier on a rendered protocol with the paper's split.
pub fn evaluate_protocol(
    r: &Rendered,
    pipelines: &[PipelineConfig],
    classifiers: &[NamedClassifier],
    k: f64,
) -> Result<(EvaluateConfig, EvalReport)> {
    let cfg = EvaluateConfig {
        pipelines: pipelines.to_vec(),
        classifiers: classifiers.to_vec(),
        split: protocol_split(r.protocol, r.seed),
        negatives: Vec::new(),
        rejection_k: k,
    };
    let report = evaluate_extracted(&r.dataset, &r.extracted, &cfg)?;
    Ok((cfg, report))
}

/// One held-out gesture recognised from its MP4 file.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HeldOut {
    pub gesture: String,
    pub recognised: Option<String>,
    /// The file recognised, or `None` when ffmpeg is missing and the in-memory frames were used.
    pub video: Option<PathBuf>,
    /// Decoding + features + classification, ms.
    pub total_ms: f64,
}

/// Trains `classifier` on `features` with the protocol's training split, saves the model in
/// `dir/model.json`, writes the first held-out sample of every gesture as `dir/videos/<G>.mp4`
/// and recognises it through the video pipeline.
pub fn recognise_held_out(
    lexicon: &Lexicon,
    r: &Rendered,
    pipelines: &[PipelineConfig],
    features: usize,
    classifier: &NamedClassifier,
    dir: &Path,
) -> Result<(PathBuf, Vec<HeldOut>)> {
    let fold = protocol_split(r.protocol, r.seed).folds(&r.dataset, &[])?.remove(0);
    let sequences: Vec<_> = fold.train.iter().map(|&i| r.extracted[i][features].sequence.clone()).collect();
    let labels: Vec<usize> = fold.train.iter().map(|&i| r.dataset.samples[i].class).collect();
    let data = Labelled { classes: &r.dataset.classes, sequences: &sequences, labels: &labels };
    let trained_on = TrainedOn { dataset: r.dataset.describe(), samples: sequences.len() };
    let model = Model::fit(
        pipelines[features].clone(),
        &classifier.spec,
        Some(DEFAULT_REJECTION_K),
        &data,
        trained_on,
    )?;
    std::fs::create_dir_all(dir.join("videos")).map_err(|e| Error::io(dir, e))?;
    let model_path = dir.join("model.json");
    model.save(&model_path)?;
    let encoder = crate::synth::dataset::find_encoder().ok();
    let mut recognizer = Recognizer::new(model.clone())?;
    let mut out = Vec::new();
    for (c, gesture) in r.dataset.classes.iter().enumerate() {
        let Some(&i) = fold.test.iter().find(|&&i| r.dataset.samples[i].class == c) else { continue };
        let s = &r.specs[i];
        let (recognised, video, total_ms) = match &encoder {
            Some(enc) => {
                let g = lexicon.get(gesture).ok_or_else(|| Error::data(format!("no gesture {gesture}")))?;
                let clip = render_clip(
                    g,
                    &Performer::new(r.seed, s.performer),
                    &SampleVariation::new(r.seed, gesture, s.performer, s.sample),
                    &DatasetSpec::protocol(r.protocol).render,
                )?;
                let path = dir.join("videos").join(format!("{gesture}.mp4"));
                crate::synth::dataset::write_mp4(&clip, None, &path, enc)?;
                let t = Instant::now();
                let rec = recognizer.recognize(&path.to_string_lossy())?;
                (rec.label, Some(path), t.elapsed().as_secs_f64() * 1e3)
            }
            None => {
                let t = Instant::now();
                let p = model.decide_sequence(&r.extracted[i][features].sequence, None)?.prediction;
                (p.label.map(|l| model.classes[l].clone()), None, t.elapsed().as_secs_f64() * 1e3)
            }
        };
        out.push(HeldOut { gesture: gesture.clone(), recognised, video, total_ms });
    }
    Ok((model_path, out))
}

/// Writes `dir/index.html`: a small page linking the protocols' reports and the robot
/// animations in `dir/robot`.
pub fn write_index(dir: &Path, reports: &[(&str, EvalReport)]) -> Result<()> {
    use crate::report::escape_html;
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>mudra demo</title></head><body>\n<h1>mudra demo</h1>\n<ul>\n",
    );
    for (name, r) in reports {
        let best = r.results.iter().filter(|x| x.error.is_none()).map(|x| x.accuracy).fold(0.0, f64::max);
        html.push_str(&format!(
            "<li><a href=\"{name}/index.html\">{}</a>: {} (best accuracy {:.1}%)</li>\n",
            escape_html(name),
            escape_html(&r.dataset),
            100.0 * best
        ));
    }
    html.push_str("</ul>\n");
    let robot = dir.join("robot");
    if robot.is_dir() {
        html.push_str("<h2>HOAP-2 imitation</h2>\n");
        let mut gifs: Vec<_> = std::fs::read_dir(&robot)
            .map_err(|e| Error::io(&robot, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "gif"))
            .collect();
        gifs.sort();
        for g in gifs {
            let f = g.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            html.push_str(&format!(
                "<figure><img src=\"robot/{0}\"><figcaption>{0}</figcaption></figure>\n",
                escape_html(&f)
            ));
        }
    }
    html.push_str("</body></html>\n");
    crate::util::atomic_write(&dir.join("index.html"), html.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::RenderConfig;

    #[test]
    fn rendered_datasets_keep_their_non_signs_as_a_class() {
        let lexicon = Lexicon::builtin();
        let pipeline = crate::presets::pipeline("orientation", true).unwrap();
        let spec = DatasetSpec {
            performers: 1,
            samples: 1,
            non_signs: 3,
            render: RenderConfig::new(160, 120, 15.0),
            ..DatasetSpec::protocol(Protocol::A)
        };
        let r = render_dataset(&lexicon, Protocol::A, &spec, true, &[pipeline], &|| {}).unwrap();
        let null = r.dataset.classes.iter().position(|c| c == UNCLASSIFIED).expect("a class of non-signs");
        assert_eq!(null, r.dataset.classes.len() - 1);
        let seqs: Vec<&crate::Sequence> = r.extracted.iter().map(|e| &e[0].sequence).collect();
        let non: Vec<usize> = (0..seqs.len()).filter(|&i| r.dataset.samples[i].class == null).collect();
        assert_eq!((seqs.len(), non.len()), (5 + 3, 3));
        assert!(seqs.iter().all(|s| s.rows().flatten().all(|v| v.is_finite())));
        // A fidget, a scratch and a passing hand: three different movements, none a sign.
        for (k, &i) in non.iter().enumerate() {
            for &j in non[k + 1..].iter().chain(&(0..5).collect::<Vec<_>>()) {
                assert_ne!(
                    seqs[i], seqs[j],
                    "{} and {}",
                    r.dataset.samples[i].name, r.dataset.samples[j].name
                );
            }
        }
    }
}
