//! The source stage: where frames come from.
//!
//! Two kinds of source, both streamed one frame at a time into a buffer the caller reuses, so that
//! memory stays flat whatever the length of the input:
//!
//! - [`ffmpeg::FfmpegSource`]: anything the external `ffmpeg` program reads (a video file, a URL,
//!   a camera, a filter graph). Decoding, scaling (area filter) and the pixel-format conversion
//!   all happen inside ffmpeg; raw frames arrive through a pipe.
//! - [`images::ImageFolder`]: a folder of numbered image files, in natural order, decoded with the
//!   `image` crate and resized in Rust by [`resize::Resizer`] (the same area filter).
//!
//! An [`Input`] says which one; [`open`] opens it and [`probe`] reads its size, rate and frame
//! count without decoding. [`decode_all`] reads every frame; [`read_sampled`] keeps only the
//! frames a sampling rule names, whatever the source's length, and [`decode_indices`] the frames
//! at given numbers (`sampled` explains the strategies). Grayscale conversion uses the BT.601 weights everywhere (what ffmpeg's
//! `gray` format uses), so a video and the same frames saved as images give the same pixels.

pub(crate) mod ffmpeg;
pub(crate) mod images;
pub(crate) mod resize;
pub(crate) mod sampled;

use std::fmt;
use std::path::{Path, PathBuf};

use crate::frame::{Frame, GrayFrame, PixelFormat, RgbFrame};
use crate::{Error, Result};

pub use ffmpeg::FfmpegSource;
pub use images::ImageFolder;
pub use resize::Resizer;
pub use sampled::{Sampled, decode_indices, read_sampled};

/// ffmpeg input formats (`-f`) that may prefix an input spec as `FORMAT:ARG`: the capture devices
/// and the filter-graph source. Other formats use the `-f FORMAT ARG` spelling.
const PREFIX_FORMATS: &[&str] = &[
    "lavfi",
    "v4l2",
    "video4linux2",
    "x11grab",
    "kmsgrab",
    "fbdev",
    "avfoundation",
    "dshow",
    "gdigrab",
    "decklink",
];

/// Where frames come from.
///
/// Build one with [`Input::parse`] from a command-line spec, or directly.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A local video file, decoded by ffmpeg. Finite and seekable: it can be read twice.
    File(PathBuf),
    /// A folder of numbered image files (png, jpg, bmp, pgm/ppm/pnm), read in natural order.
    Images(PathBuf),
    /// Anything else ffmpeg opens, read once as a stream: a URL, a camera device, a filter graph.
    /// `format` is ffmpeg's input format (`-f`), e.g. `v4l2` or `lavfi`; `None` lets ffmpeg guess.
    Stream {
        /// What follows `-i` on ffmpeg's command line.
        url: String,
        /// ffmpeg's `-f` input format, if it must be forced.
        format: Option<String>,
    },
}

impl Input {
    /// Reads an input spec, as given on the command line. The rules, first match wins:
    ///
    /// 1. `-f FORMAT ARG`: ARG read by ffmpeg with input format FORMAT (any format), e.g.
    ///    `-f v4l2 /dev/video0`.
    /// 2. `FORMAT:ARG` where FORMAT is a capture device or `lavfi` (`lavfi`, `v4l2`,
    ///    `video4linux2`, `x11grab`, `kmsgrab`, `fbdev`, `avfoundation`, `dshow`, `gdigrab`,
    ///    `decklink`), e.g. `lavfi:testsrc=duration=5:size=320x240:rate=30` or `v4l2:/dev/video0`.
    /// 3. Anything with `://` (`http://...`, `rtsp://...`): a stream, format guessed by ffmpeg.
    /// 4. `/dev/video*`: a V4L2 camera.
    /// 5. An existing directory: a folder of images.
    /// 6. Anything else: a video file path.
    pub fn parse(spec: &str) -> Input {
        if let Some(rest) = spec.strip_prefix("-f ") {
            let rest = rest.trim_start();
            if let Some((format, url)) = rest.split_once(char::is_whitespace) {
                return Input::Stream { url: url.trim_start().to_string(), format: Some(format.to_string()) };
            }
        }
        if let Some((format, url)) = spec.split_once(':')
            && PREFIX_FORMATS.contains(&format)
        {
            return Input::Stream { url: url.to_string(), format: Some(format.to_string()) };
        }
        if spec.contains("://") {
            return Input::Stream { url: spec.to_string(), format: None };
        }
        if spec.starts_with("/dev/video") {
            return Input::Stream { url: spec.to_string(), format: Some("v4l2".to_string()) };
        }
        let path = PathBuf::from(spec);
        if path.is_dir() { Input::Images(path) } else { Input::File(path) }
    }

