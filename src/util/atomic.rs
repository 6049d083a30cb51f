//! The one atomic file write of the crate: model files, reports and their figures, Webots motion
//! files, GIFs and contact sheets, tracker overlays all go through [`atomic_write`].

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Writes `bytes` to `path` atomically and durably: a temporary file in the same folder, written
/// and fsynced, renamed over the target, then the folder fsynced so that the rename itself
/// survives a crash. A reader (or Webots) never sees half a file, and a failure leaves the old
/// file in place and no temporary file behind.
///
/// Errors name `path`, never the temporary file; a folder that does not exist is said so, with
/// what to do, rather than as the operating system's "No such file or directory".
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = folder_of(path);
    let name = path
        .file_name()
        .ok_or_else(|| Error::input(path, "is not a file name; give a path that ends in a file name"))?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        // Best effort: the error that stopped the write matters more than a leftover file.
        let _ = std::fs::remove_file(&tmp);
        return Err(missing_folder(path, &dir).unwrap_or_else(|| Error::io(path, e)));
    }
    sync_folder(&dir).map_err(|e| Error::io(&dir, e))
}

/// Checks, before long work, that [`atomic_write`] can put a file at `path`: its folder exists.
pub fn check_destination(path: &Path) -> Result<()> {
    missing_folder(path, &folder_of(path)).map_or(Ok(()), Err)
}

/// The folder `path` is written into (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The error to give when the write failed because `dir` is not an existing folder.
fn missing_folder(path: &Path, dir: &Path) -> Option<Error> {
    if dir.is_dir() {
        return None;
    }
    let d = dir.display();
    let message = if dir.exists() {
        format!("cannot write it: {d} is not a folder; choose a path inside an existing folder")
    } else {
        format!(
            "cannot write it: the folder {d} does not exist; create it first (mkdir -p {d}) or choose another one"
        )
    };
    Some(Error::input(path, message))
}

/// Fsyncs the folder, so that a rename into it is on disk (POSIX; elsewhere a rename is as durable
/// as the platform makes it).
fn sync_folder(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::fs::File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("x.json");
        atomic_write(&p, b"one").unwrap();
        atomic_write(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_is_named_once_with_what_to_do() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("missing-folder").join("m.json");
        let e = atomic_write(&p, b"x").unwrap_err().to_string();
        assert!(
            e.contains("the folder") && e.contains("missing-folder") && e.contains("does not exist"),
            "{e}"
        );
        assert!(e.contains("mkdir -p"), "{e}");
        assert!(!e.contains(".m.json.") && !e.contains("os error"), "{e}");
        // A file where the folder should be.
        std::fs::write(d.path().join("f"), b"").unwrap();
        let e = atomic_write(&d.path().join("f").join("m.json"), b"x").unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }
}
