//! An angle histogram on polar axes (System B's Figs. 3 and 4): one wedge per bin, its length the
//! bin's value. Angles are mathematical: 0 degrees points right, angles grow anticlockwise.
//!
//! An orientation histogram (System A) is axial, a direction and its opposite are one bin; its
//! wedges are drawn over [-90, 90) and their point reflections in a pale tint, as an axial rose is.

use std::f64::consts::PI;

use plotters::prelude::*;

use super::draw::{self, Area, BLUE, DrawResult, GREY, INK, LIGHT};
use super::text::{self, HPos, Label, VPos};
use super::{AngleRange, POLAR_SIZE, PolarEntry};
use crate::Result;

/// Size of the ring values.
const RING: f64 = 15.0;

/// The figure for one histogram, as PNG bytes.
pub(super) fn render(p: &PolarEntry) -> Result<Vec<u8>> {
    draw::render_png(POLAR_SIZE, "polar histogram", |root| draw_polar(root, p))
}

/// The page caption of the figure.
pub(super) fn caption(p: &PolarEntry) -> String {
    let axial = match p.range {
        AngleRange::Full => "over [-180, 180) degrees".to_string(),
        AngleRange::Half => "over [-90, 90) degrees; orientation is axial, so each wedge is repeated \
                             pale at the opposite angle"
            .to_string(),
    };
    format!(
        "Angle histogram of {} ({}, {} bins) {axial}. 0 degrees points right, angles grow anticlockwise.",
        p.gesture,
        p.features,
        p.bins.len()
    )
}

fn draw_polar(root: &Area, p: &PolarEntry) -> DrawResult {
    let (w, h) = (POLAR_SIZE.0 as i32, POLAR_SIZE.1 as i32);
    let t = format!("{}: {} bins ({})", p.gesture, p.bins.len(), p.features);
    draw::title(root, &t, 12)?;

    let centre = (w / 2, h / 2 + 18);
    let radius = 215.0;
    let at = |angle: f64, r: f64| -> (i32, i32) {
        // Screen y grows downwards, mathematical angles anticlockwise: hence the minus.
        (
            (centre.0 as f64 + r * angle.cos()).round() as i32,
            (centre.1 as f64 - r * angle.sin()).round() as i32,
        )
    };

    // Negative bins are not counts: they are drawn as empty.
    let values: Vec<f64> = p.bins.iter().map(|v| if v.is_finite() { v.max(0.0) } else { 0.0 }).collect();
    let max = values.iter().copied().fold(0.0, f64::max);
    let ticks = if max > 0.0 { draw::nice_ticks(max, 4) } else { vec![0.0, 1.0] };
    let scale_max = *ticks.last().unwrap_or(&1.0);

    // Rings and their values, along the 75-degree ray where few wedges of interest hide them.
    for &tick in ticks.iter().skip(1) {
        let r = radius * tick / scale_max;
        root.draw(&Circle::new(centre, r.round() as i32, LIGHT.stroke_width(1)))?;
    }
    // Spokes every 30 degrees, labelled in degrees in [-180, 180).
    for k in 0..12 {
        let deg = k * 30 - 180;
        let a = (deg as f64).to_radians();
        root.draw(&PathElement::new(vec![centre, at(a, radius)], LIGHT.stroke_width(1)))?;
        let (x, y) = at(a, radius + 28.0);
        let label = format!("{deg}\u{b0}");
        root.draw(&Label::new(label, (x, y), draw::TICK, GREY).anchor(HPos::Center, VPos::Center))?;
    }
    root.draw(&Circle::new(centre, radius as i32, GREY.stroke_width(1)))?;

    let (start, end) = p.range.bounds();
    let width = (end - start) / values.len().max(1) as f64;
    let wedge = |k: usize, v: f64, shift: f64| -> Vec<(i32, i32)> {
        // A hair of gap between neighbours keeps 36 wedges apart.
        let gap = width * 0.04;
        let (a0, a1) = (start + k as f64 * width + gap + shift, start + (k + 1) as f64 * width - gap + shift);
        let r = radius * v / scale_max;
        let steps = ((a1 - a0) / (2f64).to_radians()).ceil().max(1.0) as usize;
        let mut pts = vec![centre];
        pts.extend((0..=steps).map(|s| at(a0 + (a1 - a0) * s as f64 / steps as f64, r)));
        pts
    };
    let pale = draw::mix(BLUE, WHITE, 0.7);
    for (k, &v) in values.iter().enumerate() {
        if v <= 0.0 {
            continue;
        }
        if p.range == AngleRange::Half {
            let mirror = wedge(k, v, PI);
            root.draw(&Polygon::new(mirror.clone(), pale.filled()))?;
        }
        let pts = wedge(k, v, 0.0);
        root.draw(&Polygon::new(pts.clone(), BLUE.mix(0.85).filled()))?;
        let mut outline = pts;
        outline.push(centre);
        root.draw(&PathElement::new(outline, BLUE.stroke_width(1)))?;
    }

    // Ring values last, on a white patch, along the ray that crosses the shortest wedges.
    let label_angle = quiet_angle(&values, p.range, start, width);
    for &tick in ticks.iter().skip(1) {
        let (x, y) = at(label_angle, radius * tick / scale_max);
        let s = if max > 0.0 { draw::fmt_num(tick) } else { String::new() };
        let tw = text::width(&s, RING) as i32;
        if tw > 0 {
            let half = RING as i32 / 2 + 1;
            root.draw(&Rectangle::new(
                [(x + 2, y - half), (x + tw + 7, y + half)],
                WHITE.mix(0.85).filled(),
            ))?;
            root.draw(&Label::new(s, (x + 4, y), RING, INK).anchor(HPos::Left, VPos::Center))?;
        }
    }
    if max <= 0.0 {
        let msg = "no votes: every bin is zero";
        root.draw(&Label::new(msg, centre, draw::AXIS, GREY).anchor(HPos::Center, VPos::Center))?;
    }
    Ok(())
}

/// The angle, in steps of 5 degrees, whose ray meets the shortest wedge (mirrors included for an
/// axial histogram), so that the ring values drawn along it hide as little as possible; ties go
/// to the angle nearest 75 degrees, clear of the 0 and 90 degree spoke labels.
fn quiet_angle(values: &[f64], range: AngleRange, start: f64, width: f64) -> f64 {
    let n = values.len();
    if n == 0 {
        return 75f64.to_radians();
    }
    let height = |a: f64| {
        let k = |a: f64| (((a - start) / width).floor() as i64).rem_euclid(n as i64) as usize;
        match range {
            AngleRange::Full => values[k(a)],
            // Each bin covers its angle and the opposite one.
            AngleRange::Half => values[k(a)].max(values[k(a + PI)]),
        }
    };
    let preferred = 75f64.to_radians();
    (0..72)
        .map(|i| (i as f64 * 5.0 + 2.5).to_radians())
        .min_by(|a, b| {
            let key = |x: f64| (height(x), (x - preferred).abs());
            key(*a).partial_cmp(&key(*b)).unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(preferred)
}