    /// The input as a path, for error messages (a stream is its spec, `FORMAT:URL`).
    pub fn path(&self) -> PathBuf {
        match self {
            Input::File(p) | Input::Images(p) => p.clone(),
            Input::Stream { .. } => PathBuf::from(self.to_string()),
        }
    }
}

impl From<&str> for Input {
    fn from(spec: &str) -> Self {
        Input::parse(spec)
    }
}

impl From<&Path> for Input {
    /// A directory is an image folder, anything else a video file.
    fn from(path: &Path) -> Self {
        if path.is_dir() { Input::Images(path.to_path_buf()) } else { Input::File(path.to_path_buf()) }
    }
}

impl fmt::Display for Input {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Input::File(p) | Input::Images(p) => write!(f, "{}", p.display()),
            Input::Stream { url, format: Some(format) } => write!(f, "{format}:{url}"),
            Input::Stream { url, format: None } => write!(f, "{url}"),
        }
    }
}

/// How to open a source: the output size and pixel format, fixed for the whole stream.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SourceOptions {
    /// Output `(width, height)`; `None` keeps the source's own size (that of the first image for
    /// a folder).
    pub size: Option<(usize, usize)>,
    /// Pixel format the source is opened in. Reading the other format still works (converted in
    /// Rust), but opening in the format you read is cheaper.
    pub format: PixelFormat,
}

/// What a source delivers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoInfo {
    /// Width of the delivered frames, in pixels.
    pub width: usize,
    /// Height of the delivered frames, in pixels.
    pub height: usize,
    /// Frames per second, when the source states it (image folders do not).
    pub fps: Option<f64>,
    /// Number of frames, when known without decoding (a stream or camera has none). For a file it
    /// comes from the container header and may be wrong for damaged files; the preprocessing stage
    /// checks it against what decodes.
    pub frame_count: Option<usize>,
}

/// A stream of frames, read one at a time into a buffer the caller reuses.
///
/// Every `read_*` returns `Ok(true)` with the next frame, `Ok(false)` at the end, or an error that
/// names the input. A buffer of the wrong size is resized once, then reused.
pub trait FrameSource {
    /// Size, rate and count of what this source delivers.
    fn info(&self) -> VideoInfo;
    /// Reads the next frame as grayscale.
    fn read_gray(&mut self, frame: &mut GrayFrame) -> Result<bool>;
    /// Reads the next frame as RGB.
    fn read_rgb(&mut self, frame: &mut RgbFrame) -> Result<bool>;
    /// Moves past the next frame without converting it (an image folder does not even decode it).
    fn skip(&mut self) -> Result<bool>;
}

/// Opens `input` for reading frame by frame. A video or stream needs the `ffmpeg` program (and
/// `ffprobe`, which this calls once to fill [`VideoInfo`]).
pub fn open(input: &Input, opts: &SourceOptions) -> Result<Box<dyn FrameSource>> {
    Ok(match input {
        Input::Images(dir) => Box::new(ImageFolder::open(dir, opts)?),
        _ => Box::new(FfmpegSource::open(input, opts)?),
    })
}

/// Size, frame rate and frame count of `input`, without decoding: `ffprobe` for videos (the
/// count is the container's `nb_frames`, else a packet count that demuxes but does not decode;
/// streams have none), the file list and the first image's header for a folder.
pub fn probe(input: &Input) -> Result<VideoInfo> {
    match input {
        Input::Images(dir) => ImageFolder::probe(dir),
        _ => ffmpeg::probe(input),
    }
}

