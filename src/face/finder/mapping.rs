//! MediaPipe's 468 mesh points to mien's 66 (docs/points.md) and to iBUG's
//! 68 (for `.pts` files).
//!
//! The chains below are the contours of the mesh's own published topology
//! (`models/face_mesh_connections.py`, from the same wheel as the models):
//! each is a path through one of its edge sets, in the order named.
//! `tests/finder.rs` checks every chain against that file, and every table
//! entry's place along its chain. "Right" is the subject's right (on the
//! image's left in an upright, unmirrored picture), as in both the mesh's
//! and mien's naming.

use glam::Vec2;

use crate::face::{Landmarks, N_POINTS};

pub const RIGHT_EYE_OUTER: usize = 33;
pub const LEFT_EYE_OUTER: usize = 263;
pub const UPPER_LIP_INNER_MIDDLE: usize = 13;
pub const LOWER_LIP_INNER_MIDDLE: usize = 14;
/// The chin tip (the lowest point of FACEMESH_FACE_OVAL on a frontal face).
pub const CHIN: usize = 152;
/// The top of the forehead (the highest point of FACEMESH_FACE_OVAL).
pub const FOREHEAD: usize = 10;

/// A named chain: the edge set of face_mesh_connections.py it runs along,
/// and its points in order.
pub struct Chain {
    pub name: &'static str,
    pub edges: &'static str,
    pub points: &'static [usize],
}

pub const RIGHT_EYE_UPPER: Chain = Chain {
    name: "right upper lid, outer to inner corner",
    edges: "FACEMESH_RIGHT_EYE",
    points: &[33, 246, 161, 160, 159, 158, 157, 173, 133],
};
pub const RIGHT_EYE_LOWER: Chain = Chain {
    name: "right lower lid, outer to inner corner",
    edges: "FACEMESH_RIGHT_EYE",
    points: &[33, 7, 163, 144, 145, 153, 154, 155, 133],
};
pub const LEFT_EYE_UPPER: Chain = Chain {
    name: "left upper lid, outer to inner corner",
    edges: "FACEMESH_LEFT_EYE",
    points: &[263, 466, 388, 387, 386, 385, 384, 398, 362],
};
pub const LEFT_EYE_LOWER: Chain = Chain {
    name: "left lower lid, outer to inner corner",
    edges: "FACEMESH_LEFT_EYE",
    points: &[263, 249, 390, 373, 374, 380, 381, 382, 362],
};
pub const RIGHT_BROW_UPPER: Chain = Chain {
    name: "right brow's upper edge, outer to inner",
    edges: "FACEMESH_RIGHT_EYEBROW",
    points: &[70, 63, 105, 66, 107],
};
pub const RIGHT_BROW_LOWER: Chain = Chain {
    name: "right brow's lower edge, outer to inner",
    edges: "FACEMESH_RIGHT_EYEBROW",
    points: &[46, 53, 52, 65, 55],
};
pub const LEFT_BROW_UPPER: Chain = Chain {
    name: "left brow's upper edge, outer to inner",
    edges: "FACEMESH_LEFT_EYEBROW",
    points: &[300, 293, 334, 296, 336],
};
pub const LEFT_BROW_LOWER: Chain = Chain {
    name: "left brow's lower edge, outer to inner",
    edges: "FACEMESH_LEFT_EYEBROW",
    points: &[276, 283, 282, 295, 285],
};
pub const UPPER_LIP_OUTER: Chain = Chain {
    name: "upper lip's outer edge, right corner to left",
    edges: "FACEMESH_LIPS",
    points: &[61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291],
};
pub const LOWER_LIP_OUTER: Chain = Chain {
    name: "lower lip's outer edge, right corner to left",
    edges: "FACEMESH_LIPS",
    points: &[61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291],
};
pub const UPPER_LIP_INNER: Chain = Chain {
    name: "upper lip's inner edge, right corner to left",
    edges: "FACEMESH_LIPS",
    points: &[78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308],
};
pub const LOWER_LIP_INNER: Chain = Chain {
    name: "lower lip's inner edge, right corner to left",
    edges: "FACEMESH_LIPS",
    points: &[78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308],
};
pub const NOSE_RIDGE: Chain = Chain {
    name: "nose ridge, root (between the eyes) to tip",
    edges: "FACEMESH_NOSE",
    points: &[168, 6, 197, 195, 5, 4, 1],
};
pub const NOSE_BASE: Chain = Chain {
    name: "nose base, right nostril wing to left",
    edges: "FACEMESH_NOSE",
    points: &[98, 97, 2, 326, 327],
};
pub const FACE_OVAL: Chain = Chain {
    name: "face oval, forehead top over the subject's left to the chin and back",
    edges: "FACEMESH_FACE_OVAL",
    points: &[
        10, 338, 297, 332, 284, 251, 389, 356, 454, 323, 361, 288, 397, 365, 379, 378, 400, 377, 152, 148, 176, 149,
        150, 136, 172, 58, 132, 93, 234, 127, 162, 21, 54, 103, 67, 109, 10,
    ],
};

