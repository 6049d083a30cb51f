//! One test gesture's score against every class as bars (System B's Fig. 5), the winner in the
//! highlight colour and the true class outlined.

use plotters::prelude::*;

use super::draw::{self, ACCENT, Area, BLUE, DrawResult, GREY, INK};
use super::text::{self, HPos, Label, VPos};
use super::{DistanceEntry, FIGURE_SIZE};
use crate::Result;

/// Size of the subtitle naming the winner.
const SUB: f64 = 18.0;
/// Size of the values over the bars.
const VALUE: f64 = 15.0;

/// The figure, as PNG bytes.
pub(super) fn render(d: &DistanceEntry) -> Result<Vec<u8>> {
    draw::render_png(FIGURE_SIZE, "class scores", |root| draw_bars(root, d))
}

/// The page caption of the figure.
pub(super) fn caption(d: &DistanceEntry) -> String {
    let truth = d.true_class.as_ref().map_or(String::new(), |t| format!(" (true class {t}, outlined)"));
    let win = winner(d).map_or("no class has a finite score".to_string(), |w| {
        format!("the winner, {}, is highlighted", d.class_scores[w].0)
    });
    format!(
        "Scores ({}) of test gesture {}{truth} against every class, with {}; {} ({} is better).",
        d.score_label,
        d.test_gesture,
        d.classifier,
        win,
        if d.kind.lower_is_better() { "lower" } else { "higher" }
    )
}

/// Index of the best finite score, lowest or highest as the score kind says.
fn winner(d: &DistanceEntry) -> Option<usize> {
    let finite = d.class_scores.iter().enumerate().filter(|(_, (_, s))| s.is_finite());
    if d.kind.lower_is_better() {
        finite.min_by(|a, b| a.1.1.total_cmp(&b.1.1)).map(|(i, _)| i)
    } else {
        finite.max_by(|a, b| a.1.1.total_cmp(&b.1.1)).map(|(i, _)| i)
    }
}

fn draw_bars(root: &Area, d: &DistanceEntry) -> DrawResult {
    let w = FIGURE_SIZE.0 as i32;
    let mut t = format!("{} to every class: {}", d.test_gesture, d.classifier);
    if let Some(truth) = &d.true_class {
        t += &format!(" (true: {truth})");
    }
    draw::title(root, &t, 12)?;
    let best = winner(d);
    let sub = match best {
        Some(b) => format!(
            "winner: {} ({} {})",
            d.class_scores[b].0,
            if d.kind.lower_is_better() { "lowest" } else { "highest" },
            d.score_label
        ),
        None => "no class has a finite score".to_string(),
    };
    let sub = text::fit(&sub, SUB, (w - 24) as f64);
    root.draw(&Label::new(sub, (w / 2, 44), SUB, ACCENT).anchor(HPos::Center, VPos::Top))?;

    let n = d.class_scores.len();
    if n == 0 {
        return draw::empty_message(root, "no classes were scored");
    }
    let finite = || d.class_scores.iter().map(|(_, s)| *s).filter(|s| s.is_finite());
    let lo = finite().fold(0.0, f64::min);
    let hi = finite().fold(0.0, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Headroom beyond the longest bars for their value labels.
    let y_lo = if lo < 0.0 { lo - 0.1 * span } else { 0.0 };
    let y_hi = if hi > 0.0 || lo >= 0.0 { hi + 0.1 * span } else { 0.0 };

    // Class names under the bars: across when they fit, turned upwards otherwise.
    let (left, right) = (100, 24);
    let slot = (w - left - right) as f64 / n as f64;
    let widest = d.class_scores.iter().map(|(c, _)| text::width(c, draw::TICK)).fold(0.0, f64::max);
    let rotated = widest + 8.0 > slot;
    let label_h = if rotated { widest.min(170.0) } else { draw::TICK };

    let mut chart = ChartBuilder::on(root)
        .margin_top(80)
        .margin_left(left)
        .margin_right(right)
        .margin_bottom(label_h as i32 + 14 + draw::AXIS as i32 + 14)
        .build_cartesian_2d(0.0..n as f64, y_lo..y_hi)?;
    let y_ticks = draw::nice_range_ticks(y_lo, y_hi, 6);
    draw::axes(root, &chart, &[], &y_ticks, "", &d.score_label)?;
    // The zero line, which bars grow from, when the axis does not sit on it.
    if y_lo < 0.0 {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (n as f64, 0.0)],
            GREY.stroke_width(1),
        )))?;
    }

    for (i, (class, score)) in d.class_scores.iter().enumerate() {
        let (x0, x1) = (i as f64 + 0.15, i as f64 + 0.85);
        let is_best = best == Some(i);
        if score.is_finite() {
            let color = if is_best { ACCENT } else { draw::mix(BLUE, WHITE, 0.35) };
            chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, *score)], color.filled())))?;
            if d.true_class.as_deref() == Some(class.as_str()) {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x1, *score)],
                    INK.stroke_width(2),
                )))?;
            }
        }
        // The value beyond the bar's end, when it fits in the bar's slot.
        let s = draw::fmt_num(*score);
        let base = if score.is_finite() { *score } else { 0.0 };
        let (bx, by) = chart.backend_coord(&(i as f64 + 0.5, base));
        if text::width(&s, VALUE) <= slot - 2.0 {
            let (v, dy) = if base >= 0.0 { (VPos::Bottom, -4) } else { (VPos::Top, 4) };
            root.draw(&Label::new(s, (bx, by + dy), VALUE, INK).anchor(HPos::Center, v))?;
        }
        let (lx, ly) = chart.backend_coord(&(i as f64 + 0.5, y_lo));
        let color = if is_best { ACCENT } else { INK };
        let name = if rotated {
            Label::new(text::fit(class, draw::TICK, label_h), (lx, ly + 8), draw::TICK, color)
                .anchor(HPos::Right, VPos::Center)
                .upward()
        } else {
            Label::new(class.as_str(), (lx, ly + 8), draw::TICK, color).anchor(HPos::Center, VPos::Top)
        };
        root.draw(&name)?;
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let pos = ((xr.start + xr.end) / 2, yr.end + 8 + label_h as i32 + 10);
    root.draw(&Label::new("class", pos, draw::AXIS, GREY).anchor(HPos::Center, VPos::Top))?;
    Ok(())
}
