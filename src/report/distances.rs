//! One test gesture's score against every class as bars (System B's Fig. 5), the winner in the
//! highlight colour and the true class outlined.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw::{self, ACCENT, Area, BLUE, DrawResult, GREY, INK, LIGHT};
use super::{DistanceEntry, FIGURE_SIZE};
use crate::Result;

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
        "{} of test gesture {}{truth} to every class with {}; {} ({} is better).",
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
    let ts = draw::size_to_fit(root, &t, FIGURE_SIZE.0 - 24, 20.0, 12.0);
    let t = draw::fit(root, &t, &draw::text(ts, INK), FIGURE_SIZE.0 - 24);
    root.draw(&Text::new(t, (w / 2, 10), draw::text(ts, INK).pos(Pos::new(HPos::Center, VPos::Top))))?;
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
    let sub = draw::fit(root, &sub, &draw::text(14.0, GREY), FIGURE_SIZE.0 - 24);
    root.draw(&Text::new(sub, (w / 2, 38), draw::text(14.0, GREY).pos(Pos::new(HPos::Center, VPos::Top))))?;

    let n = d.class_scores.len();
    let finite = || d.class_scores.iter().map(|(_, s)| *s).filter(|s| s.is_finite());
    let lo = finite().fold(0.0, f64::min);
    let hi = finite().fold(0.0, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    // Headroom above (and below, for negative scores) for the value labels.
    let (y_lo, y_hi) = (if lo < 0.0 { lo - 0.12 * span } else { 0.0 }, if hi > 0.0 || lo >= 0.0 { hi + 0.12 * span } else { 0.0 });
    let (y_lo, y_hi) = if y_hi > y_lo { (y_lo, y_hi) } else { (0.0, 1.0) };

    // Class names under the bars: across when they fit, turned upwards otherwise.
    let label_style = draw::text(13.0, INK);
    let plot_w = FIGURE_SIZE.0 as f64 - 32.0 - 80.0;
    let slot = plot_w / n.max(1) as f64;
    let widest = d.class_scores.iter().map(|(c, _)| draw::text_width(root, c, &label_style)).max().unwrap_or(0);
    let rotated = widest as f64 + 6.0 > slot;
    let label_h = if rotated { widest.min(120) + 10 } else { 24 };

    let body = root.margin(60, 0, 0, 0);
    let mut chart = ChartBuilder::on(&body)
        .margin(16)
        .x_label_area_size(label_h + 26)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..n.max(1) as f64, y_lo..y_hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_desc("class")
        .y_desc(d.score_label.as_str())
        .y_label_formatter(&|y| draw::fmt_num(*y))
        .label_style(draw::text(13.0, INK))
        .axis_desc_style(draw::text(15.0, GREY))
        .light_line_style(WHITE)
        .bold_line_style(LIGHT)
        .draw()?;

    let value_style = draw::text(12.0, INK);
    for (i, (class, score)) in d.class_scores.iter().enumerate() {
        let (x0, x1) = (i as f64 + 0.15, i as f64 + 0.85);
        let is_best = best == Some(i);
        if score.is_finite() {
            let color = if is_best { ACCENT } else { draw::mix(BLUE, WHITE, 0.35) };
            chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, *score)], color.filled())))?;
            if d.true_class.as_deref() == Some(class.as_str()) {
                chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, *score)], INK.stroke_width(2))))?;
            }
        }
        // The value beside the bar's end, when there is room for it in the bar's slot.
        let s = draw::fmt_num(*score);
        let base = if score.is_finite() { *score } else { 0.0 };
        let (bx, by) = chart.backend_coord(&(i as f64 + 0.5, base));
        if draw::text_width(root, &s, &value_style) as f64 <= slot - 2.0 {
            let v = if base >= 0.0 { VPos::Bottom } else { VPos::Top };
            let dy = if base >= 0.0 { -3 } else { 3 };
            root.draw(&Text::new(s, (bx, by + dy), value_style.clone().pos(Pos::new(HPos::Center, v))))?;
        }
        let (lx, ly) = chart.backend_coord(&(i as f64 + 0.5, y_lo));
        let name_style = if is_best { draw::text(13.0, ACCENT) } else { label_style.clone() };
        if rotated {
            let name = draw::fit(root, class, &name_style, label_h - 10);
            let style = name_style.transform(FontTransform::Rotate270).pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(name, (lx, ly + 8), style))?;
        } else {
            root.draw(&Text::new(class.as_str(), (lx, ly + 8), name_style.pos(Pos::new(HPos::Center, VPos::Top))))?;
        }
    }
    if n == 0 {
        let (cx, cy) = chart.backend_coord(&(0.5, (y_lo + y_hi) / 2.0));
        root.draw(&Text::new("no classes", (cx, cy), draw::text(16.0, GREY).pos(Pos::new(HPos::Center, VPos::Center))))?;
    }
    Ok(())
}
