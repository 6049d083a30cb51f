//! `mudra mimic --copy VIDEO`: the HOAP-2 copies the arms of the person in a video (the holistic
//! tracker's 3-D landmarks retargeted frame by frame); writes the Webots motion file and the
//! person beside the robot as a GIF, and says how closely the robot followed. `--rendered`
//! copies synthetic performers whose arm angles the renderer knows, and compares with those.

use anyhow::Context;
use mudra::evaluate::copy::{RenderedCopy, copy_rendered, summarise};
use mudra::lexicon::Lexicon;
use mudra::robot::copy::video::{SETTLE_S, copy_video};
use mudra::robot::copy::{CopyOptions, DEFAULT_FILTER, Fidelity, Mapping, OneEuroParams, Spread};
use mudra::robot::imitate::ImitateOptions;
use mudra::robot::playback::{BesideVideo, write_beside_gif};
use mudra::robot::retarget::Stance;
use mudra::source::Input;
use mudra::track::{TrackMethod, TrackerConfig};

use mudra::robot::playback::PlaybackOptions;
use std::path::PathBuf;

/// The copy options of `mudra mimic`.
#[derive(clap::Args, Debug, Clone)]
pub struct CopyArgs {
    /// Copy the arms of the person in the video given (instead of playing a lexicon gesture):
    /// the holistic tracker's 3-D shoulders, elbows and wrists turned into the robot's shoulder
    /// and elbow angles each frame, filtered, inside the joint and speed limits. Needs the body
    /// models (scripts/fetch-models.sh).
    #[arg(long)]
    pub copy: bool,
    /// With --copy: synthetic performers perform the lexicon gestures given, and the robot's arms
    /// are compared with the angles the renderer drew (median and 95th percentile, degrees).
    #[arg(long, requires = "copy")]
    pub rendered: bool,
    /// With --rendered: the performers (indices, comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,4")]
    pub performers: Vec<usize>,
    /// With --rendered: the seed of the performers and their variation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Move the robot's right arm with the person's right arm (default: a mirror, the person's
    /// right arm moving the robot's left one, as someone facing the robot expects).
    #[arg(long)]
    pub anatomical: bool,
    /// The One Euro filter on the arms' directions: MIN_CUTOFF_HZ,BETA, or `off`
    /// (default: the measured choice, 1.5,2).
    #[arg(long, value_name = "MIN_CUTOFF_HZ,BETA")]
    pub filter: Option<String>,
    /// Run the pose model on every N-th frame, interpolating between (1..=4; default 1: a
    /// copy follows every frame).
    #[arg(long, default_value_t = 1)]
    pub pose_stride: usize,
}

impl CopyArgs {
    fn options(&self, stance: Stance) -> anyhow::Result<CopyOptions> {
        let filter = match self.filter.as_deref() {
            None => DEFAULT_FILTER,
            Some("off") => OneEuroParams::OFF,
            Some(s) => {
                let v: Vec<f64> =
                    s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().with_context(
                        || format!("--filter {s:?}: give MIN_CUTOFF_HZ,BETA such as 1.5,0.5, or off"),
                    )?;
                anyhow::ensure!(v.len() == 2, "--filter {s:?}: give two numbers, MIN_CUTOFF_HZ,BETA, or off");
                OneEuroParams { min_cutoff_hz: v[0], beta: v[1], ..DEFAULT_FILTER }
            }
        };
        Ok(CopyOptions {
            mapping: if self.anatomical { Mapping::Anatomical } else { Mapping::Mirror },
            filter,
            stance,
            ..CopyOptions::default()
        })
    }

    fn tracker(&self) -> anyhow::Result<TrackerConfig> {
        let cfg = TrackerConfig {
            method: TrackMethod::Holistic,
            holistic_pose_stride: self.pose_stride,
            ..TrackerConfig::default()
        };
        cfg.validate()?;
        Ok(cfg)
    }
}

