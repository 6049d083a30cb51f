//! Reading only the frames a caller wants, with memory that stays flat.
//!
//! The caller says which frames it wants as a rule: `rule(count, keep)` gives the `keep` indices
//! (nondecreasing, the first 0 and the last `count - 1`) to take from a source of `count` frames
//! (the preprocessing stage passes its temporal resampling). [`read_sampled`] reads a source once
//! and keeps only what the rule needs:
//!
//! - **Video file.** Every frame is decoded and scaled by ffmpeg; the small scaled frames are
//!   kept until the end of the file (at most [`BUFFER_BYTES`] of them), and the rule then chooses
//!   exactly from the true decoded count. Asking the container for a count first would cost a
//!   second program start (`ffprobe`, as long as decoding a short clip) and the header can be
//!   wrong (a truncated file decodes fewer frames than it states). A longer file stops at the
//!   limit, asks `ffprobe` for the count and decodes again with ffmpeg's `select` filter passing
//!   only the wanted frames (plus a sentinel one past the count, to catch a count that is too
//!   small); if the count turns out wrong it counts the decoded frames and selects again. A file
//!   of 16 MiB or more goes straight to the probe and the `select` pass, and `select` also saves
//!   ffmpeg the scaling of every unwanted frame.
//! - **Stream or camera** (no count, cannot be read twice): the same buffer, which past the limit
//!   decimates ([`DecimatingBuffer`]: keeps every 2nd, 4th, ... frame); the rule then chooses
//!   among the kept frames, uniform to within one stride, and [`Sampled::exact`] is `false`.
//! - **Image folder.** The count is the number of files; only the wanted images are decoded.
//!
//! A truncated file that still decodes in part is used as far as it decodes (the count is what
//! decoded, no warning); one of which nothing decodes is an error.
//!
//! [`decode_indices`] is the direct form, for a caller that knows the frame numbers it wants.

use super::ffmpeg::{FfmpegSource, probe as probe_video};
use super::{FrameSource, ImageFolder, Input, SourceOptions, read_frame};
use crate::frame::{Frame, PixelFormat};
use crate::{Error, Result};

/// Bytes of scaled frames a sampled read may hold before it changes strategy (see the module
/// documentation).
pub const BUFFER_BYTES: usize = 16 << 20;

/// Files at least this large are probed first and read with `select` at once: at usual bitrates
/// they hold more frames than the buffer, and the probe costs little beside their decoding.
const PROBE_FIRST_BYTES: u64 = 16 << 20;

/// Most frames one read may take. It bounds ffmpeg's `select` expression, one term a frame, well
/// below the 128 KiB a single command-line argument may have on Linux.
pub const MAX_INDICES: usize = 1000;

/// Frames read from a source by a sampling rule.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sampled<F> {
    /// The kept frames, one per index (a repeated index repeats its frame).
    pub frames: Vec<F>,
    /// For each kept frame, its index among the source's frames.
    pub indices: Vec<usize>,
    /// Frames the source actually delivered (decoded, not as stated by a header).
    pub source_frames: usize,
    /// `true` when `indices` are exactly `rule(source_frames, keep)`; `false` only for a long
    /// stream without a count, where the rule chose among a decimated subset.
    pub exact: bool,
}

/// Reads `input` at `opts.size` (in `F`'s pixel format) and keeps the `keep` frames that
/// `rule(count, keep)` names, `count` being the frames that decode (see the module documentation
/// for how). Without a size, the source's own is used, which costs a video one `ffprobe` start.
/// A source of which nothing decodes is an error.
pub fn read_sampled<F: Frame>(
    input: &Input,
    opts: &SourceOptions,
    keep: usize,
    rule: impl Fn(usize, usize) -> Vec<usize>,
) -> Result<Sampled<F>> {
    if keep == 0 || keep > MAX_INDICES {
        return Err(Error::config(format!(
            "{keep} frames asked of {input}: take between 1 and {MAX_INDICES} frames at a time"
        )));
    }
    let size = output_size(input, opts)?;
    let sampled = match input {
        Input::Images(dir) => {
            let opts = SourceOptions { size: Some(size), format: F::FORMAT };
            let mut src = ImageFolder::open(dir, &opts)?;
            let count = src.files().len();
            let indices = rule(count, keep);
            let frames = folder_frames(&mut src, dir, &indices)?;
            Sampled { frames, indices, source_frames: count, exact: true }
        }
        Input::File(_) => read_file(input, size, F::FORMAT, keep, &rule)?,
        Input::Stream { .. } => {
            let mut src = FfmpegSource::spawn(input, size, F::FORMAT, None)?;
            buffered(&mut src, size, keep, true, &rule)?.ok_or_else(|| {
                Error::data(format!(
                    "internal: the frame buffer for {input} overflowed although it decimates"
                ))
            })?
        }
    };
    if sampled.frames.is_empty() {
        return Err(no_frames(input));
    }
    Ok(sampled)
}

