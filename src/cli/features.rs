//! `mudra features INPUT`: the per-frame feature matrix, as CSV or NPY.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use mudra::dataset::{SampleData, is_series_file};

use super::options::FeatureArgs;

/// Output formats.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Format {
    /// Comma-separated, a header line, one row per frame.
    Csv,
    /// NumPy .npy, float64, shape (frames, bins): `numpy.load(FILE)`.
    Npy,
}

#[derive(Args, Debug)]
pub struct FeaturesArgs {
    /// A video file, a folder of numbered images, a URL or camera (e.g. `v4l2:/dev/video0`), or a
    /// series text file (.txt/.csv, one vector a line).
    pub input: String,
    #[command(flatten)]
    pub pipeline: FeatureArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Write to this file (atomically) instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

pub fn run(a: &FeaturesArgs) -> anyhow::Result<ExitCode> {
    let video = !is_series_file(std::path::Path::new(&a.input));
    let dim = if video { None } else { Some(mudra::dataset::timeseries::read_text_series(&a.input)?.dim()) };
    let pipes = a.pipeline.pipelines(video, dim)?;
    // Without --features, the first default stage (orientation for video).
    if pipes.len() != 1 && a.pipeline.features.is_some() {
        bail!("`mudra features` prints one feature stage at a time: give one name to --features");
    }
    for p in &pipes {
        p.validate()?;
    }
    let pipe = pipes.first().ok_or_else(|| anyhow::anyhow!("no feature stage given"))?;
    let file = std::path::Path::new(&a.input);
    // A video file read by a tracked feature goes the dataset's way, where MUDRA_TRACK_CACHE
    // keeps its track between runs (dumping many clips' features tracks each once).
    let e = if video && file.is_file() && pipe.tracker().is_some() {
        pipe.extract(&SampleData::Video(file.to_path_buf()))?
    } else {
        pipe.extract_input(&a.input)?
    };
    let seq = e.sequence;
    let bytes = match a.format {
        Format::Csv => {
            let mut s = String::from("frame");
            for j in 0..seq.dim() {
                s.push_str(&format!(",{}{j}", if video { "bin" } else { "c" }));
            }
            s.push('\n');
            for (i, r) in seq.rows().enumerate() {
                s.push_str(&i.to_string());
                for v in r {
                    s.push_str(&format!(",{v}"));
                }
                s.push('\n');
            }
            s.into_bytes()
        }
        Format::Npy => npy_f64(seq.len(), seq.dim(), seq.as_slice()),
    };
    match &a.output {
        Some(p) => mudra::util::atomic_write(p, &bytes)?,
        None => {
            if matches!(a.format, Format::Npy) && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
                bail!("NPY is binary: give -o FILE.npy or redirect standard output");
            }
            std::io::stdout().write_all(&bytes).context("writing standard output")?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A version-1.0 .npy file of little-endian float64, C order.
fn npy_f64(rows: usize, cols: usize, data: &[f64]) -> Vec<u8> {
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + length (2) + header + '\n' must be a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}
