//! The confusion matrix as a heatmap (System B's table, drawn): a count in every cell, cells
//! shaded by their share of the true class's row, so that classes with fewer test gestures read
//! the same as the others.

use plotters::prelude::*;

use super::draw::{self, Area, DrawResult, GREY, INK, LIGHT};
use super::text::{self, HPos, Label, VPos};
use super::{FIGURE_SIZE, ResultEntry, UNKNOWN_LABEL};
use crate::Result;

/// The darkest cell colour (a full row on one cell).
const DARK: RGBColor = RGBColor(8, 48, 107);
/// The colour of an empty cell.
const PALE: RGBColor = RGBColor(247, 251, 255);
/// Up to this many rows and columns the figure is [`FIGURE_SIZE`]; beyond, it grows.
const FIXED_UP_TO: usize = 11;
/// The cell size a grown figure keeps, large enough for a two-digit count.
const GROWN_CELL: u32 = 30;

/// The pixel size of the confusion figure for a matrix of `rows` x `cols` (classes, plus one for
/// "unknown" where present): [`FIGURE_SIZE`] up to 11 of either, then larger so that every cell
/// stays 30 pixels wide.
pub fn confusion_figure_size(rows: usize, cols: usize) -> (u32, u32) {
    if rows.max(cols) <= FIXED_UP_TO {
        return FIGURE_SIZE;
    }
    let h = (250 + GROWN_CELL * rows as u32).max(FIGURE_SIZE.1);
    let w = (330 + GROWN_CELL * cols as u32).max(FIGURE_SIZE.0);
    (w, h)
}

/// The figure for one result, as PNG bytes. The confusion's shape was checked by the caller.
pub(super) fn render(r: &ResultEntry) -> Result<Vec<u8>> {
    let size = confusion_figure_size(r.confusion.len(), r.confusion.first().map_or(0, Vec::len));
    draw::render_png(size, "confusion matrix", |root| draw_matrix(root, r))
}

