//! FAP values → displaced feature points: the rules of docs/faps.md.
//!
//! Takes a validated neutral [`Face`], the tunable [`RigParams`] (from
//! `profiles/rig.toml`) and a [`FapVector`]; returns the 66 posed points. Every
//! displacement is linear in the FAP value and measured in the face's own units
//! (FAPU) along the face's own axes, so a tilted head animates correctly. Pure:
//! no I/O, no mesh (the fold guard is `mesh.rs`'s).

use glam::Vec2;
use serde::Deserialize;

use crate::face::{Face, LOWER_LIP, N_POINTS, Side, UPPER_LIP, side_index};
use crate::motion::fap::{Fap, FapVector, Group};

/// The rig's constants. Defaults are docs/faps.md's; `profiles/rig.toml` records the
/// tuned values and why they differ.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigParams {
    /// Brow raise of 1 moves the brow by this × BRH.
    pub k_brow: f32,
    /// Smile of v moves the corner by (v − 1) × this × MH.
    pub k_smile: f32,
    /// Inner lip value v moves the inner lip by (v − 1) × this × LIPS.
    pub k_lip: f32,
    /// Sneer of v moves its point by (v − 0.5) × this × SNS.
    pub k_sneer: f32,
    /// Jaw weights: chin 8, 9, 10; contour 7 and 11; contour 6 and 12.
    pub jaw_chin: f32,
    pub jaw_contour_near: f32,
    pub jaw_contour_far: f32,
    /// Lower lip on the jaw: mid points 61, 65; 60, 62, 64, 66; corners 59, 63.
    pub jaw_lip_mid: f32,
    pub jaw_lip_side: f32,
    pub jaw_lip_corner: f32,
    /// A smile lifts the cheek on its side by this × the corner's lift.
    pub cheek_follow: f32,
    /// Share of a corner's horizontal scaling (WIDE) that the lip mid points
    /// on its side follow. The seed moves only the corners (0).
    pub wide_follow: f32,
    /// Share of a corner's lift (SMILE) that the lip mid points on its side
    /// follow. The seed moves only the corners (0).
    pub smile_follow: f32,
    /// Share of a side inner-lip point's motion (FAPs 8–11) that the outer
    /// mid point beside it follows. The seed moves only the inner point (0).
    pub inner_follow: f32,
    /// Whether the iris points close with the lids (the seed leaves them put).
    pub iris_follow_lids: bool,
    /// How much a fully driven crease darkens the picture at its middle
    /// (linear light, 0 none … 1 black): the nasolabial folds, the
    /// glabella's lines, the forehead's lines, the crow's feet
    /// (docs/rendering.md).
    pub crease_nasolabial: f32,
    pub crease_glabella: f32,
    pub crease_forehead: f32,
    pub crease_crows_feet: f32,
}

impl Default for RigParams {
    fn default() -> Self {
        RigParams {
            k_brow: 0.5,
            k_smile: 1.0,
            k_lip: 0.5,
            k_sneer: 1.0,
            jaw_chin: 1.0,
            jaw_contour_near: 0.6,
            jaw_contour_far: 0.25,
            jaw_lip_mid: 1.0,
            jaw_lip_side: 0.75,
            jaw_lip_corner: 0.15,
            cheek_follow: 0.3,
            wide_follow: 0.0,
            smile_follow: 0.0,
            inner_follow: 0.0,
            iris_follow_lids: false,
            crease_nasolabial: 0.0,
            crease_glabella: 0.0,
            crease_forehead: 0.0,
            crease_crows_feet: 0.0,
        }
    }
}

