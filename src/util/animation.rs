//! The one animated-GIF writer: frames of palette indices in, a looping GIF out. Every frame
//! after the first stores only the rectangle that changed since the one before, its unchanged
//! pixels transparent, which keeps the files small (the robot's playback, the tracker's overlay).

use std::borrow::Cow;

use crate::{Error, Result};

/// The palette index reserved for "unchanged since the previous frame": callers' frames use
/// 0..=254 only.
pub(crate) const TRANSPARENT: u8 = 255;

/// A looping GIF being written, one frame of palette indices at a time.
pub(crate) struct GifWriter {
    enc: gif::Encoder<Vec<u8>>,
    w: usize,
    h: usize,
    delay: u16,
    /// The previous frame (all [`TRANSPARENT`] before the first, so the first is whole).
    prev: Vec<u8>,
    patch: Vec<u8>,
    frames: usize,
    /// Names the animation in errors ("overlay", "playback").
    what: &'static str,
}

impl GifWriter {
    /// A `w` x `h` animation with the `palette` (RGB triples, at most 256; index
    /// [`TRANSPARENT`] is never shown) and `delay_cs` hundredths of a second per frame.
    pub(crate) fn new(
        what: &'static str,
        w: usize,
        h: usize,
        palette: &[u8],
        delay_cs: u16,
    ) -> Result<GifWriter> {
        if w == 0 || h == 0 || w > u16::MAX as usize || h > u16::MAX as usize {
            return Err(Error::data(format!("{what}: frames of {w}x{h} cannot be a GIF")));
        }
        let err = |e: gif::EncodingError| Error::data(format!("{what}: GIF encoding failed: {e}"));
        let mut enc = gif::Encoder::new(Vec::new(), w as u16, h as u16, palette).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        let prev = vec![TRANSPARENT; w * h];
        Ok(GifWriter { enc, w, h, delay: delay_cs, prev, patch: Vec::with_capacity(w * h), frames: 0, what })
    }

    /// Appends a frame: `idx` holds one palette index (0..=254) per pixel, row-major.
    pub(crate) fn frame(&mut self, idx: &[u8]) -> Result<()> {
        let (w, h) = (self.w, self.h);
        if idx.len() != w * h {
            return Err(Error::data(format!(
                "{}: a frame of {} pixels in a {w}x{h} animation",
                self.what,
                idx.len()
            )));
        }
        // Bounding box of the pixels that changed.
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for y in 0..h {
            let row = y * w;
            for x in 0..w {
                if idx[row + x] != self.prev[row + x] {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if x0 > x1 {
            (x0, y0, x1, y1) = (0, 0, 0, 0);
        }
        let first = self.frames == 0;
        self.patch.clear();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let k = y * w + x;
                self.patch.push(if !first && idx[k] == self.prev[k] { TRANSPARENT } else { idx[k] });
            }
        }
        let frame = gif::Frame {
            width: (x1 - x0 + 1) as u16,
            height: (y1 - y0 + 1) as u16,
            left: x0 as u16,
            top: y0 as u16,
            delay: self.delay,
            dispose: gif::DisposalMethod::Keep,
            transparent: Some(TRANSPARENT),
            buffer: Cow::Borrowed(&self.patch),
            ..gif::Frame::default()
        };
        let what = self.what;
        self.enc.write_frame(&frame).map_err(|e| Error::data(format!("{what}: GIF encoding failed: {e}")))?;
        self.prev.copy_from_slice(idx);
        self.frames += 1;
        Ok(())
    }

    /// The encoded file.
    pub(crate) fn finish(self) -> Result<Vec<u8>> {
        let what = self.what;
        self.enc.into_inner().map_err(|e| Error::data(format!("{what}: GIF encoding failed: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_decode_to_what_was_written() {
        let mut pal = vec![0u8; 256 * 3];
        pal[3..6].copy_from_slice(&[255, 0, 0]);
        let mut g = GifWriter::new("test", 4, 3, &pal, 5).unwrap();
        let a = vec![0u8; 12];
        let mut b = a.clone();
        b[5] = 1;
        for f in [&a, &b, &b, &a] {
            g.frame(f).unwrap();
        }
        assert!(g.frame(&[0; 5]).is_err(), "a frame of the wrong size");
        let bytes = g.finish().unwrap();
        // Decoded to RGBA with the previous frames kept under the transparent pixels.
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(bytes.as_slice()).unwrap();
        let mut screen = [0u8; 4 * 3 * 4];
        let mut reds = Vec::new();
        while let Some(f) = dec.read_next_frame().unwrap() {
            assert_eq!(f.delay, 5);
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let s = 4 * (y * f.width as usize + x);
                    if f.buffer[s + 3] != 0 {
                        let d = 4 * ((y + f.top as usize) * 4 + x + f.left as usize);
                        screen[d..d + 4].copy_from_slice(&f.buffer[s..s + 4]);
                    }
                }
            }
            reds.push(screen.chunks_exact(4).filter(|p| p[0] == 255).count());
        }
        assert_eq!(reds, [0, 1, 1, 0]);
        assert!(GifWriter::new("test", 0, 3, &pal, 5).is_err());
    }
}
