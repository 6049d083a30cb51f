use super::*;
use crate::track::body::{BodyHand, POSE_LANDMARKS};

/// Every part but the face and elbow at weight 1, so that columns read as measured.
fn plain(frames: usize) -> SignFeature {
    let weights =
        SignWeights { position: 1.0, orientation: 1.0, fingers: 0.0, reach: 0.0, ..SignWeights::default() };
    SignFeature { frames, weights, ..SignFeature::default() }
}

/// A hand of 21 landmarks about `wrist` (pixels), fingers up, `spread` apart.
fn hand(wrist: [f32; 2], size: f32, spread: f32) -> BodyHand {
    let mut landmarks = vec![wrist];
    for finger in 0..5 {
        for joint in 1..=4 {
            let x = wrist[0] + (finger as f32 - 2.0) * spread * size;
            landmarks.push([x, wrist[1] - size * (0.6 + 0.3 * joint as f32)]);
        }
    }
    // The middle finger's base is landmark 9: `size` above the wrist.
    landmarks[9] = [wrist[0], wrist[1] - size];
    BodyHand { landmarks, world: Vec::new(), score: 1.0 }
}

/// A signer facing the camera, shoulders `width` apart about `mid`, right wrist at `right` and
/// the left one resting low, in body units; the right hand found, the left when `left_hand`.
fn frame(mid: [f32; 2], width: f32, right: [f32; 2], left_hand: bool) -> BodyFrame {
    let at = |p: [f32; 2]| [mid[0] + p[0] * width, mid[1] + p[1] * width];
    let mut pose = vec![at([0.0, 0.0]); POSE_LANDMARKS];
    pose[pose::NOSE] = at([0.0, -0.8]);
    // The signer's right shoulder is on the image's left.
    pose[pose::RIGHT_SHOULDER] = at([-0.5, 0.0]);
    pose[pose::LEFT_SHOULDER] = at([0.5, 0.0]);
    pose[pose::RIGHT_ELBOW] = at([-0.7, 0.8]);
    pose[pose::LEFT_ELBOW] = at([0.7, 0.8]);
    pose[pose::RIGHT_WRIST] = at(right);
    pose[pose::LEFT_WRIST] = at([0.6, 1.6]);
    BodyFrame {
        pose,
        right: Some(hand(at(right), 0.4 * width, 0.1)),
        left: left_hand.then(|| hand(at([0.6, 1.6]), 0.4 * width, 0.2)),
        ..BodyFrame::default()
    }
}

/// A right-handed sign: the right hand rises from the chest to the face.
fn clip(mid: [f32; 2], width: f32, left_hand: bool) -> Vec<BodyFrame> {
    (0..10).map(|i| frame(mid, width, [-0.3, 1.0 - 0.15 * i as f32], left_hand)).collect()
}

fn mirrored(frames: &[BodyFrame]) -> Vec<BodyFrame> {
    let flip = |p: &[f32; 2]| [1000.0 - p[0], p[1]];
    frames
        .iter()
        .map(|f| {
            let mut pose: Vec<[f32; 2]> = f.pose.iter().map(flip).collect();
            for (a, b) in [(11, 12), (13, 14), (15, 16)] {
                pose.swap(a, b);
            }
            let hand = |h: &Option<BodyHand>| {
                h.as_ref().map(|h| BodyHand {
                    landmarks: h.landmarks.iter().map(flip).collect(),
                    world: h.world.iter().map(|p| [-p[0], p[1], p[2]]).collect(),
                    ..h.clone()
                })
            };
            BodyFrame { pose, left: hand(&f.right), right: hand(&f.left), ..f.clone() }
        })
        .collect()
}

fn close(a: &Sequence, b: &Sequence) {
    assert_eq!((a.len(), a.dim()), (b.len(), b.dim()));
    for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
        assert!((x - y).abs() < 1e-4, "{x} vs {y}");
    }
}

#[test]
fn rows_are_invariant_to_where_and_how_large_the_signer_is() {
    let f = plain(7);
    let a = f.apply(&clip([480.0, 300.0], 200.0, true)).unwrap();
    let b = f.apply(&clip([100.0, 50.0], 55.0, true)).unwrap();
    assert_eq!((a.len(), a.dim()), (7, f.dim()));
    assert_eq!(f.dim(), 2 * (1 + 2 + 3 + 40 + 2));
    close(&a, &b);
    assert!(a.as_slice().iter().all(|v| v.is_finite()));
    // The right hand rises: its y (column 2 of the dominant hand's values) falls, and its
    // motion's y is negative.
    assert!(a.rows().map(|r| r[2]).collect::<Vec<_>>().windows(2).all(|w| w[1] < w[0]));
    assert!(a.rows().all(|r| r[1 + 2 + 3 + 40 + 1] < 0.0));
}