pub const CHAINS: [&Chain; 15] = [
    &RIGHT_EYE_UPPER,
    &RIGHT_EYE_LOWER,
    &LEFT_EYE_UPPER,
    &LEFT_EYE_LOWER,
    &RIGHT_BROW_UPPER,
    &RIGHT_BROW_LOWER,
    &LEFT_BROW_UPPER,
    &LEFT_BROW_LOWER,
    &UPPER_LIP_OUTER,
    &LOWER_LIP_OUTER,
    &UPPER_LIP_INNER,
    &LOWER_LIP_INNER,
    &NOSE_RIDGE,
    &NOSE_BASE,
    &FACE_OVAL,
];

/// mien points that are one mesh point: (FDP ID, mesh index). Where
/// mien's iBUG import (docs/points.md) gives an FDP point from an iBUG
/// point, this is the mesh point [`IBUG_DIRECT`] gives that iBUG point, so a
/// face's `auto` points and its imported `.pts` points agree.
pub const FDP_DIRECT: [(u8, usize); 43] = [
    (1, FOREHEAD),
    (18, 105),
    (19, 107),
    (20, 55),
    (21, 52),
    (23, 334),
    (24, 336),
    (25, 285),
    (26, 282),
    (27, 33),
    (28, 159),
    (29, 157),
    (30, 133),
    (31, 153),
    (32, 144),
    (33, 362),
    (34, 384),
    (35, 386),
    (36, 263),
    (37, 373),
    (38, 380),
    (39, 168),
    (40, 5),
    (41, 4),
    (42, 98),
    (43, 97),
    (44, 2),
    (45, 326),
    (46, 327),
    (51, 61),
    (52, 37),
    (53, 0),
    (54, 267),
    (55, 291),
    (56, 312),
    (57, 13),
    (58, 82),
    (60, 84),
    (61, 17),
    (62, 314),
    (64, 317),
    (65, 14),
    (66, 87),
];

/// The lower lip's corners are the upper lip's (FDP ID, the ID it equals).
pub const FDP_SHARED: [(u8, u8); 2] = [(59, 51), (63, 55)];

/// The brow tips (the mean of the two edges' outer ends) and the cheeks
/// (the mesh's points on the cheek below the eye, beside the nose wing).
pub const FDP_BROW_TIPS: [(u8, usize, usize); 2] = [(17, 70, 46), (22, 300, 276)];
pub const FDP_CHEEKS: [(u8, usize); 2] = [(49, 205), (50, 425)];

/// Runs of FDP IDs in the order docs/points.md gives them, the chain they
/// lie on, and whether they run along it (true) or against it.
pub const FDP_ORDER: [(&[u8], &Chain, bool); 14] = [
    (&[27, 28, 29, 30], &RIGHT_EYE_UPPER, true),
    (&[30, 31, 32, 27], &RIGHT_EYE_LOWER, false),
    (&[33, 34, 35, 36], &LEFT_EYE_UPPER, false),
    (&[36, 37, 38, 33], &LEFT_EYE_LOWER, true),
    (&[18, 19], &RIGHT_BROW_UPPER, true),
    (&[21, 20], &RIGHT_BROW_LOWER, true),
    (&[23, 24], &LEFT_BROW_UPPER, true),
    (&[26, 25], &LEFT_BROW_LOWER, true),
    (&[51, 52, 53, 54, 55], &UPPER_LIP_OUTER, true),
    (&[59, 60, 61, 62, 63], &LOWER_LIP_OUTER, true),
    (&[58, 57, 56], &UPPER_LIP_INNER, true),
    (&[66, 65, 64], &LOWER_LIP_INNER, true),
    (&[39, 40, 41], &NOSE_RIDGE, true),
    (&[42, 43, 44, 45, 46], &NOSE_BASE, true),
];

