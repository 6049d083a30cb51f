//! `mudra live MODEL [INPUT]`: gestures spotted in a camera or stream as they happen, one line
//! per gesture, the HOAP-2 answering each.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::Args;
use mudra::live::copy::{LiveCopy, session_motion};
use mudra::live::mimic::{MimicFiles, MimicTargets, MimicWorker};
use mudra::live::{Engine, LiveInput, Next, ReaderConfig, SpottedEvent, Spotter};
use mudra::model::Model;
use mudra::source::Input;

use super::live_status::{Status, TERMINAL};

/// Exit status when the input failed part-way (ffmpeg died, the stream broke).
const INPUT_FAILED: u8 = 3;

/// Set by the SIGINT handler, polled by the main loop.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[derive(Args, Debug)]
#[command(after_help = "Exit status: 0 when the input ended or Ctrl-C stopped it, 1 when it could not \
start (no camera, no model), 3 when the input failed part-way (the gestures before were printed).")]
pub struct LiveArgs {
    /// A model written by `mudra train` (a video or fingertip model).
    pub model: PathBuf,
    /// A camera (`v4l2:/dev/video0`, `/dev/video1`), a video file (played at its own frame rate),
    /// a frame folder, a URL (`rtsp://...`), or any ffmpeg input (`-f FORMAT ARG`, `lavfi:...`).
    #[arg(default_value = "v4l2:/dev/video0")]
    pub input: String,
    /// Read a file as fast as it decodes instead of at its own frame rate (no frame is dropped).
    #[arg(long)]
    pub fast: bool,
    /// One JSON object a line per gesture (start, end, label, reason, scores, latency_ms),
    /// flushed as it happens.
    #[arg(long)]
    pub json: bool,
    /// Make the HOAP-2 answer each recognised gesture: write DIR/<GESTURE>.csv (Webots motion
    /// file) as it happens. Unknown gestures and gestures outside the lexicon move nothing.
    #[arg(long, value_name = "DIR")]
    pub mimic: Option<PathBuf>,
    /// With --mimic, also write DIR/<GESTURE>.gif (the robot's playback).
    #[arg(long, requires = "mimic")]
    pub gif: bool,
    /// With --mimic: the robot also copies the person's arms frame by frame (the holistic
    /// tracker's pose on a thread of its own, beside recognition; needs the body models), written
    /// at the end as DIR/copy.csv (and DIR/copy.gif with --gif). A recognised sign is still
    /// answered with its own motion file.
    #[arg(long, requires = "mimic")]
    pub copy: bool,
    /// Make a running Webots HOAP-2 answer each recognised gesture: its controller field set to
    /// `<extern>`, and WEBOTS_CONTROLLER_URL (`tcp://HOST:PORT/ROBOT_NAME`) saying where it is.
    /// Motions play one after the other at the sample controller's 50 ms step. Needs a mudra
    /// built with the `webots` feature.
    #[arg(long)]
    pub webots: bool,
    /// Frames held between the reader and the recogniser; when full, new frames of a live source
    /// are dropped and counted.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub queue: usize,
    /// No status line, even on a terminal.
    #[arg(long)]
    pub no_status: bool,
    /// Track the hand with this tracker instead of the model's (tracked models only).
    #[arg(long, value_enum)]
    pub tracker: Option<super::options::TrackerKind>,
    /// The engine's settings as a JSON object whose fields replace the model's defaults, e.g.
    /// `{"quiet_s": 0.2, "min_s": 0.4}` (the fields are those of `LiveConfig` in the library's
    /// documentation: motion thresholds, quiet time, shortest and longest gesture, pre-roll).
    #[arg(long, value_name = "FILE.json")]
    pub live_config: Option<PathBuf>,
}

/// The engine for `model`: the defaults for its pipeline, changed by the settings file if given.
pub(super) fn engine_for(model: Model, settings: Option<&std::path::Path>) -> anyhow::Result<Engine> {
    let defaults = mudra::live::LiveConfig::for_pipeline(&model.pipeline);
    let cfg = match settings {
        Some(path) => defaults.with_file(path)?,
        None => defaults,
    };
    Ok(Engine::with_config(model, cfg)?)
}

/// How the stream ended.
enum End {
    Ended,
    Interrupted,
    Failed(String),
}

