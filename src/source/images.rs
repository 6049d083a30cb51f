//! A folder of numbered image files as a frame source.
//!
//! The files (png, jpg/jpeg, bmp, pgm/ppm/pnm, by extension, case-insensitive) are taken in
//! natural order, so that `frame2.png` comes before `frame10.png`; other files are ignored. Each
//! is decoded with the `image` crate only when it is read (a skipped frame is never decoded) and
//! resized in Rust with the area filter of [`super::resize`] to the requested size, or to the
//! first image's size. An image that does not decode is an error naming that file.

use std::path::{Path, PathBuf};

use super::{FrameSource, Input, Resizer, SourceOptions, VideoInfo, check_size, fit, rgb_to_gray};
use crate::frame::{GrayFrame, PixelFormat, RgbFrame};
use crate::{Error, Result};

const EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "bmp", "pgm", "ppm", "pnm"];

/// The image files of `dir`, in natural order. Errors if the folder cannot be read or holds none.
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let is_image = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.iter().any(|x| x.eq_ignore_ascii_case(e)));
        if is_image && path.is_file() {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(Error::input(
            dir,
            "holds no image files (png, jpg, bmp, pgm, ppm): put the numbered frames of one sample in it",
        ));
    }
    files.sort_by(|a, b| {
        natural_cmp(
            &a.file_name().unwrap_or_default().to_string_lossy(),
            &b.file_name().unwrap_or_default().to_string_lossy(),
        )
    });
    Ok(files)
}

/// Natural order of file names (`2` before `10`): the crate's one implementation.
pub use crate::util::natural_cmp;

/// Frames from a folder of numbered images.
pub struct ImageFolder {
    files: Vec<PathBuf>,
    next: usize,
    info: VideoInfo,
    resizer: Option<Resizer>,
    // Decoded image at its own size, and in the requested format, reused across frames.
    native: Vec<u8>,
}

impl ImageFolder {
    /// Lists the folder and reads the first image's header (for the size, when `opts.size` is
    /// `None`). Nothing is decoded yet.
    pub fn open(dir: &Path, opts: &SourceOptions) -> Result<ImageFolder> {
        let files = list_images(dir)?;
        let size = match opts.size {
            Some(s) => s,
            None => dimensions(&files[0])?,
        };
        check_size(&Input::Images(dir.to_path_buf()), size)?;
        let count = files.len();
        Ok(ImageFolder {
            files,
            next: 0,
            info: VideoInfo { width: size.0, height: size.1, fps: None, frame_count: Some(count) },
            resizer: None,
            native: Vec::new(),
        })
    }

    /// Size of the first image and the number of images, without decoding.
    pub fn probe(dir: &Path) -> Result<VideoInfo> {
        let files = list_images(dir)?;
        let (width, height) = dimensions(&files[0])?;
        Ok(VideoInfo { width, height, fps: None, frame_count: Some(files.len()) })
    }

    /// The files, in the order they are delivered.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Decodes the next image into `out` at the output size, in `format`. `Ok(false)` past the end.
    fn decode_next(&mut self, format: PixelFormat, out: &mut [u8]) -> Result<bool> {
        let Some(path) = self.files.get(self.next) else {
            return Ok(false);
        };
        self.next += 1;
        let img = image::ImageReader::open(path)
            .map_err(|e| Error::io(path, e))?
            .with_guessed_format()
            .map_err(|e| Error::io(path, e))?
            .decode()
            .map_err(|e| {
                Error::input(path, format!("cannot decode this image ({e}): replace or remove the file"))
            })?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w == 0 || h == 0 {
            return Err(Error::input(path, "image has no pixels: replace or remove the file"));
        }
        let channels = format.channels();
        self.native.clear();
        match format {
            PixelFormat::Rgb => self.native.extend_from_slice(img.to_rgb8().as_raw()),
            PixelFormat::Gray if !img.color().has_color() => {
                self.native.extend_from_slice(img.to_luma8().as_raw())
            }
            PixelFormat::Gray => {
                // BT.601 like ffmpeg's `gray`, not the `image` crate's BT.709 luma.
                let rgb = img.to_rgb8();
                self.native.resize(w * h, 0);
                rgb_to_gray(rgb.as_raw(), &mut self.native);
            }
        }
        let dst = (self.info.width, self.info.height);
        if (w, h) == dst {
            out.copy_from_slice(&self.native);
            return Ok(true);
        }
        let fits = self.resizer.as_ref().is_some_and(|r| r.src() == (w, h) && r.channels() == channels);
        if !fits {
            self.resizer = Some(Resizer::new((w, h), dst, channels));
        }
        if let Some(r) = self.resizer.as_mut() {
            r.resize(&self.native, out);
        }
        Ok(true)
    }
}

/// `(width, height)` from an image file's header.
fn dimensions(path: &Path) -> Result<(usize, usize)> {
    let (w, h) = image::ImageReader::open(path)
        .map_err(|e| Error::io(path, e))?
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?
        .into_dimensions()
        .map_err(|e| {
            Error::input(path, format!("cannot read this image's header ({e}): replace or remove the file"))
        })?;
    if w == 0 || h == 0 {
        return Err(Error::input(path, "image has no pixels: replace or remove the file"));
    }
    Ok((w as usize, h as usize))
}

impl FrameSource for ImageFolder {
    fn info(&self) -> VideoInfo {
        self.info
    }

    fn read_gray(&mut self, frame: &mut GrayFrame) -> Result<bool> {
        fit(frame, self.info.width, self.info.height);
        self.decode_next(PixelFormat::Gray, &mut frame.data)
    }

    fn read_rgb(&mut self, frame: &mut RgbFrame) -> Result<bool> {
        fit(frame, self.info.width, self.info.height);
        self.decode_next(PixelFormat::Rgb, &mut frame.data)
    }

    fn skip(&mut self) -> Result<bool> {
        if self.next < self.files.len() {
            self.next += 1;
            Ok(true)
        } else {
            Ok(false)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cmp::Ordering;

    #[test]
    fn natural_order() {
        let mut v = vec!["f10.png", "f2.png", "f1.png", "f02.png", "g.png", "f.png", "f1a.png", "f100.png"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            vec!["f.png", "f1.png", "f1a.png", "f2.png", "f02.png", "f10.png", "f100.png", "g.png"]
        );
        assert_eq!(natural_cmp("x99999999999999999999999", "x100000000000000000000000"), Ordering::Less);
    }
}
