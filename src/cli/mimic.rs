//! `mudra mimic GESTURE`: the HOAP-2 imitates a lexicon gesture; writes the Webots motion file,
//! the playback GIF and a contact sheet. `mudra mimic --copy VIDEO` copies a person's arms
//! instead ([`super::copy`]).

use mudra::lexicon::Lexicon;
use mudra::robot::imitate::{ImitateOptions, imitate, write_sheet};
use mudra::robot::playback::write_gif;
use mudra::robot::retarget::Stance;
use std::path::PathBuf;

/// Leg pose while the arms gesture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StanceArg {
    /// The crouch of Webots' walk.csv (hip -20, knee +40, ankle -22 deg).
    Walk,
    /// Straight legs.
    Straight,
}

/// Arguments of `mudra mimic`.
#[derive(clap::Args, Debug, Clone)]
pub struct MimicArgs {
    /// Gesture name from the lexicon (case-insensitive), e.g. ABOVE; with --copy, the video
    /// whose person the robot copies; with --copy --rendered, lexicon gestures (comma-separated,
    /// or `all`) that synthetic performers perform.
    pub gesture: String,
    #[command(flatten)]
    pub copy: super::copy::CopyArgs,
    /// Write the Webots HOAP-2 motion file (27 fields, 1 ms rows) here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the playback animation (front and side views; with --copy, the person beside them) here.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Write a contact sheet (a grid of frames over time) here.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Clamp rows that break a position or velocity limit instead of failing.
    #[arg(long)]
    pub clamp: bool,
    /// Leg pose.
    #[arg(long, value_enum, default_value = "walk")]
    pub stance: StanceArg,
    /// Animation frame width in pixels.
    #[arg(long, default_value_t = 480)]
    pub width: u32,
    /// Animation frame height in pixels.
    #[arg(long, default_value_t = 270)]
    pub height: u32,
    /// Controller step in milliseconds (50 as hoap2.c; 64 in its "sumo" mode).
    #[arg(long, default_value_t = 50)]
    pub control_step_ms: u32,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `mudra mimic`.
pub fn run(args: &MimicArgs, lexicon: &Lexicon) -> anyhow::Result<()> {
    let stance = match args.stance {
        StanceArg::Walk => Stance::Walk,
        StanceArg::Straight => Stance::Straight,
    };
    let playback = mudra::robot::playback::PlaybackOptions {
        width: args.width,
        height: args.height,
        control_step_s: args.control_step_ms as f64 / 1000.0,
        ..Default::default()
    };
    if args.copy.copy {
        let job = super::copy::CopyJob {
            target: args.gesture.clone(),
            csv: args.csv.clone(),
            gif: args.gif.clone(),
            playback,
            stance,
            json: args.json,
        };
        return super::copy::run(&args.copy, &job, lexicon);
    }
    let Some(gesture) = lexicon.get(&args.gesture) else {
        let names: Vec<&str> = lexicon.gestures.iter().map(|g| g.name.as_str()).collect();
        anyhow::bail!(
            "gesture {:?} is not in the lexicon; known gestures: {}",
            args.gesture,
            names.join(", ")
        );
    };
    let mut opts = ImitateOptions { clamp: args.clamp, playback, ..ImitateOptions::default() };
    opts.retarget.stance = stance;
    let im = imitate(gesture, &opts)?;
    if let Some(p) = &args.csv {
        im.file.write(p)?;
    }
    let gif = match &args.gif {
        Some(p) => Some(write_gif(p, &im.trajectory, &im.name, &opts.playback)?),
        None => None,
    };
    if let Some(p) = &args.png {
        write_sheet(&im, p, &opts.playback)?;
    }
    let (peak, joint) = im.trajectory.peak_velocity();
    let joint = mudra::robot::JOINTS[joint].name;
    if args.json {
        let v = serde_json::json!({
            "gesture": im.name,
            "rows": im.file.rows.len(),
            "duration_s": im.trajectory.duration_s(),
            "peak_velocity_rad_s": peak,
            "peak_velocity_joint": joint,
            "slowed_segments": im.slowed_segments,
            "time_scale": im.time_scale,
            "clamped_keyframes": im.clamped_keyframes,
            "clamped_rows": im.clamped_rows,
            "csv": args.csv,
            "gif": args.gif,
            "gif_bytes": gif.as_ref().map(|g| g.bytes),
            "gif_frames": gif.as_ref().map(|g| g.frames),
            "png": args.png,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "{}: {} rows ({:.3} s), peak {:.2} rad/s ({joint}), limit 5 rad/s",
        im.name,
        im.file.rows.len(),
        im.trajectory.duration_s(),
        peak
    );
    if im.slowed_segments > 0 {
        println!(
            "  slowed {} segment(s) for the velocity limit (x{:.2} duration)",
            im.slowed_segments, im.time_scale
        );
    }
    for c in &im.clamped_keyframes {
        println!(
            "  clamped keyframe {} {}: {:.1} deg -> {:.1} deg (joint limit)",
            c.keyframe, c.joint_name, c.wanted_deg, c.used_deg
        );
    }
    if im.clamped_rows.positions + im.clamped_rows.velocities > 0 {
        println!(
            "  clamped {} position and {} velocity values in the rows",
            im.clamped_rows.positions, im.clamped_rows.velocities
        );
    }
    if let Some(p) = &args.csv {
        println!("  wrote {}", p.display());
    }
    if let (Some(p), Some(g)) = (&args.gif, &gif) {
        println!(
            "  wrote {} ({} frames, {}x{}, {} bytes)",
            p.display(),
            g.frames,
            g.width,
            g.height,
            g.bytes
        );
    }
    if let Some(p) = &args.png {
        println!("  wrote {}", p.display());
    }
    if args.csv.is_none() && args.gif.is_none() && args.png.is_none() {
        println!("  (nothing written: give --csv, --gif and/or --png)");
    }
    Ok(())
}
