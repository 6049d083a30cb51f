//! Continuous synthetic streams: long recordings of lexicon signs separated by rests and by
//! movements that are no sign (fidgeting, scratching, a hand passing), with their truth.
//!
//! A stream is planned as a list of pieces, each one movement with the rest around it: half of
//! each rest before the movement and half after, so that pieces meet in the middle of a rest.
//! Performers take turns in blocks (a cut between blocks, inside a longer rest). Within a block
//! the recording conditions (light, flicker, noise level, sway, tremor) belong to the performer's
//! session and run on across pieces, so that only the movements move. Frames are drawn one at a
//! time ([`Continuous::frames`]): memory does not grow with the stream's length.

use std::path::Path;

use rand::Rng;
use rand::seq::SliceRandom;

use super::distractors::{Distractor, NonSign, PassingHand};
use super::{Clip, FrameRenderer, Performer, RenderConfig, SampleVariation, render_clip, seeded_rng};
use crate::dataset::truth::{Segment, Truth};
use crate::lexicon::Lexicon;
use crate::{Error, Result, RgbFrame};

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuousSpec {
    /// Signs to perform (lexicon names), each about equally often, in a seeded random order.
    pub gestures: Vec<String>,
    /// Length of the stream in minutes (it ends with the first piece that reaches it).
    pub minutes: f64,
    /// Performers, taking turns in equal blocks.
    pub performers: usize,
    /// The seed everything derives from.
    pub seed: u64,
    /// Native recording (size, rate, lighting, noise).
    pub render: RenderConfig,
    /// Shortest and longest rest between two movements, seconds.
    pub rest_s: (f64, f64),
    /// Share of movements that are no sign, in [0, 1).
    pub distractors: f64,
    /// Scale of the performers' tremor against the datasets' 0.2 to 1 degree (in [0, 1]): a
    /// relaxed arm held for minutes trembles far less (physiological tremor moves a fingertip
    /// by well under a millimetre; 1 degree at the shoulder is a centimetre).
    pub tremor: f64,
}

impl ContinuousSpec {
    /// `gestures` for `minutes` by 3 performers, rests of 1 to 3 s, a quarter of the movements
    /// no sign, a tenth of the datasets' tremor, 640x480 at 15 fps.
    pub fn new(gestures: Vec<String>, minutes: f64) -> ContinuousSpec {
        ContinuousSpec {
            gestures,
            minutes,
            performers: 3,
            seed: 0,
            render: RenderConfig::default(),
            rest_s: (1.0, 3.0),
            distractors: 0.25,
            tremor: 0.1,
        }
    }

    fn validate(&self) -> Result<()> {
        self.render.validate()?;
        let (lo, hi) = self.rest_s;
        let bad = |m: String| Err(Error::config(m));
        if self.gestures.is_empty() || self.performers == 0 {
            return bad("a continuous stream needs at least one gesture and one performer".into());
        }
        if !(self.minutes.is_finite() && self.minutes > 0.0 && self.minutes <= 600.0) {
            return bad(format!("--minutes {} must be in (0, 600]", self.minutes));
        }
        if !(lo.is_finite() && hi.is_finite() && 0.2 <= lo && lo <= hi && hi <= 60.0) {
            return bad(format!("rests of {lo} to {hi} s: give 0.2 <= shortest <= longest <= 60"));
        }
        if !(0.0..=1.0).contains(&self.tremor) {
            return bad(format!("--tremor {} must be in [0, 1]", self.tremor));
        }
        if !(0.0..1.0).contains(&self.distractors) {
            return bad(format!("--distractors {} must be in [0, 1)", self.distractors));
        }
        Ok(())
    }
}

/// One planned movement with its rests.
#[derive(Clone, Debug)]
struct Piece {
    clip: Clip,
    /// First stream frame of the piece.
    start: usize,
    /// The truth segment of its movement.
    segment: Segment,
    /// A hand crossing the frame during the movement.
    passing: Option<PassingHand>,
}

/// A planned continuous stream: its truth, and its frames on request.
#[derive(Clone, Debug)]
pub struct Continuous {
    pieces: Vec<Piece>,
    render: RenderConfig,
    frames: usize,
}

