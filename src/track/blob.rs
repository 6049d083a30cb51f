//! Connected regions of a binary mask, and the one that is the hand.

/// One 8-connected region of a mask.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blob {
    /// Label in the label image (1-based).
    pub label: u32,
    /// Pixels in the region.
    pub area: usize,
    /// Inclusive bounding box, in pixels: `[x0, y0, x1, y1]`.
    pub bbox: [usize; 4],
    /// True when the region touches the left, right or bottom edge of the image: an arm
    /// reaching into an egocentric view enters from there.
    pub touches_edge: bool,
}

/// Labels 8-connected regions of nonzero `mask` pixels, with its buffers kept between calls.
#[derive(Clone, Debug, Default)]
pub struct Labeller {
    labels: Vec<u32>,
    stack: Vec<usize>,
    blobs: Vec<Blob>,
}

impl Labeller {
    /// Labels `mask` (`w * h`, nonzero = set) and returns its regions, in label order.
    pub fn label(&mut self, mask: &[u8], w: usize, h: usize) -> &[Blob] {
        self.labels.clear();
        self.labels.resize(w * h, 0);
        self.blobs.clear();
        for start in 0..w * h {
            if mask[start] == 0 || self.labels[start] != 0 {
                continue;
            }
            let label = self.blobs.len() as u32 + 1;
            let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
            let mut area = 0;
            self.labels[start] = label;
            self.stack.push(start);
            while let Some(k) = self.stack.pop() {
                let (x, y) = (k % w, k / w);
                area += 1;
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
                for ny in y.saturating_sub(1)..(y + 2).min(h) {
                    for nx in x.saturating_sub(1)..(x + 2).min(w) {
                        let n = ny * w + nx;
                        if mask[n] != 0 && self.labels[n] == 0 {
                            self.labels[n] = label;
                            self.stack.push(n);
                        }
                    }
                }
            }
            let touches_edge = x0 == 0 || y1 + 1 == h || x1 + 1 == w;
            self.blobs.push(Blob { label, area, bbox: [x0, y0, x1, y1], touches_edge });
        }
        &self.blobs
    }

    /// The label image of the last [`Labeller::label`] call (0 = background).
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// The regions of the last call.
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }
}

/// The hand among `blobs`: the largest by area, an edge-touching region counting `edge_bonus`
/// times its area; `None` when none reaches `min_area` pixels.
pub fn choose_hand(blobs: &[Blob], min_area: usize, edge_bonus: f64) -> Option<Blob> {
    blobs
        .iter()
        .filter(|b| b.area >= min_area.max(1))
        .max_by(|a, b| score(a, edge_bonus).total_cmp(&score(b, edge_bonus)))
        .copied()
}

fn score(b: &Blob, edge_bonus: f64) -> f64 {
    b.area as f64 * if b.touches_edge { edge_bonus } else { 1.0 }
}

/// Outline of the region `label` by Moore-neighbour tracing, clockwise in image coordinates
/// from its first pixel in row-major order; at most `max_points` points (evenly thinned).
pub fn outline(labels: &[u32], w: usize, h: usize, label: u32, max_points: usize) -> Vec<[usize; 2]> {
    let Some(start) = labels.iter().position(|&l| l == label) else {
        return Vec::new();
    };
    let inside = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && labels[y as usize * w + x as usize] == label
    };
    // The 8 neighbours clockwise (y down), starting west.
    const DIRS: [(i64, i64); 8] = [(-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1)];
    let s = ((start % w) as i64, (start / w) as i64);
    let mut pts = vec![[s.0 as usize, s.1 as usize]];
    let (mut cur, mut back) = (s, 0usize); // we arrived from the west (nothing set before start)
    let limit = 4 * w * h + 8;
    for _ in 0..limit {
        let mut next = None;
        for k in 1..=8 {
            let d = (back + k) % 8;
            let p = (cur.0 + DIRS[d].0, cur.1 + DIRS[d].1);
            if inside(p.0, p.1) {
                next = Some((p, d));
                break;
            }
        }
        let Some((p, d)) = next else { break }; // a single pixel
        // The search for the next pixel starts from the neighbour before the one we came from.
        back = (d + 4) % 8;
        // Jacob's stopping criterion, simplified: back at the start pixel.
        if p == s {
            break;
        }
        pts.push([p.0 as usize, p.1 as usize]);
        cur = p;
    }
    if pts.len() > max_points.max(1) {
        let n = pts.len();
        let m = max_points.max(1);
        pts = (0..m).map(|i| pts[i * n / m]).collect();
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_regions_and_the_hand() {
        #[rustfmt::skip]
        let mask = [
            1, 1, 0, 0, 0,
            0, 1, 0, 0, 0,
            0, 0, 0, 1, 0,
            0, 0, 1, 1, 1,
        ];
        let mut l = Labeller::default();
        let blobs = l.label(&mask, 5, 4).to_vec();
        assert_eq!(blobs.len(), 2);
        assert_eq!((blobs[0].area, blobs[0].bbox), (3, [0, 0, 1, 1]));
        assert_eq!((blobs[1].area, blobs[1].bbox, blobs[1].touches_edge), (4, [2, 2, 4, 3], true));
        assert_eq!(choose_hand(&blobs, 1, 1.0).unwrap().label, 2);
        assert!(choose_hand(&blobs, 5, 1.0).is_none());
        // Diagonal neighbours join.
        let diag = [1, 0, 0, 1];
        assert_eq!(l.label(&diag, 2, 2).len(), 1);
    }

    #[test]
    fn outline_of_a_square_is_its_border() {
        let (w, h) = (6, 6);
        let mut mask = vec![0u8; w * h];
        for y in 1..5 {
            for x in 1..5 {
                mask[y * w + x] = 1;
            }
        }
        let mut l = Labeller::default();
        l.label(&mask, w, h);
        let o = outline(l.labels(), w, h, 1, 1000);
        assert_eq!(o.len(), 12);
        assert!(o.iter().all(|p| p[0] == 1 || p[0] == 4 || p[1] == 1 || p[1] == 4));
        assert_eq!(outline(l.labels(), w, h, 1, 4).len(), 4);
        assert!(outline(l.labels(), w, h, 7, 10).is_empty());
    }
}
