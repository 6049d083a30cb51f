//! Writing a synthetic dataset: one folder per gesture, one sample per performer and repetition,
//! as a folder of numbered PNG frames or an MP4 file (through the `ffmpeg` program). The dataset
//! is written into a temporary sibling folder and renamed into place at the end, so a reader
//! never sees half a dataset.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::distractors::{Distractor, NonSign, PassingHand};
use super::mp4::{Mp4Writer, cannot_run_ffmpeg};
use super::{FrameRenderer, Performer, RenderConfig, SampleVariation, render_clip, seeded_rng};
use crate::dataset::UNCLASSIFIED;
use crate::lexicon::{Gesture, Lexicon, SYSTEM_A, SYSTEM_B};
use crate::{Error, Result, RgbFrame};

/// How each sample is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// A folder of `000001.png`, `000002.png`, ... (RGB).
    Frames,
    /// One H.264 MP4 file (MPEG-4 part 2 when ffmpeg lacks libx264).
    Mp4,
}

/// A recording protocol: which gestures, how many performers and samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// System A: its 5 gestures, 3 performers, 10 samples a gesture (7 train + 3 test).
    A,
    /// System B: its 16 gestures, 5 performers, 35 samples a gesture (25 train + 10 test).
    B,
}

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetSpec {
    /// Gesture names (from the lexicon), in order.
    pub gestures: Vec<String>,
    /// Number of performers; samples are dealt to them in turn.
    pub performers: usize,
    /// Samples per gesture.
    pub samples: usize,
    /// Samples of movements that are no sign (fidgeting, scratching, a hand passing, in turn),
    /// in the class [`UNCLASSIFIED`]: examples for a null class or for measuring rejection.
    pub non_signs: usize,
    /// The seed everything derives from.
    pub seed: u64,
    /// Native recording.
    pub render: RenderConfig,
    /// Storage format.
    pub format: OutputFormat,
}

impl DatasetSpec {
    /// The default spec of a protocol: 640x480 at 15 fps, PNG frames, seed 0.
    pub fn protocol(p: Protocol) -> DatasetSpec {
        let (names, performers, samples): (&[&str], usize, usize) = match p {
            Protocol::A => (&SYSTEM_A, 3, 10),
            Protocol::B => (&SYSTEM_B, 5, 35),
        };
        DatasetSpec {
            gestures: names.iter().map(|s| s.to_string()).collect(),
            performers,
            samples,
            non_signs: 0,
            seed: 0,
            render: RenderConfig::default(),
            format: OutputFormat::Frames,
        }
    }

    /// Every sample to render, gesture by gesture: sample `k` of a gesture goes to performer
    /// `k % performers` as that performer's repetition `k / performers`.
    pub fn plan(&self, lexicon: &Lexicon) -> Result<Vec<SampleSpec>> {
        if self.gestures.is_empty() || self.performers == 0 || self.samples == 0 {
            return Err(Error::config("a dataset needs at least one gesture, one performer and one sample"));
        }
        self.render.validate()?;
        let gestures = lexicon.select(&self.gestures)?;
        for (i, g) in gestures.iter().enumerate() {
            if gestures[..i].iter().any(|o| o.name == g.name) {
                return Err(Error::config(format!("gesture {} is listed twice", g.name)));
            }
        }
        // Zero-padded so that names sort naturally as plain strings.
        let pw = digits(self.performers);
        let mut out = Vec::with_capacity(gestures.len() * self.samples + self.non_signs);
        let mut classes: Vec<(&str, usize)> =
            gestures.iter().map(|g| (g.name.as_str(), self.samples)).collect();
        if self.non_signs > 0 {
            classes.push((UNCLASSIFIED, self.non_signs));
        }
        for (g, count) in classes {
            let sw = digits(count.div_ceil(self.performers)).max(2);
            for k in 0..count {
                let (performer, sample) = (k % self.performers, k / self.performers);
                out.push(SampleSpec {
                    gesture: g.to_string(),
                    performer,
                    sample,
                    name: format!("p{:0pw$}_{:0sw$}", performer + 1, sample + 1),
                });
            }
        }
        Ok(out)
    }
}

fn digits(n: usize) -> usize {
    n.max(1).to_string().len()
}

