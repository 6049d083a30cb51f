//! The confusion matrix as a heatmap (System B's table, drawn): a count in every cell, cells
//! shaded by their share of the true class's row, so that classes with fewer test gestures read
//! the same as the others.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::draw::{self, Area, DrawResult, GREY, INK, LIGHT};
use super::{FIGURE_SIZE, ResultEntry, UNKNOWN_LABEL};
use crate::Result;

/// The darkest cell colour (a full row on one cell).
const DARK: RGBColor = RGBColor(8, 48, 107);
/// The colour of an empty cell.
const PALE: RGBColor = RGBColor(247, 251, 255);

/// The figure for one result, as PNG bytes. The confusion's shape was checked by the caller.
pub(super) fn render(r: &ResultEntry) -> Result<Vec<u8>> {
    draw::render_png(FIGURE_SIZE, "confusion matrix", |root| draw_matrix(root, r))
}

/// The page caption of the figure.
pub(super) fn caption(r: &ResultEntry) -> String {
    let unknown = match r.confusion.first().map(Vec::len) {
        Some(c) if c > r.classes.len() => " The last column counts gestures answered \"unknown\".",
        _ => "",
    };
    format!(
        "Confusion matrix of {} with {}: rows are the true class, columns the recognised one; \
         each cell holds a count and is shaded by its share of the row.{unknown}",
        r.features, r.classifier
    )
}

/// The figure's title: features, classifier and accuracy.
fn title(r: &ResultEntry) -> String {
    let mut t = format!("{} + {}: accuracy {}", r.features, r.classifier, percent(r.accuracy));
    if let Some(a) = r.accuracy_with_rejection {
        t += &format!(", {} with rejection", percent(a));
    }
    t
}

fn percent(x: f64) -> String {
    if x.is_finite() { format!("{:.1}%", 100.0 * x) } else { "n/a".to_string() }
}

fn draw_matrix(root: &Area, r: &ResultEntry) -> DrawResult {
    let (w, h) = (FIGURE_SIZE.0 as i32, FIGURE_SIZE.1 as i32);
    let t = title(r);
    let ts = draw::size_to_fit(root, &t, FIGURE_SIZE.0 - 24, 20.0, 12.0);
    let t = draw::fit(root, &t, &draw::text(ts, INK), FIGURE_SIZE.0 - 24);
    root.draw(&Text::new(t, (w / 2, 10), draw::text(ts, INK).pos(Pos::new(HPos::Center, VPos::Top))))?;

    let n = r.classes.len();
    let rows = r.confusion.len();
    let cols = r.confusion.first().map_or(0, Vec::len);
    if rows == 0 || cols == 0 {
        let msg = "no test gestures: the confusion matrix is empty";
        root.draw(&Text::new(msg, (w / 2, h / 2), draw::text(16.0, GREY).pos(Pos::new(HPos::Center, VPos::Center))))?;
        return Ok(());
    }
    let label = |i: usize| if i < n { r.classes[i].as_str() } else { UNKNOWN_LABEL };
    let row_labels: Vec<&str> = (0..rows).map(label).collect();
    let col_labels: Vec<&str> = (0..cols).map(label).collect();

    // Label size depends on the cell size and the cell size on the label margins: two passes settle.
    let (top, axis_title) = (48, 26);
    let mut label_size = 14.0;
    let mut layout = Layout::default();
    for _ in 0..2 {
        layout = Layout::new(root, &row_labels, &col_labels, label_size, (w, h), top, axis_title);
        label_size = (layout.cell as f64 * 0.6).clamp(9.0, 14.0);
    }
    let Layout { cell, x0, y0, row_w, col_h, rotated } = layout;
    let ls = draw::text(label_size, INK);

    // Cells, with a count in each.
    for (i, row) in r.confusion.iter().enumerate() {
        let total: usize = row.iter().sum();
        for (j, &count) in row.iter().enumerate() {
            let share = if total > 0 { count as f64 / total as f64 } else { 0.0 };
            let (cx, cy) = (x0 + j as i32 * cell, y0 + i as i32 * cell);
            let fill = draw::mix(PALE, DARK, share);
            root.draw(&Rectangle::new([(cx, cy), (cx + cell, cy + cell)], fill.filled()))?;
            root.draw(&Rectangle::new([(cx, cy), (cx + cell, cy + cell)], LIGHT.stroke_width(1)))?;
            let s = count.to_string();
            let color = if share > 0.45 { WHITE } else if count == 0 { RGBColor(160, 160, 160) } else { INK };
            let cs = draw::size_to_fit(root, &s, (cell - 4).max(1) as u32, (cell as f64 * 0.42).clamp(8.0, 24.0), 7.0);
            let centre = (cx + cell / 2, cy + cell / 2);
            root.draw(&Text::new(s, centre, draw::text(cs, color).pos(Pos::new(HPos::Center, VPos::Center))))?;
        }
    }
    // The "unknown" row and column are not classes: set them apart with a rule.
    let (gx1, gy1) = (x0 + cols as i32 * cell, y0 + rows as i32 * cell);
    if cols > n {
        let x = x0 + n as i32 * cell;
        root.draw(&PathElement::new(vec![(x, y0 - 4), (x, gy1 + 4)], INK.stroke_width(2)))?;
    }
    if rows > n {
        let y = y0 + n as i32 * cell;
        root.draw(&PathElement::new(vec![(x0 - 4, y), (gx1 + 4, y)], INK.stroke_width(2)))?;
    }

    for (i, l) in row_labels.iter().enumerate() {
        let s = draw::fit(root, l, &ls, row_w);
        let pos = (x0 - 6, y0 + i as i32 * cell + cell / 2);
        root.draw(&Text::new(s, pos, ls.clone().pos(Pos::new(HPos::Right, VPos::Center))))?;
    }
    for (j, l) in col_labels.iter().enumerate() {
        let x = x0 + j as i32 * cell + cell / 2;
        if rotated {
            let s = draw::fit(root, l, &ls, col_h);
            let style = ls.clone().transform(FontTransform::Rotate270).pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(s, (x, gy1 + 6), style))?;
        } else {
            let s = draw::fit(root, l, &ls, (cell - 4) as u32);
            root.draw(&Text::new(s, (x, gy1 + 6), ls.clone().pos(Pos::new(HPos::Center, VPos::Top))))?;
        }
    }
    let axis = draw::text(15.0, GREY);
    let x_title = (x0 + (gx1 - x0) / 2, gy1 + 6 + col_h as i32 + 8);
    root.draw(&Text::new("recognised class", x_title, axis.clone().pos(Pos::new(HPos::Center, VPos::Top))))?;
    let y_title = (x0 - row_w as i32 - 14 - axis_title / 2, y0 + (gy1 - y0) / 2);
    let style = axis.transform(FontTransform::Rotate270).pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new("true class", y_title, style))?;
    Ok(())
}