pub fn run(a: &LiveArgs) -> anyhow::Result<ExitCode> {
    if a.queue == 0 {
        anyhow::bail!("--queue 0 holds no frame: give at least 1 (8 is usual)");
    }
    let mut model = Model::load(&a.model)?;
    if let Some(kind) = a.tracker {
        super::options::set_tracker(&mut model.pipeline, kind);
    }
    let mut engine = engine_for(model, a.live_config.as_deref())?;
    let input = Input::parse(&a.input);
    let file = matches!(input, Input::File(_) | Input::Images(_));
    let cfg = ReaderConfig {
        capacity: a.queue,
        pace: file && !a.fast,
        drop_when_full: !(file && a.fast),
        ..ReaderConfig::default()
    };
    let robot = if a.webots { Some(webots_driver()?) } else { None };
    let mut mimic = match (&a.mimic, robot) {
        (None, None) => None,
        (dir, robot) => {
            let repertoire = mudra::robot::Repertoire::for_model(engine.model());
            Some(MimicWorker::to(MimicTargets { dir: dir.clone(), gif: a.gif, robot }, repertoire)?)
        }
    };
    let copy_opts = mudra::robot::copy::CopyOptions::default();
    let (mut copy, tap) = match a.copy {
        true => {
            let (copy, feed) = LiveCopy::spawn(copy_opts)?;
            (Some(copy), Some(feed.into_tap()))
        }
        false => (None, None),
    };
    let mut live = LiveInput::open_tapped(&input, &cfg, tap)?;
    install_interrupt_handler();
    let status = (std::io::stderr().is_terminal() && !a.no_status)
        .then(|| Status::spawn(engine.watch(), live.dropped_counter()));
    let began = Instant::now();
    let mut events: Vec<SpottedEvent> = Vec::new();
    let mut copied = Vec::new();
    let end = loop {
        if INTERRUPTED.load(Ordering::Relaxed) {
            break End::Interrupted;
        }
        match live.next(Duration::from_millis(100)) {
            Next::Frame(f) => {
                if let Some(c) = copy.as_mut() {
                    copied.extend(c.poll());
                }
                let pushed = engine.push(&f.frame, f.t);
                live.recycle(f.frame);
                match pushed {
                    Ok(found) => report(&found, a.json, &mut mimic, &mut events)?,
                    Err(e) => break End::Failed(e.to_string()),
                }
            }
            Next::Waiting => {}
            Next::Ended => break End::Ended,
            // ffmpeg also gets the terminal's Ctrl-C and may die of it first.
            Next::Failed(_) if INTERRUPTED.load(Ordering::Relaxed) => break End::Interrupted,
            Next::Failed(e) => break End::Failed(e.to_string()),
        }
    };
    live.stop(Duration::from_secs(1));
    let last = engine.finish()?;
    report(&last, a.json, &mut mimic, &mut events)?;
    if let Some(s) = status {
        s.stop();
    }
    let wall = began.elapsed().as_secs_f64();
    let stats = engine.stats();
    let unknown = events.iter().filter(|e| e.label.is_none()).count();
    let how = match &end {
        End::Ended => "input ended".to_string(),
        End::Interrupted => "stopped (Ctrl-C)".to_string(),
        End::Failed(why) => format!("input failed: {why}"),
    };
    let mut latencies: Vec<f64> = events.iter().filter(|e| e.label.is_some()).map(|e| e.latency_ms).collect();
    let latency = match latencies.len() {
        0 => String::new(),
        _ => format!(", median latency {:.0} ms", mudra::util::stats::median(&mut latencies)),
    };
    eprintln!(
        "{how}. {} frames in {wall:.1} s ({:.1} frames/s), {} dropped; {} gestures: {} recognised, \
         {unknown} unknown{latency}; {} movements too short to be a gesture",
        stats.frames,
        stats.frames as f64 / wall.max(1e-9),
        live.dropped(),
        events.len(),
        events.len() - unknown,
        stats.too_short,
    );
    if let (Some(c), Some(dir)) = (copy, &a.mimic) {
        finish_copy(c, copied, dir, a.gif, &copy_opts)?;
    }
    if let Some(m) = mimic {
        let r = m.finish();
        for e in &r.errors {
            eprintln!("HOAP-2 imitation failed: {e}");
        }
        if r.skipped > 0 {
            eprintln!(
                "HOAP-2: {} imitations skipped (gestures came faster than they were written)",
                r.skipped
            );
        }
        if let Some(d) = r.robot {
            let lost = if d.lost { "; Webots went away before the end" } else { "" };
            eprintln!(
                "Webots HOAP-2: {} motions played, {} skipped (gestures came faster than it moves), \
                 {} control steps{lost}",
                d.played, d.skipped, d.steps
            );
        }
    }
    Ok(match end {
        End::Ended | End::Interrupted => ExitCode::SUCCESS,
        End::Failed(_) => ExitCode::from(INPUT_FAILED),
    })
}