impl RigParams {
    /// Every constant with its name, for validation.
    pub fn constants(&self) -> [(&'static str, f32); 18] {
        [
            ("k_brow", self.k_brow),
            ("k_smile", self.k_smile),
            ("k_lip", self.k_lip),
            ("k_sneer", self.k_sneer),
            ("jaw_chin", self.jaw_chin),
            ("jaw_contour_near", self.jaw_contour_near),
            ("jaw_contour_far", self.jaw_contour_far),
            ("jaw_lip_mid", self.jaw_lip_mid),
            ("jaw_lip_side", self.jaw_lip_side),
            ("jaw_lip_corner", self.jaw_lip_corner),
            ("cheek_follow", self.cheek_follow),
            ("wide_follow", self.wide_follow),
            ("smile_follow", self.smile_follow),
            ("inner_follow", self.inner_follow),
            ("crease_nasolabial", self.crease_nasolabial),
            ("crease_glabella", self.crease_glabella),
            ("crease_forehead", self.crease_forehead),
            ("crease_crows_feet", self.crease_crows_feet),
        ]
    }

    /// The creases' strengths: nasolabial, glabella, forehead, crow's feet.
    pub fn creases(&self) -> [f32; 4] {
        [
            self.crease_nasolabial,
            self.crease_glabella,
            self.crease_forehead,
            self.crease_crows_feet,
        ]
    }
}

/// docs/faps.md: the seed lists pairs of FAPs on the same 2D points (6/53, 7/54,
/// 12/59, 13/60); they act as one control. Where both differ from neutral
/// their mean is used, otherwise the one that is set.
fn paired(v: &FapVector, a: Fap, b: Fap) -> f32 {
    let (da, db) = (v.delta(a), v.delta(b));
    if da != 0.0 && db != 0.0 {
        (da + db) * 0.5
    } else {
        da + db
    }
}

/// Displacements being built up, by point ID.
struct Moves([Vec2; N_POINTS]);

impl Moves {
    fn add(&mut self, id: u8, d: Vec2) {
        self.0[id as usize - 1] += d;
    }
    fn get(&self, id: u8) -> Vec2 {
        self.0[id as usize - 1]
    }
}

/// The corner points (inner, outer) of the subject's `side` eye: its lids
/// close onto the line between them.
fn eye_corners(side: Side) -> (u8, u8) {
    match side {
        Side::Left => (33, 36),
        Side::Right => (27, 30),
    }
}

/// What every rule group reads: the neutral face, the constants, the FAP
/// values, and the face's points, units and axes.
#[derive(Clone, Copy)]
struct Rig<'a> {
    face: &'a Face,
    params: &'a RigParams,
    v: &'a FapVector,
    l: &'a crate::face::Landmarks,
    u: &'a crate::face::Fapu,
    up: Vec2,
    horizontal: Vec2,
}

/// The posed positions of the 66 points for FAP values `v`: each rule group
/// of docs/faps.md adds its displacements, in this order (the jaw's are kept
/// apart, so the lower lip rides on the jaw on top of its own motion).
pub fn pose(face: &Face, params: &RigParams, v: &FapVector) -> [Vec2; N_POINTS] {
    let l = &face.landmarks;
    let u = &face.fapu;
    let up = face.axes.up;
    let horizontal = face.axes.horizontal;
    let mut own = Moves([Vec2::ZERO; N_POINTS]);
    let mut jaw = Moves([Vec2::ZERO; N_POINTS]);

    let r = Rig {
        face,
        params,
        v,
        l,
        u,
        up,
        horizontal,
    };
    brow_raise(&r, &mut own);
    brow_squeeze(&r, &mut own);
    lids(&r, &mut own);
    irises(&r, &mut own);
    mouth_corners(&r, &mut own);
    sneer(&r, &mut own);
    inner_lips(&r, &mut own);
    unnamed_lip_points(&r, &mut own);
    close_lips(&r, &mut own);
    open_jaw(&r, &mut jaw);
    let mut out = *l.positions();
    for (i, p) in out.iter_mut().enumerate() {
        *p += own.0[i] + jaw.0[i];
    }
    round_lower_lip(&r, &mut out);
    chin_below_lip(&r, &mut out);
    out
}

/// Share of its drawn distance below the outer lower lip that each
/// chin point always keeps (docs/faps.md, "The chin stays below the lip").
pub const CHIN_GAP_KEPT: f32 = 0.25;

/// Samples per span of the outer lower lip's curve that [`chin_below_lip`]
/// checks.
const LIP_SAMPLES: usize = 8;

