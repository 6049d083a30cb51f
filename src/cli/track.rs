//! `mudra track VIDEO`: the fingertip path of an egocentric pointing gesture, as text or JSON,
//! optionally with an animated GIF of what the tracker saw.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use mudra::pipeline::tracked::{HandWindow, track_input, write_hand_sheet};
use mudra::source::Input;
use mudra::track::TrackerConfig;
use mudra::track::hand_shape::ShapeSummary;

use super::options::TrackerKind;
use mudra::track::overlay::{OverlayOptions, write_overlay_video};

#[derive(Args, Debug)]
pub struct TrackArgs {
    /// A video file, frame folder, URL or camera spec (as `mudra recognize` reads them).
    pub video: String,
    /// Write an animated GIF of the hand outline, fingertip and path over the frames.
    #[arg(long, value_name = "FILE.gif")]
    pub overlay: Option<PathBuf>,
    /// Width of the overlay GIF in pixels.
    #[arg(long, default_value_t = 320)]
    pub overlay_width: usize,
    /// Tracker settings as a JSON file (missing fields take their defaults); also spelt
    /// `--tracker-config`, as `features`, `train` and `evaluate` spell it.
    #[arg(long, visible_alias = "tracker-config", value_name = "FILE.json")]
    pub config: Option<PathBuf>,
    /// Working width of the tracker in pixels (overrides the config file).
    #[arg(long)]
    pub width: Option<usize>,
    /// Write a PNG contact sheet of the hand windows the hand-* features see (the tracked hand
    /// around its fingertip, cut out onto black), one per frame of the kept path.
    #[arg(long, value_name = "FILE.png")]
    pub hand_sheet: Option<PathBuf>,
    /// Print the whole track (every frame, the path, the shape cue) as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The tracker: `learned` runs MediaPipe's hand models (see scripts/fetch-models.sh), the
    /// classical tracker taking over where they find no hand; `holistic` the body's pose and both
    /// hands, as MediaPipe Holistic (the path and shape from the hand that moves most; the
    /// overlay draws the upper body and both hands) (overrides the config's `method`).
    /// Without it or a config file: the hybrid where the hand models are installed, else the
    /// classical tracker.
    #[arg(long, value_enum)]
    pub tracker: Option<TrackerKind>,
}

pub fn run(a: &TrackArgs) -> anyhow::Result<()> {
    let mut cfg = match &a.config {
        Some(p) => super::options::read_tracker_config(p)?,
        None => TrackerConfig::default(),
    };
    if let Some(w) = a.width {
        cfg.work_width = w;
    }
    cfg.validate()?;
    let input = Input::parse(&a.video);
    if let Some(kind) = a.tracker {
        cfg.method = kind.method();
    } else if a.config.is_none() {
        cfg.method = TrackerKind::default_here().method();
    }
    let clip = track_input(&input, &cfg)?;
    if let Some(path) = &a.hand_sheet {
        clip.require_tracked().context("there is no hand sheet to draw")?;
        write_hand_sheet(path, &HandWindow::default().cut(&clip)?, 10)?;
    }
    if clip.method != cfg.method {
        eprintln!(
            "the {} tracker followed no hand for long enough: the {} tracker took over",
            cfg.method.name(),
            clip.method.name()
        );
    }
    let (track, decode_ms, ms) = (clip.track, clip.decode_ms, clip.track_ms);
    if let Some(path) = &a.overlay {
        let opts = OverlayOptions { width: a.overlay_width, ..OverlayOptions::default() };
        write_overlay_video(&input, &track, path, &opts)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&track)?);
        return Ok(());
    }
    let found = track.frames.iter().filter(|f| f.fingertip.is_some()).count();
    println!(
        "{}: {:?} by the {} tracker, {} frames ({}x{}, tracked at {}x{}), hand in {found}, path of {} points, decoded in {:.0} ms, tracked in {ms:.0} ms",
        a.video,
        track.status,
        clip.method.name(),
        track.frames.len(),
        track.width,
        track.height,
        track.work_size.0,
        track.work_size.1,
        track.path_points.len(),
        decode_ms
    );
    println!(
        "shape: one fingertip in {:.0}% of path frames, {:.2} candidates on average, tip width {:.3} -> {}",
        100.0 * track.shape.pointing_share,
        track.shape.mean_candidates,
        track.shape.median_tip_width,
        if track.shape.is_pointing(0.5) { "pointing" } else { "not pointing" }
    );
    if !track.body.is_empty() {
        let n = track.body.len();
        let count =
            |f: &dyn Fn(&mudra::track::body::BodyFrame) -> bool| track.body.iter().filter(|b| f(b)).count();
        println!(
            "body in {} of {n} frames, the signer's left hand in {}, right hand in {}; {:.1} ms a frame",
            count(&|b| b.has_pose()),
            count(&|b| b.left.is_some()),
            count(&|b| b.right.is_some()),
            ms / n as f64
        );
    }
    if let Some(hand) = ShapeSummary::of(&track) {
        println!("hand shape (21 landmarks): {hand}");
    }
    for (f, p) in track.path_frames.iter().zip(&track.path_points) {
        println!("{f} {:.1} {:.1}", p[0], p[1]);
    }
    Ok(())
}