/// Decodes the frames numbered `indices` (nondecreasing, counted from 0) of `input` at `opts.size`
/// in `F`'s pixel format, one frame per index: an image folder decodes only those files, a video
/// is decoded once with ffmpeg's `select` filter passing only those frames. An index past the
/// source's end is an error. Without a size, the source's own is used, which costs a video one
/// `ffprobe` start.
pub fn decode_indices<F: Frame>(input: &Input, opts: &SourceOptions, indices: &[usize]) -> Result<Vec<F>> {
    check_indices(input, indices)?;
    let size = output_size(input, opts)?;
    match input {
        Input::Images(dir) => {
            let mut src = ImageFolder::open(dir, &SourceOptions { size: Some(size), format: F::FORMAT })?;
            if let Some(&last) = indices.last()
                && last >= src.files().len()
            {
                return Err(past_end(input, last));
            }
            folder_frames(&mut src, dir, indices)
        }
        _ => {
            let mut wanted = indices.to_vec();
            wanted.dedup();
            match select::<F>(input, size, F::FORMAT, &wanted, None)? {
                Ok(frames) => Ok(pick(frames, &positions(indices, &wanted))),
                Err(decoded) => Err(past_end(input, wanted[decoded])),
            }
        }
    }
}

fn check_indices(input: &Input, indices: &[usize]) -> Result<()> {
    if indices.is_empty() || indices.len() > MAX_INDICES || !indices.is_sorted() {
        return Err(Error::config(format!(
            "{} frame numbers asked of {input}: give between 1 and {MAX_INDICES} of them, in increasing order",
            indices.len()
        )));
    }
    Ok(())
}

fn past_end(input: &Input, index: usize) -> Error {
    Error::input(
        input.path(),
        format!("ends before frame {index} (counted from 0): ask for frames that exist"),
    )
}

fn no_frames(input: &Input) -> Error {
    Error::input(input.path(), "has no frames (nothing decoded): give a video with at least one frame")
}

/// `opts.size`, else the source's own size.
fn output_size(input: &Input, opts: &SourceOptions) -> Result<(usize, usize)> {
    if let Some(size) = opts.size {
        return Ok(size);
    }
    let info = match input {
        Input::Images(dir) => ImageFolder::probe(dir)?,
        _ => probe_video(input)?,
    };
    Ok((info.width, info.height))
}

/// Frames of `size` a read may hold: the byte budget, but never fewer than `2 * keep` (a
/// decimated buffer must still hold `keep` after halving).
fn capacity(size: (usize, usize), format: PixelFormat, keep: usize) -> usize {
    let bytes = size.0 * size.1 * format.channels();
    (BUFFER_BYTES / bytes.max(1)).max(2 * keep)
}

/// Reads all of `src`, keeping frames in a [`DecimatingBuffer`]. Without `decimate`, returns
/// `None` as soon as the buffer would have to drop frames.
fn buffered<F: Frame>(
    src: &mut dyn FrameSource,
    size: (usize, usize),
    keep: usize,
    decimate: bool,
    rule: &dyn Fn(usize, usize) -> Vec<usize>,
) -> Result<Option<Sampled<F>>> {
    let cap = capacity(size, F::FORMAT, keep);
    let mut buf: DecimatingBuffer<F> = DecimatingBuffer::new(size, cap);
    loop {
        if !decimate && buf.kept() + 1 >= cap {
            return Ok(None);
        }
        if buf.wants_next() {
            if !read_frame(src, buf.slot())? {
                break;
            }
            buf.commit();
        } else {
            if !src.skip()? {
                break;
            }
            buf.skipped();
        }
    }
    let source_frames = buf.seen();
    let exact = !buf.is_decimated();
    let (frames, indices) = buf.finish(|kept| rule(kept, keep));
    Ok(Some(Sampled { frames, indices, source_frames, exact }))
}

fn read_file<F: Frame>(
    input: &Input,
    size: (usize, usize),
    format: PixelFormat,
    keep: usize,
    rule: &dyn Fn(usize, usize) -> Vec<usize>,
) -> Result<Sampled<F>> {
    let bytes = match input {
        Input::File(path) => std::fs::metadata(path).map(|m| m.len()).unwrap_or(0),
        _ => 0,
    };
    if bytes < PROBE_FIRST_BYTES {
        let mut src = FfmpegSource::spawn(input, size, format, None)?;
        if let Some(sampled) = buffered(&mut src, size, keep, false, rule)? {
            return Ok(sampled);
        }
        // Dropping the source here kills the first ffmpeg before the next one starts.
    }
    let mut count = probe_video(input)?.frame_count;
    for _ in 0..2 {
        let n = match count {
            Some(n) => n,
            None => count_frames(input)?,
        };
        if n == 0 {
            return Err(no_frames(input));
        }
        let indices = rule(n, keep);
        let mut wanted = indices.clone();
        wanted.dedup();
        // The sentinel: a frame numbered `n` exists only if the count was too small.
        if let Ok(frames) = select::<F>(input, size, format, &wanted, Some(n))? {
            let frames = pick(frames, &positions(&indices, &wanted));
            return Ok(Sampled { frames, indices, source_frames: n, exact: true });
        }
        count = None;
    }
    Err(Error::input(
        input.path(),
        "ffmpeg decoded a different number of frames on each pass: re-encode the file (ffmpeg -i IN OUT.mp4)",
    ))
}