/// The page caption of the figure.
pub(super) fn caption(r: &ResultEntry) -> String {
    let n = r.classes.len();
    let mut s = format!(
        "Confusion matrix of {} with {}: rows are the true class, columns the recognised one; each \
         cell holds a count and is shaded by its share of the row.",
        r.features, r.classifier
    );
    if r.confusion.first().is_some_and(|row| row.len() > n) {
        s += " The last column counts gestures answered \"unknown\".";
    }
    if r.confusion.len() > n {
        s += " The last row holds test gestures of no trained class.";
    }
    s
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
    let (w, h) = root.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    draw::title(root, &title(r), 12)?;

    let n = r.classes.len();
    let rows = r.confusion.len();
    let cols = r.confusion.first().map_or(0, Vec::len);
    if rows == 0 || cols == 0 {
        return draw::empty_message(root, "no test gestures: the confusion matrix is empty");
    }
    let label = |i: usize| {
        if i < n { r.classes[i].as_str() } else { UNKNOWN_LABEL }
    };
    let row_labels: Vec<&str> = (0..rows).map(label).collect();
    let col_labels: Vec<&str> = (0..cols).map(label).collect();

    // Label size depends on the cell size and the cell size on the label margins: two passes settle.
    let (top, axis_title) = (56, draw::AXIS as i32 + 8);
    let mut label_size = draw::TICK;
    let mut layout = Layout::default();
    for _ in 0..2 {
        layout = Layout::new(&row_labels, &col_labels, label_size, (w, h), top, axis_title);
        label_size = (layout.cell as f64 * 0.62).clamp(12.0, draw::TICK);
    }
    let Layout { cell, x0, y0, row_w, col_h, rotated } = layout;

    // Cells, with a count in each.
    for (i, row) in r.confusion.iter().enumerate() {
        let total: usize = row.iter().sum();
        for (j, &count) in row.iter().enumerate() {
            let share = if total > 0 { count as f64 / total as f64 } else { 0.0 };
            let (cx, cy) = (x0 + j as i32 * cell, y0 + i as i32 * cell);
            root.draw(&Rectangle::new(
                [(cx, cy), (cx + cell, cy + cell)],
                draw::mix(PALE, DARK, share).filled(),
            ))?;
            root.draw(&Rectangle::new([(cx, cy), (cx + cell, cy + cell)], LIGHT.stroke_width(1)))?;
            let s = count.to_string();
            let color = if share > 0.45 {
                WHITE
            } else if count == 0 {
                RGBColor(165, 165, 165)
            } else {
                INK
            };
            let size = text::size_to_fit(&s, (cell - 4) as f64, (cell as f64 * 0.5).clamp(10.0, 28.0), 8.0);
            let centre = (cx + cell / 2, cy + cell / 2);
            root.draw(&Label::new(s, centre, size, color).anchor(HPos::Center, VPos::Center))?;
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
        let s = text::fit(l, label_size, row_w);
        let pos = (x0 - 8, y0 + i as i32 * cell + cell / 2);
        root.draw(&Label::new(s, pos, label_size, INK).anchor(HPos::Right, VPos::Center))?;
    }
    for (j, l) in col_labels.iter().enumerate() {
        let x = x0 + j as i32 * cell + cell / 2;
        let label = if rotated {
            Label::new(text::fit(l, label_size, col_h), (x, gy1 + 8), label_size, INK)
                .anchor(HPos::Right, VPos::Center)
                .upward()
        } else {
            let s = text::fit(l, label_size, (cell - 4) as f64);
            Label::new(s, (x, gy1 + 6), label_size, INK).anchor(HPos::Center, VPos::Top)
        };
        root.draw(&label)?;
    }
    let x_title = (x0 + (gx1 - x0) / 2, gy1 + 8 + col_h as i32 + 10);
    root.draw(&Label::new("recognised class", x_title, draw::AXIS, GREY).anchor(HPos::Center, VPos::Top))?;
    let y_title = (x0 - row_w as i32 - 22 - axis_title / 2, y0 + (gy1 - y0) / 2);
    root.draw(
        &Label::new("true class", y_title, draw::AXIS, GREY).anchor(HPos::Center, VPos::Center).upward(),
    )?;
    Ok(())
}

/// Where the grid goes: cell size, top-left corner, room for row labels (width) and column
/// labels (height), and whether column labels are turned to read upwards.
#[derive(Default)]
struct Layout {
    cell: i32,
    x0: i32,
    y0: i32,
    row_w: f64,
    col_h: f64,
    rotated: bool,
}

impl Layout {
    fn new(
        row_labels: &[&str],
        col_labels: &[&str],
        size: f64,
        (w, h): (i32, i32),
        top: i32,
        axis_title: i32,
    ) -> Layout {
        let widest = |labels: &[&str]| labels.iter().map(|l| text::width(l, size)).fold(0.0, f64::max);
        let row_w = widest(row_labels).min(180.0);
        let col_w = widest(col_labels);
        let (rows, cols) = (row_labels.len() as i32, col_labels.len() as i32);
        let left = axis_title + 22 + row_w.ceil() as i32 + 8;
        let avail_w = w - left - 20;
        let avail_h = |col_h: i32| h - top - 8 - col_h - 12 - axis_title;
        let fits = |col_h: i32| (avail_w / cols).min(avail_h(col_h) / rows).clamp(4, 120);
        // First try labels written across; turn them when a cell is too narrow for them.
        let flat_h = size.ceil() as i32 + 2;
        let flat_cell = fits(flat_h);
        let (cell, col_h, rotated) = if col_w + 8.0 <= flat_cell as f64 {
            (flat_cell, flat_h as f64, false)
        } else {
            let col_h = col_w.min(150.0);
            (fits(col_h.ceil() as i32), col_h, true)
        };
        let x0 = left + (avail_w - cell * cols) / 2;
        let y0 = top + (avail_h(col_h.ceil() as i32) - cell * rows).max(0) / 2;
        Layout { cell, x0, y0, row_w, col_h, rotated }
    }
}