/// The chin stays below the lower lip: along the outer lower lip's curve
/// (59–63, the Catmull-Rom curve the mesh draws through it), wherever the
/// chin's edge (contour 7–11) under it has come closer to it, along the
/// face's up axis, than [`CHIN_GAP_KEPT`] of its drawn distance there, the
/// chin points 8–10 of that edge drop until it is that far again
/// (docs/faps.md). On a drawn chin of ordinary length no pose comes near
/// it; on a short chin a dropping or pouting lip would otherwise cross the
/// chin, or bulge below the straight edge between two chin points, and
/// fold the skin between.
fn chin_below_lip(r: &Rig, out: &mut [Vec2; N_POINTS]) {
    let Rig { l, up, horizontal, .. } = *r;
    let chain = [59u8, 60, 61, 62, 63];
    let chin = [7u8, 8, 9, 10, 11];
    let movable = |id: u8| (8..=10).contains(&id);
    // The chin edge's segment under `x` across (its ends' IDs and the share
    // along it) over `pts`.
    let under = |pts: &[Vec2; N_POINTS], x: f32| -> Option<(u8, u8, f32)> {
        chin.windows(2).find_map(|w| {
            let (xa, xb) = (
                pts[w[0] as usize - 1].dot(horizontal),
                pts[w[1] as usize - 1].dot(horizontal),
            );
            let (lo, hi) = (xa.min(xb), xa.max(xb));
            (lo <= x && x <= hi && hi > lo).then(|| (w[0], w[1], (x - xa) / (xb - xa)))
        })
    };
    let height = |pts: &[Vec2; N_POINTS], (a, b, t): (u8, u8, f32)| {
        (pts[a as usize - 1] + (pts[b as usize - 1] - pts[a as usize - 1]) * t).dot(up)
    };
    let mut drop = [0.0f32; N_POINTS];
    for k in 0..chain.len() - 1 {
        let ids = [
            chain[k.saturating_sub(1)],
            chain[k],
            chain[k + 1],
            chain[(k + 2).min(chain.len() - 1)],
        ];
        for s in 0..=LIP_SAMPLES {
            let t = s as f32 / LIP_SAMPLES as f32;
            let (n, p) = (
                crate::face::curve_point(l.positions(), ids, t),
                crate::face::curve_point(out, ids, t),
            );
            let (Some(seg0), Some(seg)) = (under(l.positions(), n.dot(horizontal)), under(out, p.dot(horizontal)))
            else {
                continue;
            };
            let (gap0, gap) = (n.dot(up) - height(l.positions(), seg0), p.dot(up) - height(out, seg));
            if gap0 <= 0.0 || gap >= CHIN_GAP_KEPT * gap0 {
                continue;
            }
            // Dropping the segment's movable ends by d lowers it here by d × w.
            let (a, b, share) = seg;
            let w = if movable(a) { 1.0 - share } else { 0.0 } + if movable(b) { share } else { 0.0 };
            if w < 0.05 {
                continue;
            }
            let need = (CHIN_GAP_KEPT * gap0 - gap) / w;
            for id in [a, b].into_iter().filter(|&id| movable(id)) {
                drop[id as usize - 1] = drop[id as usize - 1].max(need);
            }
        }
    }
    for (p, d) in out.iter_mut().zip(drop) {
        *p -= up * d;
    }
}

/// The lower lip lines (outer 59–63 through 61, inner 59–63 through 65)
/// never drop into a V under their mid point: where the mid point has
/// dropped below the corners' line by more than it was drawn, and by more
/// than the upper lip's mid point above it (53, 57) has (corners that rise
/// in a smile carry both lips alike), each side point drops at least along
/// an ellipse from corner to corner through it (docs/faps.md, "A round
/// lower lip").
fn round_lower_lip(r: &Rig, out: &mut [Vec2; N_POINTS]) {
    let Rig { l, up, .. } = *r;
    let down = -up;
    let (a, b) = (59u8, 63u8);
    let (na, nb) = (l.get(a), l.get(b));
    let across = (nb - na).normalize_or_zero();
    let span = (nb - na).dot(across).max(1e-3);
    let t_of = |id: u8| ((l.get(id) - na).dot(across) / span).clamp(0.0, 1.0);
    for (mid, above, sides) in [(61u8, 53u8, [60u8, 62]), (65, 57, [66, 64])] {
        // How far `id` lies below the corners' line, posed minus neutral.
        let drop = |id: u8, out: &[Vec2; N_POINTS]| {
            let t = t_of(id);
            let (pa, pb) = (out[a as usize - 1], out[b as usize - 1]);
            let posed = (out[id as usize - 1] - (pa + (pb - pa) * t)).dot(down);
            let neutral = (l.get(id) - (na + (nb - na) * t)).dot(down);
            posed - neutral
        };
        let d = drop(mid, out) - drop(above, out).max(0.0);
        if d <= 0.0 {
            continue;
        }
        let tm = t_of(mid).clamp(0.05, 0.95);
        for id in sides {
            let t = t_of(id);
            let s = if t < tm { (tm - t) / tm } else { (t - tm) / (1.0 - tm) };
            let want = d * (1.0 - s * s).max(0.0).sqrt();
            let have = drop(id, out);
            if have < want {
                out[id as usize - 1] += down * (want - have);
            }
        }
    }
}

fn brow_raise(r: &Rig, own: &mut Moves) {
    let Rig { params, v, u, up, .. } = *r;
    // Brow raise: its points (from the FAP table) up by v × k_brow × BRH of
    // that brow.
    for fap in Fap::in_group(Group::BrowRaise, None) {
        let info = fap.info();
        let side = side_index(info.side.expect("a brow FAP has a side"));
        let d = up * (v.delta(fap) * params.k_brow * u.brh[side]);
        for &id in info.points {
            own.add(id, d);
        }
    }
}