/// Decodes `input` once, passing only the frames `wanted` (increasing) and the `sentinel`.
/// `Ok(Err(k))` when only `k` of the wanted frames decoded, or (as `k = wanted.len()`) when the
/// sentinel frame exists too.
fn select<F: Frame>(
    input: &Input,
    size: (usize, usize),
    format: PixelFormat,
    wanted: &[usize],
    sentinel: Option<usize>,
) -> Result<std::result::Result<Vec<F>, usize>> {
    let mut numbers = wanted.to_vec();
    numbers.extend(sentinel);
    let mut src = FfmpegSource::spawn(input, size, format, Some(&numbers))?;
    let mut frames = Vec::with_capacity(wanted.len());
    for _ in 0..wanted.len() {
        let mut f = F::blank(size.0, size.1);
        if !read_frame(&mut src, &mut f)? {
            return Ok(Err(frames.len()));
        }
        frames.push(f);
    }
    if sentinel.is_some() && src.skip()? {
        return Ok(Err(wanted.len()));
    }
    Ok(Ok(frames))
}

/// Frames that decode from `input`, counted through a 1x1 pipe (decoding, no real scaling).
fn count_frames(input: &Input) -> Result<usize> {
    let mut src = FfmpegSource::spawn(input, (1, 1), PixelFormat::Gray, None)?;
    let mut n = 0;
    while src.skip()? {
        n += 1;
    }
    Ok(n)
}

/// The images at `indices` (nondecreasing, in range) of an opened folder, skipping the others
/// undecoded.
fn folder_frames<F: Frame>(
    src: &mut ImageFolder,
    dir: &std::path::Path,
    indices: &[usize],
) -> Result<Vec<F>> {
    let (w, h) = (src.info().width, src.info().height);
    let mut wanted = indices.to_vec();
    wanted.dedup();
    let mut frames = Vec::with_capacity(wanted.len());
    let mut next = 0;
    for &i in &wanted {
        while next < i {
            src.skip()?;
            next += 1;
        }
        let mut f = F::blank(w, h);
        if !read_frame(src, &mut f)? {
            return Err(Error::input(dir, "the folder changed while it was read: read it again"));
        }
        next += 1;
        frames.push(f);
    }
    Ok(pick(frames, &positions(indices, &wanted)))
}

/// For each index, its position in `wanted` (the same indices, deduplicated).
fn positions(indices: &[usize], wanted: &[usize]) -> Vec<usize> {
    indices.iter().map(|i| wanted.partition_point(|w| w < i)).collect()
}

/// A bounded buffer that keeps an evenly strided subset of a stream of unknown length.
///
/// It holds at most `capacity` frames (at least 2); when full it drops every second kept frame
/// and doubles its stride: every frame until it is full, then every second one, every fourth, and
/// so on. Frames are read straight into [`slot`](Self::slot), so no frame is copied and no buffer
/// is allocated once the buffer has filled.
pub struct DecimatingBuffer<F: Frame> {
    kept: Vec<F>,
    spare: Vec<F>,
    pending: Option<F>,
    size: (usize, usize),
    capacity: usize,
    stride: usize,
    seen: usize,
}

impl<F: Frame> DecimatingBuffer<F> {
    /// An empty buffer for frames of `size`, holding at most `capacity` of them (raised to 2).
    pub fn new(size: (usize, usize), capacity: usize) -> Self {
        DecimatingBuffer {
            kept: Vec::new(),
            spare: Vec::new(),
            pending: None,
            size,
            capacity: capacity.max(2),
            stride: 1,
            seen: 0,
        }
    }

    /// `true` when the next frame of the stream is one to keep: read it into [`slot`](Self::slot)
    /// and [`commit`](Self::commit); otherwise skip it and call [`skipped`](Self::skipped).
    pub fn wants_next(&self) -> bool {
        self.seen.is_multiple_of(self.stride)
    }

    /// The buffer the next kept frame is read into.
    pub fn slot(&mut self) -> &mut F {
        let size = self.size;
        let spare = &mut self.spare;
        self.pending.get_or_insert_with(|| spare.pop().unwrap_or_else(|| F::blank(size.0, size.1)))
    }

