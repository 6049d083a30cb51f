//! Per-sample variation: how one repetition of a sign differs from the next (timing, amplitude,
//! tremor, body sway), and the recording conditions of that repetition (lighting gain, gradient,
//! flicker, sensor noise). Everything comes from one ChaCha stream seeded from
//! (seed, gesture, performer, sample).

use rand::Rng;

use super::seeded_rng;
use crate::lexicon::{ArmPose, Gesture, Keyframe};

/// How one sample of a gesture varies. All fields are public so that a caller can inspect a
/// sample or build a variation by hand (e.g. [`SampleVariation::neutral`] for a clean render).
#[derive(Clone, Debug, PartialEq)]
pub struct SampleVariation {
    /// Multiplies the gesture's nominal duration (above 1 = slower).
    pub duration_factor: f64,
    /// Rest-pose hold before the sign starts (seconds).
    pub lead_in_s: f64,
    /// Rest-pose hold after the sign ends (seconds).
    pub lead_out_s: f64,
    /// Interior keyframe times move by up to this fraction of their shortest neighbouring gap.
    pub time_jitter: f64,
    /// Seed of the keyframe-time jitter.
    pub timing_seed: u64,
    /// Scales each arm's excursion from the rest pose: `[left, right]`, about 0.9..1.1.
    pub amplitude: [f64; 2],
    /// Tremor amplitude (degrees) on every joint angle.
    pub tremor_deg: f64,
    /// Tremor frequency (Hz), physiological tremor is 4-12 Hz.
    pub tremor_hz: f64,
    /// Tremor phases, one per arm and angle (`[left pitch, roll, yaw, elbow, wrist, right ...]`).
    pub tremor_phase: [f64; 10],
    /// Body sway amplitude, as a fraction of the frame width.
    pub sway: f64,
    /// Body sway frequency (Hz) and phase (radians).
    pub sway_hz: f64,
    /// Phase of the sway.
    pub sway_phase: f64,
    /// Overall illumination gain (1 = as drawn).
    pub gain: f64,
    /// Illumination gradient across the frame: relative gain change from the centre to the right
    /// edge and to the bottom edge (e.g. 0.2 = 20% brighter at the right edge).
    pub gradient: (f64, f64),
    /// Flicker: relative amplitude of a slow gain oscillation, its frequency (Hz) and phase.
    pub flicker: (f64, f64, f64),
    /// Frame-to-frame random gain jitter (relative, uniform +-).
    pub flicker_jitter: f64,
    /// Sensor noise: standard deviation in 8-bit levels at the clip's native size.
    pub noise_sigma: f64,
    /// Seed of the per-frame noise and gain jitter.
    pub noise_seed: u64,
}

impl SampleVariation {
    /// The variation of sample `sample` of `gesture` by performer `performer` in the dataset made
    /// from `seed`.
    pub fn new(seed: u64, gesture: &str, performer: usize, sample: usize) -> SampleVariation {
        let mut rng = seeded_rng(seed, &["sample", gesture], &[performer as u64, sample as u64]);
        let mut u = |lo: f64, hi: f64| rng.random_range(lo..=hi);
        let duration_factor = u(0.8, 1.2);
        let lead_in_s = u(0.1, 0.45);
        let lead_out_s = u(0.1, 0.45);
        let time_jitter = u(0.0, 0.3);
        let amplitude = [u(0.9, 1.1), u(0.9, 1.1)];
        let tremor_deg = u(0.2, 1.0);
        let tremor_hz = u(4.0, 9.0);
        let mut tremor_phase = [0.0; 10];
        for p in &mut tremor_phase {
            *p = u(0.0, std::f64::consts::TAU);
        }
        let sway = u(0.0, 0.006);
        let sway_hz = u(0.2, 0.5);
        let sway_phase = u(0.0, std::f64::consts::TAU);
        let gain = u(0.7, 1.3);
        let gradient = (u(-0.25, 0.25), u(-0.2, 0.2));
        let flicker = (u(0.0, 0.06), u(0.5, 3.0), u(0.0, std::f64::consts::TAU));
        let flicker_jitter = u(0.0, 0.02);
        let noise_sigma = u(1.0, 4.0);
        let timing_seed = rng.random();
        let noise_seed = rng.random();
        SampleVariation {
            duration_factor,
            lead_in_s,
            lead_out_s,
            time_jitter,
            timing_seed,
            amplitude,
            tremor_deg,
            tremor_hz,
            tremor_phase,
            sway,
            sway_hz,
            sway_phase,
            gain,
            gradient,
            flicker,
            flicker_jitter,
            noise_sigma,
            noise_seed,
        }
    }

    /// No variation at all: nominal timing with short holds, no tremor, even light, no noise.
    pub fn neutral() -> SampleVariation {
        SampleVariation {
            duration_factor: 1.0,
            lead_in_s: 0.2,
            lead_out_s: 0.2,
            time_jitter: 0.0,
            timing_seed: 0,
            amplitude: [1.0, 1.0],
            tremor_deg: 0.0,
            tremor_hz: 6.0,
            tremor_phase: [0.0; 10],
            sway: 0.0,
            sway_hz: 0.3,
            sway_phase: 0.0,
            gain: 1.0,
            gradient: (0.0, 0.0),
            flicker: (0.0, 1.0, 0.0),
            flicker_jitter: 0.0,
            noise_sigma: 0.0,
            noise_seed: 0,
        }
    }