fn describe(opts: &CopyOptions) -> String {
    let mapping = match opts.mapping {
        Mapping::Mirror => "as a mirror (the person's right arm moves the robot's left)",
        Mapping::Anatomical => "side for side (the person's right arm moves the robot's right)",
    };
    let filter = if opts.filter.min_cutoff_hz.is_finite() {
        format!(
            "One Euro filter {} Hz, beta {} (at most {:.0} ms of delay on a still arm)",
            opts.filter.min_cutoff_hz,
            opts.filter.beta,
            1000.0 * opts.filter.rest_lag_s()
        )
    } else {
        "no filter".to_string()
    };
    format!("copying {mapping}, {filter}")
}

fn spread(s: &Spread) -> String {
    format!("median {:.1}, 95th percentile {:.1} deg", s.median, s.p95)
}

/// What `mudra mimic` hands the copy: what to copy and where its results go.
pub struct CopyJob {
    /// The video, or with --rendered the gestures.
    pub target: String,
    /// The motion file to write.
    pub csv: Option<PathBuf>,
    /// The GIF to write.
    pub gif: Option<PathBuf>,
    /// Its size and the controller step.
    pub playback: PlaybackOptions,
    /// Leg pose.
    pub stance: Stance,
    /// Print JSON.
    pub json: bool,
}

