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
}
