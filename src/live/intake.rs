//! Each pushed frame, once: shrunk to the form the model's recogniser reads (gray at the model's
//! preprocessing size for whole-frame models, colour at the tracker's working size for tracked
//! ones) and, from that, to the small gray frames of the motion cue and of the glimpse. Resizers
//! and scratch buffers are made for the stream's frame size once.

use super::glimpse::GLIMPSE_WIDTH;
use crate::frame::{GrayFrame, RgbFrame};
use crate::source::{Resizer, rgb_to_gray};

/// `size` shrunk to `width` (never wider than it), the height keeping the aspect; sides at least 1.
fn narrowed(size: (usize, usize), width: usize) -> (usize, usize) {
    let w = width.clamp(1, size.0.max(1));
    (w, ((size.1 as f64 * w as f64 / size.0.max(1) as f64).round() as usize).max(1))
}

/// What the recogniser keeps of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Gray frames of this size (whole-frame models).
    Gray((usize, usize)),
    /// Colour frames of this size (tracked models).
    Rgb((usize, usize)),
}

impl Form {
    /// The kept frame's size.
    pub fn size(self) -> (usize, usize) {
        match self {
            Form::Gray(s) | Form::Rgb(s) => s,
        }
    }
}

/// The resizing of one stream's frames.
pub struct Intake {
    input: (usize, usize),
    form: Form,
    to_kept: Resizer,
    to_motion: Resizer,
    full_gray: Vec<u8>,
    kept_gray: Vec<u8>,
    motion: Vec<u8>,
    motion_size: (usize, usize),
    to_glimpse: Resizer,
    glimpse: Vec<u8>,
}

impl Intake {
    /// Resizing from `input` frames to `form`, and to a motion frame `motion_width` wide (never
    /// wider than the kept frame; sizes at least 1).
    pub fn new(input: (usize, usize), form: Form, motion_width: usize) -> Intake {
        let kept = form.size();
        let (mw, mh) = narrowed(kept, motion_width);
        let channels = if matches!(form, Form::Rgb(_)) { 3 } else { 1 };
        let (gw, gh) = narrowed(kept, GLIMPSE_WIDTH);
        Intake {
            input,
            form,
            to_kept: Resizer::new(input, kept, channels),
            to_motion: Resizer::new(kept, (mw, mh), 1),
            full_gray: vec![0; if channels == 1 { input.0 * input.1 } else { 0 }],
            kept_gray: vec![0; if channels == 3 { kept.0 * kept.1 } else { 0 }],
            motion: vec![0; mw * mh],
            motion_size: (mw, mh),
            to_glimpse: Resizer::new(kept, (gw, gh), 1),
            glimpse: vec![0; gw * gh],
        }
    }

    /// The input frame size this intake was made for.
    pub fn input(&self) -> (usize, usize) {
        self.input
    }

    /// The motion frame's size.
    pub fn motion_size(&self) -> (usize, usize) {
        self.motion_size
    }

    /// The motion frame of the last frame taken in.
    pub fn motion(&self) -> &[u8] {
        &self.motion
    }

    /// The glimpse frame's size ([`super::glimpse`]).
    pub fn glimpse_size(&self) -> (usize, usize) {
        self.to_glimpse.dst()
    }

    /// The glimpse frame of the last frame taken in.
    pub fn glimpse(&self) -> &[u8] {
        &self.glimpse
    }

    /// A whole-frame model's frame: gray first at full size (cheaper than resizing three
    /// channels), then shrunk into `out`.
    pub fn gray(&mut self, frame: &RgbFrame, out: &mut GrayFrame) {
        rgb_to_gray(&frame.data, &mut self.full_gray);
        self.to_kept.resize(&self.full_gray, &mut out.data);
        self.to_motion.resize(&out.data, &mut self.motion);
        self.to_glimpse.resize(&out.data, &mut self.glimpse);
    }

    /// A tracked model's frame: colour shrunk into `out`.
    pub fn rgb(&mut self, frame: &RgbFrame, out: &mut RgbFrame) {
        self.to_kept.resize(&frame.data, &mut out.data);
        rgb_to_gray(&out.data, &mut self.kept_gray);
        self.to_motion.resize(&self.kept_gray, &mut self.motion);
        self.to_glimpse.resize(&self.kept_gray, &mut self.glimpse);
    }

    /// The form frames are kept in.
    pub fn form(&self) -> Form {
        self.form
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_shrunk_to_both_sizes() {
        let mut f = RgbFrame::new(64, 48);
        f.data.fill(90);
        let mut i = Intake::new((64, 48), Form::Gray((30, 28)), 16);
        assert_eq!(i.motion_size(), (16, 15));
        let mut g = GrayFrame::new(30, 28);
        i.gray(&f, &mut g);
        assert!(g.data.iter().all(|&v| v == 90) && i.motion().iter().all(|&v| v == 90));
        let mut i = Intake::new((64, 48), Form::Rgb((32, 24)), 80);
        assert_eq!(i.motion_size(), (32, 24));
        let mut c = RgbFrame::new(32, 24);
        i.rgb(&f, &mut c);
        assert!(c.data.iter().all(|&v| v == 90) && i.motion().len() == 32 * 24);
    }
}
