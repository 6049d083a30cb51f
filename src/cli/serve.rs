//! `mudra serve`: the browser interface (Live, Files, Teach) on a local web server.

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use mudra::serve::{Limits, ServeConfig};
use mudra::track::TrackerConfig;

use super::options::TrackerKind;

#[derive(Args, Debug)]
pub struct ServeArgs {
    /// A model written by `mudra train` (repeat for several); without one, the demo's models are
    /// trained on its synthetic signs at start.
    #[arg(long = "model", value_name = "MODEL.json")]
    pub models: Vec<PathBuf>,
    /// Address to listen on. Anything but loopback lets other machines use the camera page and
    /// the models folder: a warning is printed.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Port (0 picks a free one).
    #[arg(long, default_value_t = 8321)]
    pub port: u16,
    /// Folder where taught models are saved; models already there are offered too.
    #[arg(long, default_value = "mudra-models", value_name = "DIR")]
    pub models_dir: PathBuf,
    /// Largest upload, in megabytes.
    #[arg(long, default_value_t = 64)]
    pub max_upload_mb: usize,
    /// The tracker that follows the Teach page's pointing takes, kept by the model taught there.
    /// Default: the hybrid where the hand models are installed (scripts/fetch-models.sh), else
    /// the classical one.
    #[arg(long, value_enum)]
    pub tracker: Option<TrackerKind>,
}

pub fn run(a: &ServeArgs) -> anyhow::Result<ExitCode> {
    if !a.host.is_loopback() {
        eprintln!(
            "warning: listening on {} and not on loopback: anyone who can reach this machine can use \
             the pages and save models into {}",
            a.host,
            a.models_dir.display()
        );
    }
    let limits = Limits { max_upload: a.max_upload_mb.max(1) << 20, ..Limits::default() };
    let cfg = ServeConfig {
        host: a.host,
        port: a.port,
        models: a.models.clone(),
        models_dir: a.models_dir.clone(),
        limits,
        pointing_tracker: TrackerConfig {
            method: a.tracker.unwrap_or_else(TrackerKind::default_here).method(),
            ..TrackerConfig::default()
        },
    };
    mudra::serve::run(cfg, &|m| eprintln!("{m}"), &|url| {
        println!("mudra serve: open {url} (Ctrl-C stops)");
        use std::io::Write;
        let _ = std::io::stdout().flush();
    })?;
    Ok(ExitCode::SUCCESS)
}