fn brow_squeeze(r: &Rig, own: &mut Moves) {
    let Rig {
        face, v, l, horizontal, ..
    } = *r;
    // Brow squeeze: the inner tip's distance to the midline becomes v × neutral;
    // the lower inner point moves with it.
    for (fap, tip, lower) in [(Fap::SqueezeLEyebrow, 24, 25), (Fap::SqueezeREyebrow, 19, 20)] {
        let d = horizontal * (v.delta(fap) * face.axes.across(l.get(tip)));
        own.add(tip, d);
        own.add(lower, d);
    }
}

fn lids(r: &Rig, own: &mut Moves) {
    let Rig { v, l, horizontal, .. } = *r;
    // Lids: p' = f + v (p − f), f = p projected on the eye's corner line. A lid
    // cannot close past shut, so v is clamped at 0.
    for fap in Fap::all().filter(|f| f.group().is_lid()) {
        let info = fap.info();
        let (a, b) = eye_corners(info.side.expect("a lid FAP has a side"));
        let delta = v.get(fap).max(0.0) - fap.neutral();
        let (a, b) = (l.get(a), l.get(b));
        let dir = (b - a).normalize_or(horizontal);
        for &id in info.points {
            let p = l.get(id);
            let f = a + dir * (p - a).dot(dir);
            own.add(id, (p - f) * delta);
        }
    }
}

fn irises(r: &Rig, own: &mut Moves) {
    let Rig {
        params,
        v,
        l,
        horizontal,
        ..
    } = *r;
    // Irises follow the closing lids (rig.toml `iris_follow_lids`): a shut eye
    // brings both lids onto the corner line, and an iris point left above it
    // would turn its triangles over.
    if params.iris_follow_lids {
        for (iris, top, bottom, (a, b)) in [
            (48, Fap::CloseTLEyelid, Fap::CloseBLEyelid, (33, 36)),
            (47, Fap::CloseTREyelid, Fap::CloseBREyelid, (27, 30)),
        ] {
            let v_min = v.get(top).min(v.get(bottom)).clamp(0.0, 1.0);
            let (a, b) = (l.get(a), l.get(b));
            let dir = (b - a).normalize_or(horizontal);
            let p = l.get(iris);
            let f = a + dir * (p - a).dot(dir);
            own.add(iris, (p - f) * (v_min - 1.0));
        }
    }
}

fn mouth_corners(r: &Rig, own: &mut Moves) {
    let Rig {
        face,
        params,
        v,
        l,
        u,
        up,
        horizontal,
    } = *r;
    // Mouth: corners' horizontal offset from the mouth centre scales (WIDE) and
    // the corners lift (SMILE); mid points on that side follow by a share.
    let centre = face.axes.across((l.get(57) + l.get(65)) * 0.5);
    type MouthSide = (Fap, Fap, Fap, Fap, [u8; 2], [u8; 4], u8);
    let sides: [MouthSide; 2] = [
        (
            Fap::StretchLCornerlip,
            Fap::StretchLCornerlipO,
            Fap::RaiseLCornerlip,
            Fap::RaiseLCornerlipO,
            [55, 63],
            [54, 56, 62, 64],
            50,
        ),
        (
            Fap::StretchRCornerlip,
            Fap::StretchRCornerlipO,
            Fap::RaiseRCornerlip,
            Fap::RaiseRCornerlipO,
            [51, 59],
            [52, 58, 60, 66],
            49,
        ),
    ];
    for (wide_a, wide_b, smile_a, smile_b, corners, mids, cheek) in sides {
        let wide = paired(v, wide_a, wide_b);
        let lift = up * (paired(v, smile_a, smile_b) * params.k_smile * u.mh);
        for id in corners {
            own.add(id, horizontal * (wide * (face.axes.across(l.get(id)) - centre)));
            own.add(id, lift);
        }
        for id in mids {
            own.add(
                id,
                horizontal * (params.wide_follow * wide * (face.axes.across(l.get(id)) - centre)),
            );
            own.add(id, lift * params.smile_follow);
        }
        own.add(cheek, lift * params.cheek_follow);
    }
}

