//! Performers: the people who sign in the synthetic videos. Each has body proportions, a place and
//! size in the frame, and skin, hair and clothing tones, all drawn from one seed and an index, so
//! that "performer 2" is the same person in every gesture and every sample.

use rand::Rng;

use super::seeded_rng;
use super::skeleton::ArmLengths;

/// An RGB colour, 8 bits a channel.
pub type Rgb = [u8; 3];

/// One performer's body and appearance. Lengths are in metres; positions are fractions of the
/// frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Performer {
    /// The index this performer was made from (0-based).
    pub index: usize,
    /// Half the distance between the shoulder joints.
    pub shoulder_half_width: f64,
    /// Arm segment lengths (both arms alike).
    pub arm: ArmLengths,
    /// Head width and height.
    pub head_size: (f64, f64),
    /// Neck length, shoulder line to chin.
    pub neck: f64,
    /// Thickness of the upper arm (sleeve) and forearm.
    pub limb_width: (f64, f64),
    /// Horizontal offset of the body's centre from the frame's centre, as a fraction of the width.
    pub offset_x: f64,
    /// Vertical offset of the shoulder line from its default row, as a fraction of the height.
    pub offset_y: f64,
    /// Size in the frame relative to the default framing (1 = default).
    pub scale: f64,
    /// Skin tone.
    pub skin: Rgb,
    /// Hair colour.
    pub hair: Rgb,
    /// Shirt colour (torso and sleeves).
    pub clothing: Rgb,
    /// The backdrop behind this performer (dark).
    pub background: Rgb,
}

impl Performer {
    /// Performer number `index` of the dataset made from `seed`. Deterministic: the same pair
    /// always gives the same person.
    pub fn new(seed: u64, index: usize) -> Performer {
        let mut rng = seeded_rng(seed, &["performer"], &[index as u64]);
        let mut u = |lo: f64, hi: f64| rng.random_range(lo..=hi);
        let size = u(0.93, 1.07); // overall build, so that long arms go with broad shoulders
        let shoulder_half_width = 0.19 * size * u(0.95, 1.05);
        let arm = ArmLengths {
            upper: 0.30 * size * u(0.96, 1.04),
            forearm: 0.26 * size * u(0.96, 1.04),
            hand: 0.185 * size * u(0.95, 1.05),
        };
        let head_size = (0.16 * u(0.94, 1.06), 0.225 * u(0.94, 1.06));
        let neck = 0.10 * u(0.85, 1.15);
        let limb_width = (0.10 * size * u(0.9, 1.1), 0.072 * size * u(0.92, 1.08));
        let offset_x = u(-0.06, 0.06);
        let offset_y = u(-0.03, 0.03);
        let scale = u(0.92, 1.04);
        // Skin between a light and a deep brown, the range of Indian complexions.
        let s = u(0.0, 1.0);
        let skin = mix([226, 180, 142], [104, 66, 44], s);
        let hair = mix([18, 14, 12], [60, 42, 30], u(0.0, 1.0));
        // A shirt of any hue, lighter than the backdrop and clearly lighter or darker than the
        // skin, so that arms in front of the chest stay visible in gray frames.
        let mut clothing = hsv(u(0.0, 360.0), u(0.25, 0.7), u(0.3, 0.8));
        for _ in 0..32 {
            if (luma(clothing) - luma(skin)).abs() >= 40.0 && luma(clothing) >= 55.0 {
                break;
            }
            clothing = hsv(u(0.0, 360.0), u(0.25, 0.7), u(0.3, 0.8));
        }
        let bg = u(0.04, 0.12);
        let background = hsv(u(180.0, 260.0), u(0.0, 0.35), bg);
        Performer {
            index,
            shoulder_half_width,
            arm,
            head_size,
            neck,
            limb_width,
            offset_x,
            offset_y,
            scale,
            skin,
            hair,
            clothing,
            background,
        }
    }
}

/// BT.601 luma of a colour.
pub fn luma(c: Rgb) -> f64 {
    0.299 * c[0] as f64 + 0.587 * c[1] as f64 + 0.114 * c[2] as f64
}

fn mix(a: Rgb, b: Rgb, s: f64) -> Rgb {
    let m = |i: usize| (a[i] as f64 + (b[i] as f64 - a[i] as f64) * s).round().clamp(0.0, 255.0) as u8;
    [m(0), m(1), m(2)]
}

/// HSV (hue in degrees, saturation and value in [0, 1]) to 8-bit RGB.
fn hsv(h: f64, s: f64, v: f64) -> Rgb {
    let c = v * s;
    let hp = (h.rem_euclid(360.0)) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |t: f64| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    [q(r), q(g), q(b)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_distinct() {
        assert_eq!(Performer::new(7, 1), Performer::new(7, 1));
        assert_ne!(Performer::new(7, 1), Performer::new(7, 2));
        assert_ne!(Performer::new(7, 1), Performer::new(8, 1));
        for i in 0..50 {
            let p = Performer::new(3, i);
            assert!((luma(p.clothing) - luma(p.skin)).abs() >= 40.0, "performer {i}");
        }
    }

    #[test]
    fn hsv_primaries() {
        assert_eq!(hsv(0.0, 1.0, 1.0), [255, 0, 0]);
        assert_eq!(hsv(120.0, 1.0, 1.0), [0, 255, 0]);
        assert_eq!(hsv(240.0, 1.0, 1.0), [0, 0, 255]);
        assert_eq!(hsv(77.0, 0.0, 0.5), [128, 128, 128]);
    }
}
