//! `mudra motion check FILE` and `mudra motion play FILE`: Webots HOAP-2 motion files.

use mudra::robot::playback::{PlaybackOptions, write_contact_sheet, write_gif};
use mudra::robot::webots::{MotionFile, check_file};
use std::path::PathBuf;

/// Arguments of `mudra motion`.
#[derive(clap::Args, Debug, Clone)]
pub struct MotionArgs {
    /// What to do with the file.
    #[command(subcommand)]
    pub command: MotionCommand,
}

/// `mudra motion` sub-commands.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum MotionCommand {
    /// Decode a motion file and report every position and velocity violation; fails if any.
    Check {
        /// The motion file (27 fields a row, 1 ms rows).
        file: PathBuf,
        /// Print the report as JSON (every violation, and the runs they form).
        #[arg(long)]
        json: bool,
        /// In the text report, list every violating row instead of runs of rows.
        #[arg(long)]
        all: bool,
    },
    /// Play a motion file on the kinematic model and render it.
    Play {
        /// The motion file.
        file: PathBuf,
        /// Write the animation here.
        #[arg(long, value_name = "FILE")]
        gif: Option<PathBuf>,
        /// Write a contact sheet here.
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
        /// Title drawn on the frames (default: the file name).
        #[arg(long)]
        title: Option<String>,
    },
}

/// Runs `mudra motion`. A check that finds violations prints them and returns an error, so the
/// process exits non-zero.
pub fn run(args: &MotionArgs) -> anyhow::Result<()> {
    match &args.command {
        MotionCommand::Check { file, json, all } => {
            let c = check_file(file)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&c)?);
            } else {
                println!(
                    "{}: {} rows, sampling {}, {:.3} s, peak {:.2} rad/s ({})",
                    file.display(),
                    c.rows,
                    c.sampling,
                    c.duration_s,
                    c.peak_velocity.0,
                    c.peak_velocity.1
                );
                if *all {
                    for v in &c.violations {
                        println!("  {v}");
                    }
                } else {
                    for r in &c.runs {
                        let unit = if r.kind == mudra::robot::motion::ViolationKind::Velocity {
                            "rad/s"
                        } else {
                            "rad"
                        };
                        println!(
                            "  {} {:?} rows {}..={} (lines {}..={}): worst {:.4} {unit}, limit {:.4} {unit}",
                            r.joint_name,
                            r.kind,
                            r.rows.0,
                            r.rows.1,
                            r.rows.0 + 1,
                            r.rows.1 + 1,
                            r.worst,
                            r.limit
                        );
                    }
                }
            }
            if !c.ok() {
                anyhow::bail!(
                    "{}: {} limit violations in {} runs",
                    file.display(),
                    c.violations.len(),
                    c.runs.len()
                );
            }
            if !*json {
                println!("  within the HOAP-2 limits");
            }
            Ok(())
        }
        MotionCommand::Play { file, gif, png, title } => {
            let traj = MotionFile::read(file)?.to_trajectory();
            let name = title.clone().unwrap_or_else(|| {
                file.file_stem().map_or_else(|| "motion".into(), |s| s.to_string_lossy().into_owned())
            });
            let opts = PlaybackOptions::default();
            if let Some(p) = gif {
                let g = write_gif(p, &traj, &name, &opts)?;
                println!("wrote {} ({} frames, {} bytes)", p.display(), g.frames, g.bytes);
            }
            if let Some(p) = png {
                write_contact_sheet(p, &traj, &name, &opts)?;
                println!("wrote {}", p.display());
            }
            if gif.is_none() && png.is_none() {
                anyhow::bail!("nothing to do: give --gif and/or --png");
            }
            Ok(())
        }
    }
}