/// Where the grid goes: cell size, top-left corner, room for row labels (width) and column
/// labels (height), and whether column labels are turned to read upwards.
#[derive(Default)]
struct Layout {
    cell: i32,
    x0: i32,
    y0: i32,
    row_w: u32,
    col_h: u32,
    rotated: bool,
}

impl Layout {
    fn new(
        root: &Area,
        row_labels: &[&str],
        col_labels: &[&str],
        size: f64,
        (w, h): (i32, i32),
        top: i32,
        axis_title: i32,
    ) -> Layout {
        let style = draw::text(size, INK);
        let widest = |labels: &[&str]| labels.iter().map(|l| draw::text_width(root, l, &style)).max().unwrap_or(0);
        let row_w = widest(row_labels).min(170);
        let col_w = widest(col_labels);
        let (rows, cols) = (row_labels.len() as i32, col_labels.len() as i32);
        let left = axis_title + 14 + row_w as i32 + 6;
        let avail_w = w - left - 16;
        // First try labels written across; turn them when a cell is too narrow for them.
        let flat_h = size.ceil() as i32 + 4;
        let fits = |col_h: i32| {
            let avail_h = h - top - 6 - col_h - 8 - axis_title;
            (avail_w / cols).min(avail_h / rows).clamp(4, 90)
        };
        let flat_cell = fits(flat_h);
        let (cell, col_h, rotated) = if col_w as i32 + 6 <= flat_cell {
            (flat_cell, flat_h as u32, false)
        } else {
            let col_h = col_w.min(130);
            (fits(col_h as i32), col_h, true)
        };
        let used_w = cell * cols;
        let x0 = left + (avail_w - used_w) / 2;
        let avail_h = h - top - 6 - col_h as i32 - 8 - axis_title;
        let y0 = top + (avail_h - cell * rows).max(0) / 2;
        Layout { cell, x0, y0, row_w, col_h, rotated }
    }
}