/// One sample of a dataset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SampleSpec {
    /// Gesture name.
    pub gesture: String,
    /// Performer index (0-based).
    pub performer: usize,
    /// Repetition index of this performer (0-based).
    pub sample: usize,
    /// Folder (or file stem) name, `p<performer>_<sample>`, 1-based and zero-padded.
    pub name: String,
}

impl DatasetSpec {
    /// What sample `s` of the plan shows: its lexicon gesture, or for an [`UNCLASSIFIED`] sample a
    /// movement that is no sign (the kinds in turn, in the order the samples were dealt, each its
    /// own draw) and the hand that passes over it, if one does.
    pub fn movement(&self, lexicon: &Lexicon, s: &SampleSpec) -> Result<(Gesture, Option<PassingHand>)> {
        if s.gesture == UNCLASSIFIED {
            let k = s.sample * self.performers + s.performer;
            let kind = Distractor::ALL[k % Distractor::ALL.len()];
            let m = NonSign::random(kind, &mut seeded_rng(self.seed, &["non-sign"], &[k as u64]));
            return Ok((m.gesture, m.passing));
        }
        Ok((lexicon.select(&[&s.gesture])?[0].clone(), None))
    }
}

/// What [`write_dataset`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DatasetSummary {
    /// Samples written.
    pub samples: usize,
    /// Frames rendered.
    pub frames: usize,
    /// The video encoder used (`None` for PNG frames).
    pub encoder: Option<String>,
}