/// Writes the session's copy (DIR/copy.csv, and its playback with `gif`) and says how it went.
fn finish_copy(
    c: LiveCopy,
    mut poses: Vec<mudra::live::copy::CopiedPose>,
    dir: &std::path::Path,
    gif: bool,
    opts: &mudra::robot::copy::CopyOptions,
) -> anyhow::Result<()> {
    let mut r = c.finish();
    poses.append(&mut r.poses);
    r.poses = poses;
    if let Some(e) = &r.error {
        eprintln!("HOAP-2 copy stopped: {e}");
    }
    let mut delays: Vec<f64> = r.poses.iter().map(|p| p.delay_ms).collect();
    let seen = r.poses.iter().filter(|p| p.seen).count();
    let Some(rt) = session_motion("copy", &r.poses, opts)? else {
        eprintln!("HOAP-2 copy: no frame was copied");
        return Ok(());
    };
    let imitate = mudra::robot::ImitateOptions::default();
    let im = mudra::robot::imitate::imitate_copied("copy", rt, &imitate)?;
    let csv = dir.join("copy.csv");
    im.file.write(&csv)?;
    if gif {
        mudra::robot::playback::write_gif(&dir.join("copy.gif"), &im.trajectory, "copy", &imitate.playback)?;
    }
    let p95 = mudra::util::stats::quantile(&delays, 0.95);
    eprintln!(
        "HOAP-2 copy: {} frames copied (a body in {seen}), {} dropped while the copy was busy; \
         from a frame to the robot's pose median {:.0} ms, 95th percentile {p95:.0} ms; wrote {}",
        r.poses.len(),
        r.dropped,
        mudra::util::stats::median(&mut delays),
        csv.display()
    );
    Ok(())
}

/// Prints each event (and queues its imitation) as one line, flushed.
fn report(
    found: &[SpottedEvent],
    json: bool,
    mimic: &mut Option<MimicWorker>,
    all: &mut Vec<SpottedEvent>,
) -> anyhow::Result<()> {
    for e in found {
        let files = match (&e.label, mimic.as_mut()) {
            (Some(l), Some(m)) => m.imitate(l, e.path.as_ref()),
            _ => None,
        };
        let line = if json { json_line(e, files.as_ref())? } else { text_line(e, files.as_ref()) };
        let _lock = TERMINAL.lock().unwrap_or_else(|p| p.into_inner());
        super::live_status::clear_line();
        let mut out = std::io::stdout().lock();
        writeln!(out, "{line}")?;
        out.flush()?;
        all.push(e.clone());
    }
    Ok(())
}

fn json_line(e: &SpottedEvent, files: Option<&MimicFiles>) -> anyhow::Result<String> {
    let mut v = serde_json::to_value(e)?;
    v["mimic"] = serde_json::to_value(files)?;
    Ok(serde_json::to_string(&v)?)
}

fn text_line(e: &SpottedEvent, files: Option<&MimicFiles>) -> String {
    let what = match (&e.label, &e.reason) {
        (Some(l), _) => match e.scores.first() {
            Some((_, s)) => format!("{l:<16} score {s:.4}"),
            None => l.clone(),
        },
        (None, Some(why)) => why.clone(),
        (None, None) => "unknown gesture".into(),
    };
    let robot = files.map_or(String::new(), |f| {
        let to = match (&f.csv, f.robot) {
            (Some(csv), true) => format!("{} and Webots", csv.display()),
            (Some(csv), false) => csv.display().to_string(),
            (None, _) => "Webots".into(),
        };
        format!("  -> {to}{}", if f.traced { " (traces the seen fingertip path)" } else { "" })
    });
    format!("{:8.2} - {:8.2} s  {what}  (latency {:.0} ms){robot}", e.start, e.end, e.latency_ms)
}

/// The running Webots HOAP-2, or why there is none.
#[cfg(feature = "webots")]
fn webots_driver() -> anyhow::Result<mudra::robot::driver::Driver> {
    Ok(mudra::robot::live::drive_webots()?)
}

#[cfg(not(feature = "webots"))]
fn webots_driver() -> anyhow::Result<mudra::robot::driver::Driver> {
    anyhow::bail!(
        "this mudra was built without the `webots` feature, so it cannot drive Webots; build it with \
         `cargo install --path . --features webots` (needs libclang-dev, make and rsync), or use \
         --mimic DIR to write the motion files that Webots' HOAP-2 controller plays"
    )
}

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    // Only an atomic store: the one thing a signal handler may safely do here.
    INTERRUPTED.store(true, Ordering::Relaxed);
}

fn install_interrupt_handler() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to a static atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_interrupt as *const () as libc::sighandler_t);
    }
}