/// Runs `mudra mimic --copy`.
pub fn run(c: &CopyArgs, args: &CopyJob, lexicon: &Lexicon) -> anyhow::Result<()> {
    let opts = c.options(args.stance)?;
    let tracker = c.tracker()?;
    if c.rendered {
        return run_rendered(c, args, lexicon, &opts, &tracker);
    }
    let mut imitate = ImitateOptions::default();
    imitate.retarget.stance = opts.stance;
    imitate.playback = args.playback;
    let input = Input::parse(&args.target);
    let v = copy_video(&input, &tracker, &opts, &imitate)?;
    if let Some(p) = &args.csv {
        v.imitation.file.write(p)?;
    }
    let gif = match &args.gif {
        Some(p) => {
            let video = BesideVideo {
                frames: &v.clip.frames,
                fps: v.clip.track.fps,
                start_s: mudra::robot::copy::COPY_HOLD_S,
            };
            Some(write_beside_gif(p, video, &v.imitation.trajectory, &v.name, &imitate.playback)?)
        }
        None => None,
    };
    let (peak, joint) = v.imitation.trajectory.peak_velocity();
    let f = &v.fidelity;
    if args.json {
        let out = serde_json::json!({
            "video": args.target,
            "frames": v.seen.len(),
            "frames_with_body": v.frames_with_body(),
            "fps": v.clip.track.fps,
            "options": opts,
            "rows": v.imitation.file.rows.len(),
            "duration_s": v.imitation.trajectory.duration_s(),
            "peak_velocity_rad_s": peak,
            "peak_velocity_joint": mudra::robot::JOINTS[joint].name,
            "settle_s": SETTLE_S,
            "fidelity": f,
            "track_ms": v.clip.track_ms,
            "csv": args.csv,
            "gif": args.gif,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("{}", describe(&opts));
    println!(
        "{}: {} frames at {:.1} fps, a body in {}, tracked in {:.0} ms; motion of {} rows ({:.2} s), peak {:.2} rad/s ({}), limit 5 rad/s",
        v.name,
        v.seen.len(),
        v.clip.track.fps,
        v.frames_with_body(),
        v.clip.track_ms,
        v.imitation.file.rows.len(),
        v.imitation.trajectory.duration_s(),
        peak,
        mudra::robot::JOINTS[joint].name
    );
    print_fidelity("the robot against what was seen", f);
    println!(
        "    the robot's arms turned {:.2} times as far as the person's (below 1: jitter smoothed away)",
        f.path_ratio
    );
    if let Some(p) = &args.csv {
        println!("  wrote {}", p.display());
    }
    if let (Some(p), Some(g)) = (&args.gif, &gif) {
        println!(
            "  wrote {} ({} frames, {}x{}, the person beside the robot)",
            p.display(),
            g.frames,
            g.width,
            g.height
        );
    }
    if args.csv.is_none() && args.gif.is_none() {
        println!("  (nothing written: give --csv and/or --gif)");
    }
    Ok(())
}

fn print_fidelity(what: &str, f: &Fidelity) {
    println!("  {what} (after the first {SETTLE_S} s):");
    println!("    upper-arm direction: {}", spread(&f.upper_deg));
    println!("    elbow flexion:       {}", spread(&f.flexion_deg));
    println!(
        "    a joint limit stopped {:.0}% of arm-frames (pitch {}, roll {}, yaw {}, elbow {}); elsewhere upper arm {}, elbow {}",
        100.0 * f.clipped_share,
        f.clipped_joints[0],
        f.clipped_joints[1],
        f.clipped_joints[2],
        f.clipped_joints[3],
        spread(&f.upper_free_deg),
        spread(&f.flexion_free_deg)
    );
}

fn run_rendered(
    c: &CopyArgs,
    args: &CopyJob,
    lexicon: &Lexicon,
    opts: &CopyOptions,
    tracker: &TrackerConfig,
) -> anyhow::Result<()> {
    let gestures: Vec<&mudra::lexicon::Gesture> = if args.target == "all" {
        lexicon.gestures.iter().collect()
    } else {
        args.target
            .split(',')
            .map(|g| lexicon.get(g.trim()).with_context(|| format!("gesture {g:?} is not in the lexicon")))
            .collect::<anyhow::Result<_>>()?
    };
    let bar = super::progress::bar(gestures.len() * c.performers.len(), "clips copied", args.json);
    let mut runs: Vec<RenderedCopy> = Vec::new();
    for g in &gestures {
        for &p in &c.performers {
            match copy_rendered(g, p, c.seed, tracker, opts) {
                Ok(r) => runs.push(r),
                Err(e) => bar.println(format!("warning: {} by performer {p} left out: {e}", g.name)),
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    anyhow::ensure!(!runs.is_empty(), "no clip could be copied");
    let s = summarise(&runs);
    if args.json {
        let out = serde_json::json!({ "options": opts, "pose_stride": tracker.holistic_pose_stride, "summary": s, "clips": runs });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("{}", describe(opts));
    println!(
        "{} clips ({} gestures x performers {:?}, seed {}), rendered at 640x480, 30 fps; the robot against the rendered arms (after the first {SETTLE_S} s):",
        s.clips,
        gestures.len(),
        c.performers,
        c.seed
    );
    println!("  upper-arm direction: {}", spread(&s.robot_upper_deg));
    println!("  elbow flexion:       {}", spread(&s.robot_flexion_deg));
    println!(
        "  a joint limit stopped {:.0}% of arm-frames (pitch {}, roll {}, yaw {}, elbow {}): there the upper arm {}; elsewhere {}, elbow {}",
        100.0 * s.clipped_share,
        s.clipped_joints[0],
        s.clipped_joints[1],
        s.clipped_joints[2],
        s.clipped_joints[3],
        spread(&s.robot_upper_clipped_deg),
        spread(&s.robot_upper_free_deg),
        spread(&s.robot_flexion_free_deg)
    );
    println!(
        "  the tracker's own 3-D arms against the rendered ones: upper arm {}, elbow {}",
        spread(&s.tracker_upper_deg),
        spread(&s.tracker_flexion_deg)
    );
    println!(
        "  how far the arms turned against the rendered ones: the robot {:.2}, the tracker's arms alone {:.2} (above 1: jitter)",
        s.path_ratio, s.tracker_path_ratio
    );
    println!("  delay of the copy (the shift of the truth that fits best): {:.0} ms", s.delay_ms);
    Ok(())
}