#[test]
fn a_left_handed_clip_reads_as_its_right_handed_mirror() {
    let f = plain(5);
    let right = clip([480.0, 300.0], 200.0, true);
    let left = mirrored(&right);
    close(&f.apply(&right).unwrap(), &f.apply(&left).unwrap());
    // Without mirroring the two differ: the signing hand's x changes sign.
    let plain = SignFeature { mirror: false, ..f.clone() };
    let (a, b) = (plain.apply(&right).unwrap(), plain.apply(&left).unwrap());
    assert!((a.row(0)[1] + b.row(0)[48 + 1]).abs() < 1e-4, "{} {}", a.row(0)[1], b.row(0)[48 + 1]);
}

#[test]
fn an_absent_hand_is_a_flag_and_neutral_values() {
    let f = plain(4);
    let s = f.apply(&clip([480.0, 300.0], 200.0, false)).unwrap();
    let half = f.dim() / 2;
    for r in s.rows() {
        assert_eq!(r[0], 1.0, "the signing hand is there");
        assert_eq!(r[half], 0.0, "the other is not");
        // Its position is the pose's wrist, put on the rest line (0.85) from below it;
        // orientation and shape are zeros.
        assert!((r[half + 1] - 0.6).abs() < 1e-6 && (r[half + 2] - 0.85).abs() < 1e-6);
        assert!(r[half + 3..half + 46].iter().all(|v| *v == 0.0));
    }
}

#[test]
fn a_resting_hand_reads_as_absent_and_the_clip_is_cut_to_the_sign() {
    let f = plain(4);
    // The left hand found but in the lap reads as the left hand not found.
    close(
        &f.apply(&clip([480.0, 300.0], 200.0, true)).unwrap(),
        &f.apply(&clip([480.0, 300.0], 200.0, false)).unwrap(),
    );
    // Rest frames before and after the sign (the right hand down, not found) are cut away.
    let mut framed = vec![frame([480.0, 300.0], 200.0, [-0.4, 1.2], false); 3];
    framed.iter_mut().for_each(|f| f.right = None);
    let mut long = framed.clone();
    long.extend(clip([480.0, 300.0], 200.0, false));
    long.extend(framed);
    close(&f.apply(&long).unwrap(), &f.apply(&clip([480.0, 300.0], 200.0, false)).unwrap());
    let untrimmed = SignFeature { trim: false, ..f.clone() }.apply(&long).unwrap();
    assert_eq!(untrimmed.row(0)[0], 0.0, "without the cut the first row has no signing hand");
}

#[test]
fn frames_without_shoulders_are_dropped_and_none_is_an_error() {
    let f = SignFeature::default();
    let mut frames = clip([480.0, 300.0], 200.0, true);
    let mut flat = frames[3].clone();
    flat.pose[pose::LEFT_SHOULDER] = flat.pose[pose::RIGHT_SHOULDER];
    frames.insert(3, flat.clone());
    frames.insert(0, BodyFrame::default());
    let s = f.apply(&frames).unwrap();
    close(&s, &f.apply(&clip([480.0, 300.0], 200.0, true)).unwrap());
    let err = f.apply(&[flat, BodyFrame::default()]).unwrap_err().to_string();
    assert!(err.contains("shoulders"), "{err}");
}