    /// Checks that every field is finite and in a usable range.
    pub fn validate(&self) -> crate::Result<()> {
        let checks: [(&str, f64, f64, f64); 10] = [
            ("duration_factor", self.duration_factor, 0.1, 10.0),
            ("lead_in_s", self.lead_in_s, 0.0, 60.0),
            ("lead_out_s", self.lead_out_s, 0.0, 60.0),
            ("time_jitter", self.time_jitter, 0.0, 0.45),
            ("amplitude[0]", self.amplitude[0], 0.0, 2.0),
            ("amplitude[1]", self.amplitude[1], 0.0, 2.0),
            ("tremor_deg", self.tremor_deg, 0.0, 20.0),
            ("gain", self.gain, 0.0, 10.0),
            ("noise_sigma", self.noise_sigma, 0.0, 128.0),
            ("sway", self.sway, 0.0, 0.2),
        ];
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(crate::Error::config(format!(
                    "sample variation: {name} = {v} must be in [{lo}, {hi}]"
                )));
            }
        }
        let rest = [
            self.tremor_hz,
            self.sway_hz,
            self.sway_phase,
            self.gradient.0,
            self.gradient.1,
            self.flicker.0,
            self.flicker.1,
            self.flicker.2,
            self.flicker_jitter,
        ];
        if rest.iter().chain(self.tremor_phase.iter()).any(|v| !v.is_finite()) {
            return Err(crate::Error::config(
                "sample variation: a tremor, sway or light value is not finite",
            ));
        }
        Ok(())
    }

    /// The gesture as this sample performs it: keyframe times jittered (order kept, ends fixed)
    /// and each arm's excursion from rest scaled by its amplitude, clamped to the joint ranges.
    pub fn apply(&self, gesture: &Gesture) -> Gesture {
        let mut rng = seeded_rng(self.timing_seed, &["timing"], &[]);
        let orig: Vec<f64> = gesture.keyframes.iter().map(|k| k.t).collect();
        let n = orig.len();
        let keyframes = gesture
            .keyframes
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let r: f64 = rng.random_range(-1.0..=1.0);
                // Each interior key moves by at most `time_jitter` (< 0.5) of its shorter gap,
                // so neighbours can never swap.
                let t = if i > 0 && i + 1 < n {
                    let gap = (orig[i] - orig[i - 1]).min(orig[i + 1] - orig[i]);
                    orig[i] + r * self.time_jitter * gap
                } else {
                    k.t
                };
                Keyframe {
                    t,
                    left: scale_pose(&k.left, self.amplitude[0]),
                    right: scale_pose(&k.right, self.amplitude[1]),
                }
            })
            .collect();
        Gesture { keyframes, ..gesture.clone() }
    }

    /// Tremor offsets (degrees) for `[left 5 angles, right 5 angles]` at time `t_s` seconds.
    pub fn tremor(&self, t_s: f64) -> [f64; 10] {
        let mut out = [0.0; 10];
        let w = std::f64::consts::TAU * self.tremor_hz * t_s;
        for (k, o) in out.iter_mut().enumerate() {
            // Two incommensurate components so that the tremor does not look like a clean sine.
            let ph = self.tremor_phase[k];
            *o = self.tremor_deg * (0.7 * (w + ph).sin() + 0.3 * (1.618 * w + 2.0 * ph).sin());
        }
        out
    }
}

fn scale_pose(p: &ArmPose, a: f64) -> ArmPose {
    let rest = ArmPose::REST.angles();
    let mut v = p.angles();
    for (x, r) in v.iter_mut().zip(rest) {
        *x = r + a * (*x - r);
    }
    ArmPose::from_angles(v, p.hand).clamped()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lexicon::Lexicon;

    #[test]
    fn deterministic_and_valid() {
        let a = SampleVariation::new(3, "ABOVE", 1, 4);
        assert_eq!(a, SampleVariation::new(3, "ABOVE", 1, 4));
        assert_ne!(a, SampleVariation::new(3, "ABOVE", 1, 5));
        assert_ne!(a, SampleVariation::new(3, "BELOW", 1, 4));
        assert_ne!(a, SampleVariation::new(3, "ABOVE", 2, 4));
        a.validate().unwrap();
        SampleVariation::neutral().validate().unwrap();
        let mut bad = SampleVariation::neutral();
        bad.gain = f64::NAN;
        assert!(bad.validate().unwrap_err().to_string().contains("gain"));
    }

    #[test]
    fn applied_gestures_stay_valid() {
        let lex = Lexicon::builtin();
        for g in &lex.gestures {
            for s in 0..20 {
                let v = SampleVariation::new(11, &g.name, s % 3, s);
                let a = v.apply(g);
                // Ends stay at rest, order is kept, angles stay in range.
                a.validate().unwrap();
            }
        }
    }
}