/// iBUG 68 (0-based) from single mesh points; the jaw (0–16) is the
/// visible outline, resampled. Each point is the mesh point on the iBUG
/// point's own contour nearest to where dlib's 68-point predictor puts it
/// on the two reference photos (tests/photos/): dlib's brow line runs along
/// the mesh's lower brow edge, its lid points sit at the lids' middles.
pub const IBUG_DIRECT: [(usize, usize); 51] = [
    (17, 46),
    (18, 53),
    (19, 52),
    (20, 65),
    (21, 55),
    (22, 285),
    (23, 295),
    (24, 282),
    (25, 283),
    (26, 276),
    (27, 168),
    (28, 197),
    (29, 5),
    (30, 4),
    (31, 98),
    (32, 97),
    (33, 2),
    (34, 326),
    (35, 327),
    (36, 33),
    (37, 159),
    (38, 157),
    (39, 133),
    (40, 153),
    (41, 144),
    (42, 362),
    (43, 384),
    (44, 386),
    (45, 263),
    (46, 373),
    (47, 380),
    (48, 61),
    (49, 39),
    (50, 37),
    (51, 0),
    (52, 267),
    (53, 269),
    (54, 291),
    (55, 405),
    (56, 314),
    (57, 17),
    (58, 84),
    (59, 181),
    (60, 78),
    (61, 82),
    (62, 13),
    (63, 312),
    (64, 308),
    (65, 317),
    (66, 14),
    (67, 87),
];

/// Runs of iBUG points in their layout's order, the chain they lie on, and
/// whether they run along it.
pub const IBUG_ORDER: [(&[usize], &Chain, bool); 12] = [
    (&[17, 18, 19, 20, 21], &RIGHT_BROW_LOWER, true),
    (&[26, 25, 24, 23, 22], &LEFT_BROW_LOWER, true),
    (&[27, 28, 29, 30], &NOSE_RIDGE, true),
    (&[31, 32, 33, 34, 35], &NOSE_BASE, true),
    (&[36, 37, 38, 39], &RIGHT_EYE_UPPER, true),
    (&[39, 40, 41, 36], &RIGHT_EYE_LOWER, false),
    (&[42, 43, 44, 45], &LEFT_EYE_UPPER, false),
    (&[45, 46, 47, 42], &LEFT_EYE_LOWER, true),
    (&[48, 49, 50, 51, 52, 53, 54], &UPPER_LIP_OUTER, true),
    (&[54, 55, 56, 57, 58, 59, 48], &LOWER_LIP_OUTER, false),
    (&[60, 61, 62, 63, 64], &UPPER_LIP_INNER, true),
    (&[64, 65, 66, 67, 60], &LOWER_LIP_INNER, false),
];

/// The face's own frame on the mesh: x along the outer eye corners (right
/// to left eye), y toward the chin.
fn frame(mesh: &[Vec2]) -> (Vec2, Vec2) {
    let ex = (mesh[LEFT_EYE_OUTER] - mesh[RIGHT_EYE_OUTER]).normalize_or(Vec2::X);
    (ex, Vec2::new(-ex.y, ex.x))
}

/// Convex hull (Andrew's monotone chain), counter-clockwise in a y-up view.
fn hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut p: Vec<Vec2> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut h: Vec<Vec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// How far below the eye line the visible outline starts and ends (the
/// temples of mien's contour, iBUG's 0 and 16), as a fraction of the eye
/// line's distance to the chin.
const TEMPLE_LEVEL: f32 = 0.05;

