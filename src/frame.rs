//! Decoded frames: plain row-major pixel buffers with their size.

/// A grayscale 8-bit frame, row-major, `data.len() == width * height`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GrayFrame {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl GrayFrame {
    /// A black frame of the given size.
    pub fn new(width: usize, height: usize) -> Self {
        GrayFrame { width, height, data: vec![0; width * height] }
    }

    /// Wraps a buffer; panics only on a programming error (wrong length).
    pub fn from_vec(width: usize, height: usize, data: Vec<u8>) -> Self {
        assert_eq!(data.len(), width * height, "GrayFrame buffer does not match its size");
        GrayFrame { width, height, data }
    }

    /// Pixel at column `x`, row `y`.
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.width + x]
    }
}

/// A colour frame, 8-bit RGB interleaved, row-major, `data.len() == 3 * width * height`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbFrame {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl RgbFrame {
    /// A black frame of the given size.
    pub fn new(width: usize, height: usize) -> Self {
        RgbFrame { width, height, data: vec![0; 3 * width * height] }
    }

    /// An error naming `who` (the stage that was given the frame) unless the frame has a size
    /// and its bytes are its pixels, three each.
    pub fn check(&self, who: &str) -> crate::error::Result<()> {
        if self.width == 0 || self.height == 0 || self.data.len() != 3 * self.width * self.height {
            return Err(crate::error::Error::data(format!(
                "{who}: a {}x{} frame of {} bytes is not an RGB image",
                self.width,
                self.height,
                self.data.len()
            )));
        }
        Ok(())
    }
}

/// Pixel layout of the frames a source delivers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PixelFormat {
    /// 8-bit luma (BT.601 weights from colour sources).
    #[default]
    Gray,
    /// 8-bit RGB, interleaved.
    Rgb,
}

impl PixelFormat {
    /// Bytes per pixel.
    pub fn channels(self) -> usize {
        match self {
            PixelFormat::Gray => 1,
            PixelFormat::Rgb => 3,
        }
    }
}

/// An 8-bit frame type a source can fill: [`GrayFrame`] or [`RgbFrame`]. Lets the sources and the
/// preprocessing stage be written once for both.
pub trait Frame: Clone + Send + std::any::Any {
    /// Pixel format of this frame type.
    const FORMAT: PixelFormat;
    /// A black frame.
    fn blank(width: usize, height: usize) -> Self;
    /// `(width, height)` in pixels.
    fn size(&self) -> (usize, usize);
    /// The interleaved bytes, row-major.
    fn bytes(&self) -> &[u8];
    /// The interleaved bytes, mutable.
    fn bytes_mut(&mut self) -> &mut [u8];
    /// `true` when the byte buffer matches the stated size (the fields are public).
    fn is_consistent(&self) -> bool {
        let (w, h) = self.size();
        self.bytes().len() == w * h * Self::FORMAT.channels()
    }
}

/// The two frame types differ only in their format and constructor.
macro_rules! impl_frame {
    ($t:ty, $format:expr) => {
        impl Frame for $t {
            const FORMAT: PixelFormat = $format;
            fn blank(width: usize, height: usize) -> Self {
                <$t>::new(width, height)
            }
            fn size(&self) -> (usize, usize) {
                (self.width, self.height)
            }
            fn bytes(&self) -> &[u8] {
                &self.data
            }
            fn bytes_mut(&mut self) -> &mut [u8] {
                &mut self.data
            }
        }
    };
}

impl_frame!(GrayFrame, PixelFormat::Gray);
impl_frame!(RgbFrame, PixelFormat::Rgb);