impl Continuous {
    /// Plans the stream of `spec` from `lexicon` (draws nothing).
    pub fn plan(lexicon: &Lexicon, spec: &ContinuousSpec) -> Result<Continuous> {
        spec.validate()?;
        let signs = lexicon.select(&spec.gestures)?;
        let cfg = &spec.render;
        let fps = cfg.fps;
        let mut rng = seeded_rng(spec.seed, &["continuous"], &[]);
        let target = (spec.minutes * 60.0 * fps).round() as usize;
        // Pieces per performer block: the whole stream split evenly, judged by the mean piece.
        let mean_piece_s = 0.5 * (spec.rest_s.0 + spec.rest_s.1) + 2.5;
        let per_block =
            ((spec.minutes * 60.0 / mean_piece_s / spec.performers as f64).ceil() as usize).max(1);
        let (mut pieces, mut deck): (Vec<Piece>, Vec<usize>) = (Vec::new(), Vec::new());
        let mut at = 0usize;
        let mut rest_after = 0.5 * rng.random_range(spec.rest_s.0..=spec.rest_s.1);
        while at < target {
            let n = pieces.len();
            let performer = (n / per_block) % spec.performers;
            let new_block = n % per_block == 0;
            let rest = rng.random_range(spec.rest_s.0..=spec.rest_s.1);
            // A new performer starts after a long still stretch, so a spotter can settle.
            let lead_in = if new_block { spec.rest_s.1 + 1.0 } else { rest_after };
            rest_after = 0.5 * rest;
            let lead_in = (lead_in * fps).round() / fps;
            let lead_out = (rest_after * fps).round().max(1.0) / fps;
            let session = session_variation(spec.seed, performer);
            let (gesture, label, passing) = if rng.random_bool(spec.distractors) {
                let d = Distractor::ALL[rng.random_range(0..Distractor::ALL.len())];
                let m = NonSign::random(d, &mut rng);
                (m.gesture, None, m.passing)
            } else {
                if deck.is_empty() {
                    deck = (0..signs.len()).collect();
                    deck.shuffle(&mut rng);
                }
                let g = signs[deck.pop().unwrap_or(0)].clone();
                let name = g.name.clone();
                (g, Some(name), None)
            };
            let mut v = SampleVariation::new(spec.seed, &gesture.name, performer, n);
            continue_session(&mut v, &session, at as f64 / fps);
            v.tremor_deg *= spec.tremor;
            v.lead_in_s = lead_in;
            v.lead_out_s = lead_out;
            let clip = render_clip(&gesture, &Performer::new(spec.seed, performer), &v, cfg)?;
            // The movement: the frames whose phase lies in [0, 1].
            let first = at + (lead_in * fps).round() as usize;
            let last = (at + ((lead_in + clip.motion_s) * fps + 1e-9).floor() as usize)
                .min(at + clip.frame_count() - 1);
            let segment = Segment { start: first as f64 / fps, end: last as f64 / fps, label, source: None };
            pieces.push(Piece { start: at, segment, passing, clip });
            at = pieces[n].start + pieces[n].clip.frame_count();
        }
        Ok(Continuous { pieces, render: cfg.clone(), frames: at })
    }

    /// Frames in the stream.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Length in seconds.
    pub fn duration_s(&self) -> f64 {
        self.frames as f64 / self.render.fps
    }

    /// The recording configuration (size and rate of every frame).
    pub fn render_config(&self) -> &RenderConfig {
        &self.render
    }

    /// Every movement's segment, in order: signs with their label, the others with `None`.
    pub fn truth(&self) -> Vec<Segment> {
        self.pieces.iter().map(|p| p.segment.clone()).collect()
    }

    /// The truth as a truth file's contents.
    pub fn truth_file(&self) -> Result<Truth> {
        Truth::new(self.render.fps, self.duration_s(), self.truth())
    }

    /// Draws the stream: every frame (RGB, native size) with its time `k / fps`.
    pub fn frames(&self) -> ContinuousFrames<'_> {
        ContinuousFrames { plan: self, piece: 0, local: 0, renderer: None }
    }
}

/// The recording conditions of one performer's session: light, flicker, noise, sway and tremor.
fn session_variation(seed: u64, performer: usize) -> SampleVariation {
    SampleVariation::new(seed, "SESSION", performer, 0)
}