    /// Keeps the frame just read into [`slot`](Self::slot).
    pub fn commit(&mut self) {
        if let Some(frame) = self.pending.take() {
            self.kept.push(frame);
        }
        self.seen += 1;
        if self.kept.len() >= self.capacity {
            let old = std::mem::take(&mut self.kept);
            for (i, frame) in old.into_iter().enumerate() {
                if i % 2 == 0 { self.kept.push(frame) } else { self.spare.push(frame) }
            }
            self.stride *= 2;
        }
    }

    /// Counts a frame of the stream that was not kept.
    pub fn skipped(&mut self) {
        self.seen += 1;
    }

    /// Frames of the stream seen so far.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// `true` once the buffer has had to drop frames (the result is then approximate).
    pub fn is_decimated(&self) -> bool {
        self.stride > 1
    }

    /// Frames kept so far.
    pub fn kept(&self) -> usize {
        self.kept.len()
    }

    /// Chooses frames: `picks(kept)` gives positions (nondecreasing, below `kept`) among the kept
    /// frames, which are the whole stream when nothing was dropped. Returns the frames and their
    /// indices in the stream (positions times the stride); empty if the stream had no frames.
    pub fn finish(self, picks: impl FnOnce(usize) -> Vec<usize>) -> (Vec<F>, Vec<usize>) {
        let picks = picks(self.kept.len());
        let indices = picks.iter().map(|&k| k * self.stride).collect();
        (pick(self.kept, &picks), indices)
    }
}

/// Takes `picks` (nondecreasing, in range) out of `frames`, moving a frame for its last use and
/// cloning it only when it repeats.
pub(crate) fn pick<F: Clone>(frames: Vec<F>, picks: &[usize]) -> Vec<F> {
    let mut slots: Vec<Option<F>> = frames.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(picks.len());
    for (k, &p) in picks.iter().enumerate() {
        let last_use = picks.get(k + 1) != Some(&p);
        let frame = if last_use { slots[p].take() } else { slots[p].clone() };
        if let Some(frame) = frame {
            out.push(frame);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::GrayFrame;

    /// `n` equally spaced positions of `f`, rounded half up (the preprocessing stage's rule).
    fn spaced(f: usize, n: usize) -> Vec<usize> {
        match (f, n) {
            (0, _) | (_, 0) => Vec::new(),
            (_, 1) => vec![0],
            _ => (0..n).map(|i| (2 * i * (f - 1) + (n - 1)) / (2 * (n - 1))).collect(),
        }
    }

    fn run(total: usize, capacity: usize, n: usize) -> (Vec<u8>, Vec<usize>, bool) {
        let mut buf: DecimatingBuffer<GrayFrame> = DecimatingBuffer::new((1, 1), capacity);
        for i in 0..total {
            if buf.wants_next() {
                buf.slot().data[0] = i as u8;
                buf.commit();
            } else {
                buf.skipped();
            }
            assert!(buf.kept() < capacity.max(2));
        }
        assert_eq!(buf.seen(), total);
        let decimated = buf.is_decimated();
        let (frames, idx) = buf.finish(|kept| spaced(kept, n));
        (frames.iter().map(|f| f.data[0]).collect(), idx, decimated)
    }

    #[test]
    fn short_streams_are_sampled_exactly() {
        let (values, idx, decimated) = run(50, 64, 10);
        assert!(!decimated);
        assert_eq!(idx, spaced(50, 10));
        assert_eq!(values, idx.iter().map(|&i| i as u8).collect::<Vec<_>>());
    }

    #[test]
    fn long_streams_stay_bounded_and_near_uniform() {
        let (values, idx, decimated) = run(250, 20, 10);
        assert!(decimated);
        assert_eq!(values, idx.iter().map(|&i| i as u8).collect::<Vec<_>>());
        let exact = spaced(250, 10);
        // Within one stride (16 here) of the exact indices.
        for (a, b) in idx.iter().zip(&exact) {
            assert!(a.abs_diff(*b) <= 16, "{idx:?} vs {exact:?}");
        }
    }

    #[test]
    fn pick_moves_and_clones() {
        let v = vec![10, 20, 30];
        assert_eq!(pick(v, &[0, 1, 1, 2, 2]), vec![10, 20, 20, 30, 30]);
        assert_eq!(positions(&[0, 3, 3, 7], &[0, 3, 7]), vec![0, 1, 1, 2]);
    }

    #[test]
    fn capacity_is_the_budget_but_at_least_twice_the_frames() {
        assert_eq!(capacity((150, 140), PixelFormat::Gray, 30), BUFFER_BYTES / 21_000);
        assert_eq!(capacity((1024, 1024), PixelFormat::Rgb, 30), 60);
    }
}