/// Decodes every frame of `input` into memory at `opts.size` (ffmpeg scales while decoding, which
/// is far cheaper than resizing afterwards). An input that decodes to no frame is an error.
pub fn decode_all<F: Frame>(input: &Input, opts: &SourceOptions) -> Result<Vec<F>> {
    let mut src = open(input, &SourceOptions { format: F::FORMAT, ..*opts })?;
    let info = src.info();
    let mut frames = Vec::with_capacity(info.frame_count.unwrap_or(64).min(10_000));
    loop {
        let mut f = F::blank(info.width, info.height);
        if !read_frame(src.as_mut(), &mut f)? {
            break;
        }
        frames.push(f);
    }
    if frames.is_empty() {
        return Err(Error::input(input.path(), "no frames decoded: give a video with at least one frame"));
    }
    Ok(frames)
}

/// Reads the next frame of `source` into `frame`, in the frame type's own format.
pub fn read_frame<F: Frame>(source: &mut dyn FrameSource, frame: &mut F) -> Result<bool> {
    let any = frame as &mut dyn std::any::Any;
    if let Some(g) = any.downcast_mut::<GrayFrame>() {
        return source.read_gray(g);
    }
    match any.downcast_mut::<RgbFrame>() {
        Some(c) => source.read_rgb(c),
        None => Err(Error::config("frames are read as GrayFrame or RgbFrame")),
    }
}

/// Makes `frame` a `width` x `height` buffer, reallocating only when the size differs.
pub(crate) fn fit<F: Frame>(frame: &mut F, width: usize, height: usize) {
    if frame.size() != (width, height) || !frame.is_consistent() {
        *frame = F::blank(width, height);
    }
}

/// RGB to BT.601 luma, `gray.len() * 3 == rgb.len()`; the integer weights sum to 2^16 so that
/// white stays 255.
pub fn rgb_to_gray(rgb: &[u8], gray: &mut [u8]) {
    for (g, p) in gray.iter_mut().zip(rgb.chunks_exact(3)) {
        let y = 19595 * p[0] as u32 + 38470 * p[1] as u32 + 7471 * p[2] as u32;
        *g = ((y + 32768) >> 16) as u8;
    }
}

/// Gray to RGB by repeating the value in the three channels, `rgb.len() == 3 * gray.len()`.
pub fn gray_to_rgb(gray: &[u8], rgb: &mut [u8]) {
    for (p, &g) in rgb.chunks_exact_mut(3).zip(gray) {
        p.fill(g);
    }
}

/// Checks a requested output size: both sides at least 1 and a frame no larger than 2^28 pixels.
pub(crate) fn check_size(input: &Input, size: (usize, usize)) -> Result<()> {
    let (w, h) = size;
    if w == 0 || h == 0 || w.saturating_mul(h) > 1 << 28 {
        return Err(Error::config(format!(
            "output size {w}x{h} for {input} is not usable: give a width and height of at least 1 pixel"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_specs() {
        assert_eq!(
            Input::parse("lavfi:testsrc=duration=5:size=320x240:rate=30"),
            Input::Stream {
                url: "testsrc=duration=5:size=320x240:rate=30".into(),
                format: Some("lavfi".into())
            }
        );
        assert_eq!(
            Input::parse("-f v4l2 /dev/video1"),
            Input::Stream { url: "/dev/video1".into(), format: Some("v4l2".into()) }
        );
        assert_eq!(
            Input::parse("/dev/video0"),
            Input::Stream { url: "/dev/video0".into(), format: Some("v4l2".into()) }
        );
        assert_eq!(Input::parse("rtsp://cam/x"), Input::Stream { url: "rtsp://cam/x".into(), format: None });
        assert_eq!(Input::parse("clips/a:b.mp4"), Input::File("clips/a:b.mp4".into()));
        assert_eq!(Input::parse("/tmp"), Input::Images("/tmp".into()));
        assert_eq!(Input::parse("lavfi:x").to_string(), "lavfi:x");
    }

    #[test]
    fn gray_conversion_keeps_extremes_and_weights() {
        let rgb = [255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 255];
        let mut g = [0u8; 5];
        rgb_to_gray(&rgb, &mut g);
        assert_eq!(g, [255, 0, 76, 150, 29]);
        let mut back = [0u8; 15];
        gray_to_rgb(&g, &mut back);
        assert_eq!(&back[6..9], &[76, 76, 76]);
    }
}