/// Gives `v` the session's recording conditions, with the phases of every oscillation moved on
/// to `t0` seconds, so that light, sway and tremor run on from one piece to the next.
fn continue_session(v: &mut SampleVariation, s: &SampleVariation, t0: f64) {
    let tau = std::f64::consts::TAU;
    v.gain = s.gain;
    v.gradient = s.gradient;
    v.flicker = (s.flicker.0, s.flicker.1, s.flicker.2 + tau * s.flicker.1 * t0);
    v.flicker_jitter = s.flicker_jitter;
    v.noise_sigma = s.noise_sigma;
    v.sway = s.sway;
    v.sway_hz = s.sway_hz;
    v.sway_phase = s.sway_phase + tau * s.sway_hz * t0;
    // The tremor's main component runs on exactly; its smaller second one may jump by a fraction
    // of a degree, in the middle of a rest.
    v.tremor_deg = s.tremor_deg;
    v.tremor_hz = s.tremor_hz;
    for (p, q) in v.tremor_phase.iter_mut().zip(s.tremor_phase) {
        *p = (q + tau * s.tremor_hz * t0).rem_euclid(tau);
    }
    v.flicker.2 = v.flicker.2.rem_euclid(tau);
    v.sway_phase = v.sway_phase.rem_euclid(tau);
}

/// The frames of a [`Continuous`] stream, drawn one at a time (see [`Continuous::frames`]).
pub struct ContinuousFrames<'a> {
    plan: &'a Continuous,
    piece: usize,
    local: usize,
    renderer: Option<FrameRenderer>,
}

impl ContinuousFrames<'_> {
    fn draw(&mut self) -> Result<RgbFrame> {
        let (w, h) = (self.plan.render.width, self.plan.render.height);
        let renderer = match &mut self.renderer {
            Some(r) => r,
            None => self.renderer.insert(FrameRenderer::new(w, h)?),
        };
        let piece = &self.plan.pieces[self.piece];
        let mut frame = RgbFrame::new(w, h);
        renderer.render_rgb(&piece.clip, self.local, &mut frame)?;
        if let Some(hand) = &piece.passing {
            hand.draw_over(&piece.clip, self.local, &mut frame);
        }
        Ok(frame)
    }
}

impl Iterator for ContinuousFrames<'_> {
    type Item = Result<(RgbFrame, f64)>;

    fn next(&mut self) -> Option<Self::Item> {
        let piece = self.plan.pieces.get(self.piece)?;
        let k = piece.start + self.local;
        let item = self.draw().map(|f| (f, k as f64 / self.plan.render.fps));
        self.local += 1;
        if self.local >= piece.clip.frame_count() {
            self.piece += 1;
            self.local = 0;
        }
        if item.is_err() {
            self.piece = self.plan.pieces.len();
        }
        Some(item)
    }
}

/// What [`write_continuous`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuousSummary {
    /// Frames encoded.
    pub frames: usize,
    /// Length in seconds.
    pub duration_s: f64,
    /// Signs performed.
    pub signs: usize,
    /// Non-sign movements.
    pub movements: usize,
    /// The video encoder used.
    pub encoder: String,
}