/// Renders `spec` into `out`, in parallel over samples. `out` must not exist or be an empty
/// folder, unless `force` (then it is replaced). `progress(done, total)` is called after each
/// sample, from worker threads.
pub fn write_dataset(
    lexicon: &Lexicon,
    spec: &DatasetSpec,
    out: &Path,
    force: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DatasetSummary> {
    let plan = spec.plan(lexicon)?;
    check_target(out, force)?;
    let encoder = match spec.format {
        OutputFormat::Frames => None,
        OutputFormat::Mp4 => Some(find_encoder()?),
    };
    let name = out
        .file_name()
        .ok_or_else(|| Error::input(out, "the output folder needs a name (not '/' or '..')"))?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = parent.join(format!(".{}.partial-{}", name.to_string_lossy(), std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    }
    let result = write_into(lexicon, spec, &plan, &tmp, encoder.as_deref(), progress);
    let frames = match result {
        Ok(f) => f,
        Err(e) => {
            // Best effort: the error that stopped us matters more than a leftover folder.
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    if out.exists() {
        let removed = if force { std::fs::remove_dir_all(out) } else { std::fs::remove_dir(out) };
        removed.map_err(|e| Error::io(out, e))?;
    }
    std::fs::rename(&tmp, out).map_err(|e| Error::io(out, e))?;
    Ok(DatasetSummary { samples: plan.len(), frames, encoder })
}

fn check_target(out: &Path, force: bool) -> Result<()> {
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(Error::input(out, "exists and is not a folder; choose another --out"));
    }
    let mut entries = std::fs::read_dir(out).map_err(|e| Error::io(out, e))?;
    if entries.next().is_some() && !force {
        return Err(Error::input(out, "is not empty; pass --force to replace it, or choose another --out"));
    }
    Ok(())
}

fn write_into(
    lexicon: &Lexicon,
    spec: &DatasetSpec,
    plan: &[SampleSpec],
    root: &Path,
    encoder: Option<&str>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<usize> {
    let mut classes: Vec<&str> = plan.iter().map(|s| s.gesture.as_str()).collect();
    classes.dedup();
    for name in classes {
        let dir = root.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    }
    let done = AtomicUsize::new(0);
    let frames = AtomicUsize::new(0);
    plan.par_iter().try_for_each(|s| -> Result<()> {
        let performer = Performer::new(spec.seed, s.performer);
        let (gesture, passing) = spec.movement(lexicon, s)?;
        let variation = SampleVariation::new(spec.seed, &gesture.name, s.performer, s.sample);
        let clip = render_clip(&gesture, &performer, &variation, &spec.render)?;
        let dir = root.join(&s.gesture);
        match encoder {
            None => write_frames(&clip, passing.as_ref(), &dir.join(&s.name))?,
            Some(enc) => write_mp4(&clip, passing.as_ref(), &dir.join(format!("{}.mp4", s.name)), enc)?,
        }
        frames.fetch_add(clip.frame_count(), Ordering::Relaxed);
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, plan.len());
        Ok(())
    })?;
    Ok(frames.into_inner())
}

fn write_frames(clip: &super::Clip, passing: Option<&PassingHand>, dir: &Path) -> Result<()> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let cfg = clip.config();
    let mut r = FrameRenderer::new(cfg.width, cfg.height)?;
    let mut frame = RgbFrame::new(cfg.width, cfg.height);
    for i in 0..clip.frame_count() {
        r.render_rgb(clip, i, &mut frame)?;
        if let Some(hand) = passing {
            hand.draw_over(clip, i, &mut frame);
        }
        let path = dir.join(format!("{:06}.png", i + 1));
        let file = std::fs::File::create(&path).map_err(|e| Error::io(&path, e))?;
        let enc = PngEncoder::new_with_quality(
            std::io::BufWriter::new(file),
            CompressionType::Fast,
            FilterType::Adaptive,
        );
        enc.write_image(&frame.data, cfg.width as u32, cfg.height as u32, image::ExtendedColorType::Rgb8)
            .map_err(|e| Error::input(&path, format!("cannot write PNG: {e}")))?;
    }
    Ok(())
}

/// The best MP4 video encoder of the installed `ffmpeg`: libx264, else mpeg4.
pub fn find_encoder() -> Result<String> {
    let out = Command::new(crate::source::ffmpeg::ffmpeg_program())
        .args(["-hide_banner", "-encoders"])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .map_err(cannot_run_ffmpeg)?;
    let list = String::from_utf8_lossy(&out.stdout);
    let has = |name: &str| list.lines().any(|l| l.split_whitespace().nth(1) == Some(name));
    if has("libx264") {
        Ok("libx264".into())
    } else if has("mpeg4") {
        Ok("mpeg4".into())
    } else {
        Err(Error::Ffmpeg(
            "this ffmpeg has neither the libx264 nor the mpeg4 encoder; use --format frames".into(),
        ))
    }
}

/// Encodes every frame of `clip` (with `passing` crossing it, if given) into an MP4 file at
/// `path` with `encoder` (see [`find_encoder`]).
pub fn write_mp4(
    clip: &super::Clip,
    passing: Option<&PassingHand>,
    path: &Path,
    encoder: &str,
) -> Result<()> {
    let cfg = clip.config();
    let mut out = Mp4Writer::create(path, cfg.width, cfg.height, cfg.fps, encoder)?;
    let mut r = FrameRenderer::new(cfg.width, cfg.height)?;
    let mut frame = RgbFrame::new(cfg.width, cfg.height);
    for i in 0..clip.frame_count() {
        r.render_rgb(clip, i, &mut frame)?;
        if let Some(hand) = passing {
            hand.draw_over(clip, i, &mut frame);
        }
        out.write(&frame)?;
    }
    out.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_sort_naturally_and_deal_performers() {
        let lex = Lexicon::builtin();
        let spec = DatasetSpec { samples: 35, ..DatasetSpec::protocol(Protocol::B) };
        let plan = spec.plan(&lex).unwrap();
        assert_eq!(plan.len(), 16 * 35);
        let first: Vec<&str> =
            plan.iter().filter(|s| s.gesture == "ALONE").map(|s| s.name.as_str()).collect();
        assert_eq!(first[0], "p1_01");
        assert_eq!(first[5], "p1_02");
        let mut sorted = first.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 35);
        let bad = DatasetSpec { gestures: vec!["NOPE".into()], ..DatasetSpec::protocol(Protocol::A) };
        assert!(bad.plan(&lex).is_err());
        let none = DatasetSpec { samples: 0, ..DatasetSpec::protocol(Protocol::A) };
        assert!(none.plan(&lex).is_err());
        let with = DatasetSpec { samples: 2, non_signs: 7, ..DatasetSpec::protocol(Protocol::A) };
        let plan = with.plan(&lex).unwrap();
        let non: Vec<&str> =
            plan.iter().filter(|s| s.gesture == UNCLASSIFIED).map(|s| s.name.as_str()).collect();
        assert_eq!((plan.len(), non.len()), (5 * 2 + 7, 7));
        assert_eq!((non[0], non[6]), ("p1_01", "p1_03"));
    }
}