/// The visible outline of the lower face, from the right temple down to the
/// chin and up to the left temple: the part of the mesh's convex outline
/// (its silhouette, so a turned face's hidden side is not used) below the
/// temple level. Returns the outline (picture pixels) and the index in it of
/// the chin.
pub fn jaw_outline(mesh: &[Vec2]) -> (Vec<Vec2>, usize) {
    let (ex, ey) = frame(mesh);
    let to = |p: Vec2| Vec2::new(p.dot(ex), p.dot(ey));
    let from = |q: Vec2| ex * q.x + ey * q.y;
    let local: Vec<Vec2> = mesh.iter().map(|&p| to(p)).collect();
    let eye_y = (local[RIGHT_EYE_OUTER].y + local[LEFT_EYE_OUTER].y) / 2.0;
    let level = eye_y + TEMPLE_LEVEL * (local[CHIN].y - eye_y);
    let h = hull(&local);
    let n = h.len();
    let below: Vec<bool> = h.iter().map(|q| q.y > level).collect();
    // On a convex outline the points below the level are one run; find
    // where it starts (below, its predecessor not).
    let Some(start) = (0..n).find(|&i| below[i] && !below[(i + n - 1) % n]) else {
        // Cannot happen with a real mesh: the oval's lower half instead.
        let line: Vec<Vec2> = FACE_OVAL.points[8..=28].iter().rev().map(|&k| mesh[k]).collect();
        return (line, 10);
    };
    let cut = |a: Vec2, b: Vec2| a + (b - a) * ((level - a.y) / (b.y - a.y));
    let mut line = vec![cut(h[(start + n - 1) % n], h[start])];
    let mut i = start;
    while below[i] && line.len() <= n {
        line.push(h[i]);
        i = (i + 1) % n;
    }
    line.push(cut(h[(i + n - 1) % n], h[i]));
    if line[0].x > line[line.len() - 1].x {
        line.reverse();
    }
    // The chin: the outline's point nearest the mesh's chin.
    let chin = local[CHIN];
    let mut best = (f32::MAX, 1, chin);
    for k in 0..line.len() - 1 {
        let (a, b) = (line[k], line[k + 1]);
        let t = ((chin - a).dot(b - a) / (b - a).length_squared().max(1e-12)).clamp(0.0, 1.0);
        let q = a + (b - a) * t;
        if q.distance(chin) < best.0 {
            best = (q.distance(chin), k + 1, q);
        }
    }
    line.insert(best.1, best.2);
    (line.into_iter().map(from).collect(), best.1)
}

/// mien's 66 points. Only the irises (each eye's centroid; this mesh has
/// no iris points) are marked derived: every other point is a mesh point, a
/// mean of two, or on the mesh's visible outline.
pub fn to_fdp(mesh: &[Vec2]) -> Landmarks {
    let mut l = Landmarks::new([Vec2::ZERO; N_POINTS], [false; N_POINTS]);
    let (outline, chin) = jaw_outline(mesh);
    for (k, q) in crate::face::ibug::resample(&outline[..=chin], 8)
        .into_iter()
        .enumerate()
    {
        l.set(2 + k as u8, q);
    }
    for (k, q) in crate::face::ibug::resample(&outline[chin..], 8).into_iter().enumerate() {
        l.set(9 + k as u8, q);
    }
    for (id, k) in FDP_DIRECT.into_iter().chain(FDP_CHEEKS) {
        l.set(id, mesh[k]);
    }
    for (id, a, b) in FDP_BROW_TIPS {
        l.set(id, (mesh[a] + mesh[b]) / 2.0);
    }
    for (id, same_as) in FDP_SHARED {
        l.set(id, l.get(same_as));
    }
    let eye = |a: &Chain, b: &Chain| {
        let pts: Vec<Vec2> = a
            .points
            .iter()
            .chain(b.points[1..b.points.len() - 1].iter())
            .map(|&k| mesh[k])
            .collect();
        pts.iter().copied().sum::<Vec2>() / pts.len() as f32
    };
    l.set(47, eye(&RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER));
    l.set(48, eye(&LEFT_EYE_UPPER, &LEFT_EYE_LOWER));
    let mut derived = [false; N_POINTS];
    derived[46] = true;
    derived[47] = true;
    Landmarks::new(*l.positions(), derived)
}

/// iBUG's 68 points (0-based order of the 300-W layout).
pub fn to_ibug(mesh: &[Vec2]) -> [Vec2; 68] {
    let mut p = [Vec2::ZERO; 68];
    let (outline, chin) = jaw_outline(mesh);
    let right = crate::face::ibug::resample(&outline[..=chin], 9);
    let left = crate::face::ibug::resample(&outline[chin..], 9);
    p[..9].copy_from_slice(&right);
    p[8..17].copy_from_slice(&left);
    for (i, k) in IBUG_DIRECT {
        p[i] = mesh[k];
    }
    p
}
