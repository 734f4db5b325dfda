//! The detector's output decoded: MediaPipe's short-range SSD anchors, its
//! box and six keypoints per anchor, and weighted non-maximum suppression
//! (the detector's own post-processing, as its graph configures it).

use glam::Vec2;

use super::crop::Square;
use super::nets::DETECTOR_SIDE;

/// A face the detector saw, in picture pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    pub score: f32,
    pub centre: Vec2,
    /// The longer side of its box.
    pub size: f32,
    /// Right eye, left eye (the subject's: the right eye is on the image's
    /// left in an upright picture), nose tip, mouth centre, right and left
    /// ear tragion.
    pub keys: [Vec2; 6],
}

/// Below this a detection is dropped (MediaPipe's own threshold).
pub const MIN_SCORE: f32 = 0.5;
/// Detections overlapping more than this are one face.
const MERGE_IOU: f32 = 0.3;

/// The 896 anchor centres, in [0, 1] of the input: a 16×16 grid with two
/// anchors a cell (stride 8), then an 8×8 grid with six (strides 16, three
/// layers merged), as MediaPipe's SsdAnchorsCalculator lays them out.
fn anchors() -> Vec<Vec2> {
    let mut out = Vec::with_capacity(896);
    for (grid, per_cell) in [(16usize, 2usize), (8, 6)] {
        for y in 0..grid {
            for x in 0..grid {
                let c = Vec2::new((x as f32 + 0.5) / grid as f32, (y as f32 + 0.5) / grid as f32);
                out.extend(std::iter::repeat_n(c, per_cell));
            }
        }
    }
    out
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x.clamp(-100.0, 100.0)).exp())
}

/// The detections of one view (`view` is the square the 128×128 input was
/// cut from), in picture pixels.
pub fn decode(view: &Square, boxes: &[f32], logits: &[f32]) -> Vec<Detection> {
    let scale = DETECTOR_SIDE as f32;
    let mut out = Vec::new();
    for (i, anchor) in anchors().into_iter().enumerate() {
        let score = sigmoid(logits[i]);
        if score < MIN_SCORE {
            continue;
        }
        let r = &boxes[i * 16..i * 16 + 16];
        let at = |dx: f32, dy: f32| {
            let p = anchor + Vec2::new(dx, dy) / scale;
            view.to_image(p.x, p.y)
        };
        let size = (r[2].abs().max(r[3].abs()) / scale) * view.side;
        out.push(Detection {
            score,
            centre: at(r[0], r[1]),
            size,
            keys: std::array::from_fn(|k| at(r[4 + 2 * k], r[5 + 2 * k])),
        });
    }
    out
}

/// Overlap of two detections' boxes (as squares on their centres).
pub fn iou(a: Vec2, sa: f32, b: Vec2, sb: f32) -> f32 {
    let overlap = |ca: f32, cb: f32| {
        let lo = (ca - sa / 2.0).max(cb - sb / 2.0);
        let hi = (ca + sa / 2.0).min(cb + sb / 2.0);
        (hi - lo).max(0.0)
    };
    let inter = overlap(a.x, b.x) * overlap(a.y, b.y);
    inter / (sa * sa + sb * sb - inter).max(f32::MIN_POSITIVE)
}

/// Whether two detections see the face the same way up: their eye
/// keypoints point within 45° of each other. A view turned against the
/// face can see it upside down (eyes where the mouth is); averaging that
/// with an upright view would give a crop at neither angle.
fn same_way_up(a: &Detection, b: &Detection) -> bool {
    let (u, v) = (a.keys[1] - a.keys[0], b.keys[1] - b.keys[0]);
    u.dot(v) > std::f32::consts::FRAC_1_SQRT_2 * u.length() * v.length()
}

/// Weighted non-maximum suppression (of detections the same way up): the best detection of each cluster of
/// overlapping ones, its box and keypoints the score-weighted mean of the
/// cluster's. Order: best score first; ties by position, so the result does
/// not depend on the order the views were scanned in.
pub fn merge(mut dets: Vec<Detection>) -> Vec<Detection> {
    dets.sort_by(|a, b| {
        b.score
            .total_cmp(&a.score)
            .then(a.centre.x.total_cmp(&b.centre.x))
            .then(a.centre.y.total_cmp(&b.centre.y))
    });
    let mut out = Vec::new();
    let mut used = vec![false; dets.len()];
    for i in 0..dets.len() {
        if used[i] {
            continue;
        }
        let (mut w, mut centre, mut size, mut keys) = (0.0, Vec2::ZERO, 0.0, [Vec2::ZERO; 6]);
        for j in i..dets.len() {
            if used[j]
                || iou(dets[i].centre, dets[i].size, dets[j].centre, dets[j].size) <= MERGE_IOU
                || !same_way_up(&dets[i], &dets[j])
            {
                continue;
            }
            used[j] = true;
            let d = &dets[j];
            w += d.score;
            centre += d.centre * d.score;
            size += d.size * d.score;
            for (k, key) in keys.iter_mut().enumerate() {
                *key += d.keys[k] * d.score;
            }
        }
        out.push(Detection {
            score: dets[i].score,
            centre: centre / w,
            size: size / w,
            keys: keys.map(|k| k / w),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchors_are_the_detectors_896_in_order() {
        let a = anchors();
        assert_eq!(a.len(), 896);
        assert_eq!(a[0], Vec2::new(0.5 / 16.0, 0.5 / 16.0));
        assert_eq!(a[1], a[0]);
        assert_eq!(a[2], Vec2::new(1.5 / 16.0, 0.5 / 16.0));
        assert_eq!(a[512], Vec2::new(0.5 / 8.0, 0.5 / 8.0));
        assert_eq!(a[517], a[512]);
        assert_eq!(a[518], Vec2::new(1.5 / 8.0, 0.5 / 8.0));
        assert_eq!(a[895], Vec2::new(7.5 / 8.0, 7.5 / 8.0));
    }

    #[test]
    fn overlapping_detections_merge_weighted_and_others_stay() {
        let d = |score: f32, x: f32| Detection {
            score,
            centre: Vec2::new(x, 50.0),
            size: 20.0,
            keys: std::array::from_fn(|k| Vec2::new(x + k as f32, 40.0)),
        };
        let merged = merge(vec![d(0.6, 12.0), d(0.9, 10.0), d(0.7, 100.0)]);
        assert_eq!(merged.len(), 2);
        assert_eq!(merged[0].score, 0.9);
        let x = (0.9 * 10.0 + 0.6 * 12.0) / 1.5;
        assert!((merged[0].centre.x - x).abs() < 1e-4, "{}", merged[0].centre.x);
        assert_eq!(merged[1].centre.x, 100.0);
        // One seen the other way up (eyes swapped) stays apart.
        let mut flipped = d(0.8, 11.0);
        flipped.keys.swap(0, 1);
        assert_eq!(merge(vec![d(0.9, 10.0), flipped]).len(), 2);
    }
}