#[test]
fn weights_scale_and_drop_parts_and_are_checked() {
    let only = SignWeights {
        presence: 0.0,
        position: 2.0,
        orientation: 0.0,
        shape: 0.0,
        motion: 0.0,
        fingers: 0.0,
        reach: 0.0,
        ..SignWeights::default()
    };
    let f = SignFeature { frames: 3, weights: only, ..SignFeature::default() };
    assert_eq!(f.dim(), 4);
    let s = f.apply(&clip([0.0, 0.0], 10.0, true)).unwrap();
    assert!((s.row(0)[0] - 2.0 * -0.3).abs() < 1e-5, "{}", s.row(0)[0]);
    let bad = SignWeights { shape: f64::NAN, ..SignWeights::default() };
    assert!(SignFeature { weights: bad, ..SignFeature::default() }.validate().is_err());
    assert!(SignFeature { frames: 0, ..SignFeature::default() }.validate().is_err());
    assert_eq!(
        SignFeature::default().dim(),
        2 * (1 + 2 + 40 + 2 + 24 + 2),
        "the default leaves orientation and heading out"
    );
    let d: SignFeature = serde_json::from_str(r#"{"frames": 16}"#).unwrap();
    assert_eq!(d, SignFeature { frames: 16, ..SignFeature::default() });
    // A model file written before the heading and the reach has a full weights object without
    // them: they read as 0, so its templates keep their width.
    let old = r#"{"weights": {"presence": 1, "position": 3, "face": 0, "elbow": 0, "orientation": 0,
        "shape": 1, "motion": 1, "fingers": 10}}"#;
    let old: SignFeature = serde_json::from_str(old).unwrap();
    assert_eq!((old.weights.heading, old.weights.reach), (0.0, 0.0));
    assert_eq!(old.dim(), 2 * (1 + 2 + 40 + 2 + 24));
}

#[test]
fn the_finger_measures_come_from_world_landmarks_and_are_zero_without_them() {
    let only = SignWeights {
        presence: 0.0,
        position: 0.0,
        orientation: 0.0,
        shape: 0.0,
        motion: 0.0,
        fingers: 1.0,
        reach: 0.0,
        ..SignWeights::default()
    };
    let f = SignFeature { frames: 3, weights: only, ..SignFeature::default() };
    assert_eq!(f.dim(), 48);
    // Keypoint-like frames (no world landmarks): zeros.
    let flat = clip([480.0, 300.0], 200.0, true);
    assert!(f.apply(&flat).unwrap().as_slice().iter().all(|&v| v == 0.0));
    // The same hands with world landmarks (a flat open hand in metres): the signing hand's
    // 24 measures are read, finite and not all zero.
    let s = f.apply(&with_world(&flat)).unwrap();
    assert!(s.as_slice().iter().all(|v| v.is_finite()));
    assert!(s.row(0)[..24].iter().any(|&v| v != 0.0), "{:?}", &s.row(0)[..24]);
}

/// The same clip with world landmarks: each hand flat in the image plane, in metres.
fn with_world(frames: &[BodyFrame]) -> Vec<BodyFrame> {
    let mut out = frames.to_vec();
    for b in &mut out {
        for h in [b.left.as_mut(), b.right.as_mut()].into_iter().flatten() {
            h.world = h.landmarks.iter().map(|p| [p[0] / 1000.0, p[1] / 1000.0, 0.0]).collect();
        }
    }
    out
}

#[test]
fn heading_and_reach_read_the_hand_in_3d_and_the_fingertips_to_the_nose() {
    let only = SignWeights {
        presence: 0.0,
        position: 0.0,
        shape: 0.0,
        motion: 0.0,
        fingers: 0.0,
        heading: 1.0,
        reach: 1.0,
        ..SignWeights::default()
    };
    let f = SignFeature { frames: 3, weights: only, ..SignFeature::default() };
    assert_eq!(f.dim(), 2 * (6 + 2));
    let flat = clip([480.0, 300.0], 200.0, true);
    let s = f.apply(&with_world(&flat)).unwrap();
    let r = s.row(0);
    // Fingers up in the image plane: the heading is straight up (y down) and the palm's normal
    // is along z.
    assert!(r[0].abs() < 1e-9 && (r[1] + 1.0).abs() < 1e-9 && r[2].abs() < 1e-9, "{r:?}");
    assert!(r[3].abs() < 1e-9 && r[4].abs() < 1e-9 && (r[5].abs() - 1.0).abs() < 1e-9, "{r:?}");
    // The fingertips' mean lies 1.8 hand sizes (0.4 shoulder widths) above the wrist, which is
    // at (-0.3, 0.7) in the first frame above the rest line; the nose is at (0, -0.8).
    assert!((r[6] + 0.3).abs() < 1e-4 && (r[7] - (0.7 - 0.72 + 0.8)).abs() < 1e-4, "{r:?}");
    // Without world landmarks the heading is zeros, the reach is still read.
    let k = f.apply(&flat).unwrap();
    assert!(k.row(0)[..6].iter().all(|&v| v == 0.0) && (k.row(0)[6] - r[6]).abs() < 1e-12);
    // A left-handed signer reads as the right-handed one, the palm's normal included.
    close(&s, &f.apply(&mirrored(&with_world(&flat))).unwrap());
}
