//! The one error type of the library: every failure says what went wrong and, where a file is
//! involved, which file, so that the command line can print it and exit non-zero.

use std::path::PathBuf;

/// Everything that can go wrong in mudra. Messages are written for the person at the terminal:
/// they name the file or the setting and say what to do.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range (zero bins, zero cutoff, negative size, ...).
    #[error("invalid configuration: {0}")]
    Config(String),

    /// An input (video, image folder, series file, dataset folder) could not be read or is malformed.
    #[error("{}: {message}", path.display())]
    Input { path: PathBuf, message: String },

    /// The external `ffmpeg` / `ffprobe` program failed on an input.
    #[error("{0}")]
    Ffmpeg(String),

    /// A program mudra runs (`ffmpeg`, `ffprobe`) is not installed or cannot be started: nothing
    /// that needs it can work, whatever the input.
    #[error("{0}")]
    MissingProgram(String),

    /// A model file is corrupt, from another format version, or does not fit the data.
    #[error("{}: {message}", path.display())]
    Model { path: PathBuf, message: String },

    /// The data cannot be used for what was asked (a class with too few samples, mismatched
    /// feature sizes, an empty split, ...).
    #[error("{0}")]
    Data(String),

    /// An operating-system I/O error on a named file. The cause is in the message, not a
    /// `source()` as well, so that a report of the error chain does not say it twice.
    #[error("{}: {cause}", path.display())]
    Io { path: PathBuf, cause: std::io::Error },
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An input error for `path` with a message.
    pub fn input(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Input { path: path.into(), message: message.into() }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), cause: source }
    }

    /// A configuration error.
    pub fn config(message: impl Into<String>) -> Self {
        Error::Config(message.into())
    }

    /// A data error.
    pub fn data(message: impl Into<String>) -> Self {
        Error::Data(message.into())
    }
}
