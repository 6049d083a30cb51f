//! The fingertip of a hand region and how many fingertips it seems to have.
//!
//! In an egocentric pointing gesture the arm enters from below and the pointing finger is the
//! highest part of the hand, so the fingertip is the mean of the region's topmost pixels (this beat
//! "farthest from where the arm enters" on real videos). Whether the hand points at all is read
//! from the region's upper profile (the top-most row in each column): one pointing finger makes one
//! prominent peak, an open hand or several fingers make several.

use super::blob::Blob;

/// The mean `(x, y)` of the pixels of `blob` in its top `depth` rows (at least one row), in pixel
/// units of the label image (pixel centres at integer coordinates).
pub fn topmost(labels: &[u32], w: usize, blob: &Blob, depth: usize) -> [f64; 2] {
    let [x0, y0, x1, y1] = blob.bbox;
    let (mut sx, mut sy, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for y in y0..=(y0 + depth.max(1) - 1).min(y1) {
        for x in x0..=x1 {
            if labels[y * w + x] == blob.label {
                sx += x as f64;
                sy += y as f64;
                n += 1.0;
            }
        }
    }
    // The top row always holds a pixel of the region, so n >= 1.
    [sx / n.max(1.0), sy / n.max(1.0)]
}

/// Fills `profile` with the height of `blob`'s upper edge above its bounding box's bottom, one
/// value per column of the box (0 where a column holds none of it).
pub fn upper_profile(labels: &[u32], w: usize, blob: &Blob, profile: &mut Vec<usize>) {
    let [x0, y0, x1, y1] = blob.bbox;
    profile.clear();
    for x in x0..=x1 {
        let top = (y0..=y1).find(|&y| labels[y * w + x] == blob.label);
        profile.push(top.map_or(0, |y| y1 + 1 - y));
    }
}

/// Number of peaks of `profile` whose topographic prominence is at least `prominence`: how far
/// one must descend from the peak before climbing to anything higher (or reaching the profile's
/// ends, which count as height 0).
pub fn count_peaks(profile: &[usize], prominence: usize) -> usize {
    let n = profile.len();
    let mut count = 0;
    let mut i = 0;
    while i < n {
        let v = profile[i];
        // A plateau [i, j) of equal heights is one candidate peak.
        let mut j = i + 1;
        while j < n && profile[j] == v {
            j += 1;
        }
        let left_lower = i == 0 || profile[i - 1] < v;
        let right_lower = j == n || profile[j] < v;
        if v > 0 && left_lower && right_lower {
            // Ties are broken to the left: an equal height on the left counts as higher, so that
            // of two equal peaks only one is prominent through the other.
            let base = |range: &mut dyn Iterator<Item = usize>, tie_higher: bool| {
                let mut low = v;
                for k in range {
                    if profile[k] > v || (tie_higher && profile[k] == v) {
                        return low;
                    }
                    low = low.min(profile[k]);
                }
                0 // reached an end: it counts as ground level
            };
            let left = base(&mut (0..i).rev(), true);
            let right = base(&mut (j..n), false);
            if v - left.max(right) >= prominence.max(1) {
                count += 1;
            }
        }
        i = j;
    }
    count
}

/// Width of `blob` (columns holding any of its pixels) within the `depth` rows below its top: a
/// single finger is narrow there, an open hand wide.
pub fn tip_width(labels: &[u32], w: usize, blob: &Blob, depth: usize) -> usize {
    let [x0, y0, x1, y1] = blob.bbox;
    let y_end = (y0 + depth.max(1) - 1).min(y1);
    (x0..=x1).filter(|&x| (y0..=y_end).any(|y| labels[y * w + x] == blob.label)).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_by_prominence() {
        // One finger on a broad hand.
        assert_eq!(count_peaks(&[0, 3, 3, 4, 9, 9, 4, 3, 0], 3), 1);
        // Three spread fingers.
        assert_eq!(count_peaks(&[2, 8, 2, 9, 2, 8, 2], 3), 3);
        // A small bump on a shoulder is not prominent.
        assert_eq!(count_peaks(&[2, 8, 7, 8, 2], 3), 1);
        assert_eq!(count_peaks(&[], 3), 0);
        assert_eq!(count_peaks(&[5], 3), 1);
    }

    #[test]
    fn tip_of_a_pointing_shape() {
        // A 1-wide finger at column 2 over a 5-wide palm.
        #[rustfmt::skip]
        let labels = [
            0, 0, 1, 0, 0,
            0, 0, 1, 0, 0,
            1, 1, 1, 1, 1,
            1, 1, 1, 1, 1,
        ];
        let blob = Blob { label: 1, area: 12, bbox: [0, 0, 4, 3], touches_edge: true };
        assert_eq!(topmost(&labels, 5, &blob, 1), [2.0, 0.0]);
        assert_eq!(topmost(&labels, 5, &blob, 2), [2.0, 0.5]);
        let mut p = Vec::new();
        upper_profile(&labels, 5, &blob, &mut p);
        assert_eq!(p, vec![2, 2, 4, 2, 2]);
        assert_eq!(count_peaks(&p, 2), 1);
        assert_eq!(tip_width(&labels, 5, &blob, 2), 1);
        assert_eq!(tip_width(&labels, 5, &blob, 3), 5);
    }
}