fn sneer(r: &Rig, own: &mut Moves) {
    let Rig {
        params, v, l, u, up, ..
    } = *r;
    // Sneer: away from its lip's centroid by (v − 0.5) × k_sneer × SNS of that point.
    let upper_c = l.mean(UPPER_LIP);
    let lower_c = l.mean(LOWER_LIP);
    let sneers = [
        (Fap::LowerTLipRmO, 52, upper_c, 0),
        (Fap::LowerTLipLmO, 54, upper_c, 1),
        (Fap::RaiseBLipRmO, 60, lower_c, 2),
        (Fap::RaiseBLipLmO, 62, lower_c, 3),
    ];
    for (fap, id, c, k) in sneers {
        let dir = (l.get(id) - c).normalize_or(up);
        own.add(id, dir * (v.delta(fap) * params.k_sneer * u.sns[k]));
    }
}

fn inner_lips(r: &Rig, own: &mut Moves) {
    let Rig { params, v, u, up, .. } = *r;
    // Inner lips below 1: the upper moves up, the lower down, by
    // (1 − v) × k_lip × LIPS (values above 1: close_lips).
    // The outer mid point beside a side point (52 by 58, 54 by 56, 60 by 66,
    // 62 by 64) follows by `inner_follow`, so the lip keeps its thickness.
    for (fap, id, _, partner, sign) in INNER {
        let m = up * (sign * v.delta(fap).min(0.0) * params.k_lip * u.lips);
        own.add(id, m);
        if let Some(o) = partner {
            own.add(o, m * params.inner_follow);
        }
    }
}

/// The inner lip FAPs: the FAP, its point, the point facing it on the other
/// lip, the outer mid point beside it, and its sign (−1: the upper lip).
const INNER: [(Fap, u8, u8, Option<u8>, f32); 6] = [
    (Fap::LowerTMidlip, 57, 65, None, -1.0),
    (Fap::LowerTLipLm, 56, 64, Some(54), -1.0),
    (Fap::LowerTLipRm, 58, 66, Some(52), -1.0),
    (Fap::RaiseBMidlip, 65, 57, None, 1.0),
    (Fap::RaiseBLipLm, 64, 56, Some(62), 1.0),
    (Fap::RaiseBLipRm, 66, 58, Some(60), 1.0),
];

/// Inner lip values above 1 close the gap the picture draws between the
/// lips, down to the mesh's seam: each lip moves min(v − 1, 1) of its
/// half, so 2 has them meet on any face. A gap no wider than the line
/// where lips touch (LIP_CONTACT × MW) is closed already and does not move
/// (docs/faps.md). The whole lip moves, keeping its thickness: the outer
/// mid point beside each side point in full, and the outer middle (53, 61)
/// with the inner middle.
fn close_lips(r: &Rig, own: &mut Moves) {
    let Rig { face, v, up, .. } = *r;
    let seam = face.lip_seam();
    for (fap, id, facing, partner, sign) in INNER {
        let d = v.delta(fap);
        // The upper point over the lower one.
        let (upper, lower) = if sign < 0.0 { (id, facing) } else { (facing, id) };
        let Some(drawn_gap) = face.parted_gap(upper, lower).filter(|_| d > 0.0) else {
            continue;
        };
        let m = up * (sign * d.min(1.0) * 0.5 * (drawn_gap - seam));
        own.add(id, m);
        let outer = match id {
            57 => Some(53),
            65 => Some(61),
            _ => partner,
        };
        if let Some(o) = outer {
            own.add(o, m);
        }
    }
}

fn unnamed_lip_points(r: &Rig, own: &mut Moves) {
    let Rig { up, .. } = *r;
    // Outer mid points 53 and 61 follow their lip neighbours and the inner mid
    // point next to them (docs/faps.md, unnamed points).
    for (id, a, b, inner) in [(53, 52, 54, 57), (61, 60, 62, 65)] {
        let d = (own.get(a) + own.get(b)) * 0.5 + up * own.get(inner).dot(up);
        own.add(id, d);
    }
}

fn open_jaw(r: &Rig, jaw: &mut Moves) {
    let Rig { params, v, u, up, .. } = *r;
    // Jaw: the chin drops by v × MNS; the contour and the lower lip ride on
    // it (the lower lip is then rounded: round_lower_lip).
    let drop = -up * (v.delta(Fap::OpenJaw) * u.mns);
    let weights: [(&[u8], f32); 6] = [
        (&[8, 9, 10], params.jaw_chin),
        (&[7, 11], params.jaw_contour_near),
        (&[6, 12], params.jaw_contour_far),
        (&[61, 65], params.jaw_lip_mid),
        (&[60, 62, 64, 66], params.jaw_lip_side),
        (&[59, 63], params.jaw_lip_corner),
    ];
    for (ids, w) in weights {
        for &id in ids {
            jaw.add(id, drop * w);
        }
    }
}