/// Renders the stream of `spec` into the MP4 file `video` (through ffmpeg, frame by frame) and
/// its truth into `truth` (see [`crate::dataset::truth`]). The video is encoded into a temporary
/// file beside it and renamed when complete; an existing `video` is refused unless `force`.
/// `progress(done, total)` is called every second of stream.
pub fn write_continuous(
    lexicon: &Lexicon,
    spec: &ContinuousSpec,
    video: &Path,
    truth: &Path,
    force: bool,
    progress: &dyn Fn(usize, usize),
) -> Result<ContinuousSummary> {
    let plan = Continuous::plan(lexicon, spec)?;
    if video.exists() && !force {
        return Err(Error::input(video, "exists; pass --force to replace it, or choose another --out"));
    }
    crate::util::atomic::check_destination(video)?;
    crate::util::atomic::check_destination(truth)?;
    let encoder = super::dataset::find_encoder()?;
    let name = video.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    // Same extension, so ffmpeg picks the same container.
    let tmp = video.with_file_name(format!(".partial-{}-{name}", std::process::id()));
    let written = (|| {
        let cfg = plan.render_config();
        let mut out = super::mp4::Mp4Writer::create(&tmp, cfg.width, cfg.height, cfg.fps, &encoder)?;
        let total = plan.frame_count();
        let step = (cfg.fps.round() as usize).max(1);
        for (k, item) in plan.frames().enumerate() {
            out.write(&item?.0)?;
            if k % step == 0 {
                progress(k, total);
            }
        }
        out.finish()?;
        std::fs::rename(&tmp, video).map_err(|e| Error::io(video, e))
    })();
    if let Err(e) = written {
        // Best effort: the error that stopped us matters more than a leftover file.
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    let t = plan.truth_file()?;
    t.save(truth)?;
    let signs = t.segments.iter().filter(|s| s.label.is_some()).count();
    Ok(ContinuousSummary {
        frames: plan.frame_count(),
        duration_s: plan.duration_s(),
        signs,
        movements: t.segments.len() - signs,
        encoder,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(distractors: f64) -> ContinuousSpec {
        ContinuousSpec {
            render: RenderConfig::new(64, 48, 10.0),
            distractors,
            ..ContinuousSpec::new(vec!["ABOVE".into(), "BELOW".into()], 1.0)
        }
    }

    #[test]
    fn plan_covers_the_minutes_with_ordered_truth() {
        let lex = Lexicon::builtin();
        let plan = Continuous::plan(&lex, &small(0.3)).unwrap();
        assert!(plan.duration_s() >= 60.0 && plan.duration_s() < 70.0, "{}", plan.duration_s());
        let truth = plan.truth_file().unwrap();
        assert!(truth.segments.iter().any(|s| s.label.is_none()));
        assert!(truth.segments.iter().filter(|s| s.label.as_deref() == Some("ABOVE")).count() >= 3);
        // Rests between movements.
        assert!(truth.segments.windows(2).all(|w| w[1].start - w[0].end >= 0.5));
        // Deterministic from the seed.
        assert_eq!(Continuous::plan(&lex, &small(0.3)).unwrap().truth(), plan.truth());
        let other = Continuous::plan(&lex, &ContinuousSpec { seed: 9, ..small(0.3) }).unwrap();
        assert_ne!(other.truth(), plan.truth());
    }

    #[test]
    fn frames_come_one_at_a_time_and_move_only_in_movements() {
        let lex = Lexicon::builtin();
        let spec = ContinuousSpec {
            minutes: 0.25,
            render: RenderConfig { noise: false, ..small(0.0).render },
            ..small(0.0)
        };
        let plan = Continuous::plan(&lex, &spec).unwrap();
        let truth = plan.truth();
        let mut prev: Option<RgbFrame> = None;
        let (mut n, mut still_in_rest, mut rest_frames) = (0, 0, 0);
        for item in plan.frames() {
            let (f, t) = item.unwrap();
            assert!((t - n as f64 / 10.0).abs() < 1e-9);
            let resting = truth.iter().all(|s| t < s.start - 0.15 || t > s.end + 0.15);
            if let (Some(p), true) = (&prev, resting) {
                rest_frames += 1;
                let diff: u64 = p.data.iter().zip(&f.data).map(|(a, b)| a.abs_diff(*b) as u64).sum();
                if diff < (f.data.len() as u64) {
                    still_in_rest += 1;
                }
            }
            prev = Some(f);
            n += 1;
        }
        assert_eq!(n, plan.frame_count());
        // At rest the picture barely changes (tremor, sway and flicker only), bar the cuts.
        assert!(still_in_rest * 10 >= rest_frames * 9, "{still_in_rest} of {rest_frames}");
    }

    #[test]
    fn bad_specs_are_refused() {
        let lex = Lexicon::builtin();
        assert!(Continuous::plan(&lex, &ContinuousSpec { minutes: 0.0, ..small(0.0) }).is_err());
        assert!(Continuous::plan(&lex, &ContinuousSpec { distractors: 1.0, ..small(0.0) }).is_err());
        assert!(Continuous::plan(&lex, &ContinuousSpec { rest_s: (3.0, 1.0), ..small(0.0) }).is_err());
        assert!(
            Continuous::plan(&lex, &ContinuousSpec { gestures: vec!["NOPE".into()], ..small(0.0) }).is_err()
        );
    }
}
