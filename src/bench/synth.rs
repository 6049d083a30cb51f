//! The synthetic renderer's cost: what the demo pays per frame it draws.

use super::median_us;
use crate::lexicon::Lexicon;
use crate::synth::{FrameRenderer, Performer, RenderConfig, SampleVariation, render_clip};
use crate::{Error, GrayFrame, Result};

/// Median time (microseconds) to render one gray frame at `width x height` from a 640x480
/// 15 fps clip of System A's ARISE, cycling through its frames: the work the demo does per
/// frame. `calls` frames a pass, `repeat` passes.
pub fn render_us(width: usize, height: usize, calls: usize, repeat: usize) -> Result<f64> {
    let lex = Lexicon::builtin();
    let g = lex.get("ARISE").ok_or_else(|| Error::data("the built-in lexicon has no ARISE"))?;
    let clip = render_clip(
        g,
        &Performer::new(0, 0),
        &SampleVariation::new(0, "ARISE", 0, 0),
        &RenderConfig::default(),
    )?;
    let mut r = FrameRenderer::new(width, height)?;
    let mut out = GrayFrame::new(width, height);
    let n = clip.frame_count();
    let mut failed = None;
    let us = median_us(calls.max(1), repeat.max(1), |i| {
        if let Err(e) = r.render_gray(&clip, i % n, &mut out) {
            failed = Some(e);
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(us),
    }
}
