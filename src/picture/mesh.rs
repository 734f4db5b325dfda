//! The triangle mesh: a constrained Delaunay triangulation (spade) of the neutral
//! feature points plus fixed anchors, built once per face and reused for every
//! pose; and the fold-over guard.
//!
//! Anchors sit on the image border and on a ring around the face; they never
//! move, so hair and background stay still (docs/rendering.md). The lip lines and the
//! eyelids are densified with points on a Catmull-Rom curve through their
//! feature points, so warped lips and lids bend smoothly instead of kinking at
//! each feature point; a curve point moves as the same curve through the posed
//! points (linear in them, so poses still blend linearly). Constraint edges
//! follow the lips, eyes, brows and the face outline so that no triangle
//! straddles a feature's edge.
//!
//! Points that coincide on a closed mouth (lip corners 51/59, 55/63, inner
//! lines 56–58/64–66) are nudged [`SEAM`] px apart along the face's up axis in
//! the mesh, so the mouth can open; vertices move by the *displacement* of
//! their points, so the nudge never shows and neutral stays the identity.

use glam::Vec2;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::face::{Face, N_POINTS};

pub use crate::face::SEAM;

/// Intermediate curve points per span between two feature points.
const LIP_SUBDIV: usize = 5;
const LID_SUBDIV: usize = 2;

/// What a mesh vertex follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VertexKind {
    /// A feature point (its ID).
    Feature(u8),
    /// A point at parameter `t` on the Catmull-Rom span p1–p2 of the
    /// feature points `[p0, p1, p2, p3]` (p0 or p3 may repeat an end: see
    /// [`curve_point`]).
    Curve([u8; 4], f32),
    /// The lash band above an upper lid: `offset` from lid vertex `of`,
    /// moving with it (translated, not stretched), and squeezed toward it
    /// only as far as the brow point `brow` comes closer than it was.
    Follows { of: u32, brow: u8, offset: Vec2 },
    /// Fixed: image border or the ring around the face.
    Anchor,
}

#[derive(Debug, Clone)]
pub struct Mesh {
    /// Neutral vertex positions (with the seam nudges).
    pub(crate) vertices: Vec<Vec2>,
    pub(crate) kinds: Vec<VertexKind>,
    /// The neutral feature points the displacements are measured from.
    neutral: [Vec2; N_POINTS],
    /// Vertex chains of the inner lip lines, corner to corner: upper from 51
    /// to 55, lower from 59 to 63. The mouth cavity lies between them.
    pub(crate) upper_inner: Vec<u32>,
    pub(crate) lower_inner: Vec<u32>,
    /// Per eye, the vertex chains of its upper and lower lid line, corner
    /// to corner (the upper first to last, the lower back).
    pub(crate) eyes: [(Vec<u32>, Vec<u32>); 2],
    /// The outer lower lip line's vertex chain, corner to corner.
    outer_lower: Vec<u32>,
    /// Per vertex, the feature points its position depends on (bit id − 1).
    deps: Vec<u128>,
    /// The face's up axis (a unit vector).
    up: Vec2,
    /// Triangles as vertex indices, ordered so that [`signed_area`] is
    /// positive on the neutral mesh.
    pub(crate) triangles: Vec<[u32; 3]>,
}

/// Read-only views: a mesh comes only from [`Mesh::build`], so its
/// triangles, kinds and inner-lip chains always agree with its vertices.
impl Mesh {
    /// Neutral vertex positions, one per mesh vertex.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }
    /// What each vertex is (a feature point, a curve point, an anchor).
    pub fn kinds(&self) -> &[VertexKind] {
        &self.kinds
    }
    /// Triangles as vertex indices, counter-clockwise on the neutral mesh.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
    /// Vertex chains of the inner lip lines (upper 51→55, lower 59→63).
    pub fn inner_lips(&self) -> (&[u32], &[u32]) {
        (&self.upper_inner, &self.lower_inner)
    }
    /// Per eye, the vertex chains of its upper lid line (corner to corner)
    /// and its lower one (back).
    pub fn eyes(&self) -> &[(Vec<u32>, Vec<u32>); 2] {
        &self.eyes
    }
}

/// A vertex for spade that carries its index into `Mesh::vertices` (spade's own
/// handles shift when a duplicate is skipped).
#[derive(Debug, Clone, Copy)]
struct V {
    p: Point2<f64>,
    index: u32,
}

impl HasPosition for V {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

/// Twice the signed area of triangle abc: positive when a→b→c turns
/// clockwise on screen (counter-clockwise in y-up maths).
pub fn signed_area(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    (b - a).perp_dot(c - a)
}

pub use crate::face::{catmull_rom, curve_point};

/// Lines densified with curve points, as feature-point chains, and how many
/// points each span gets. The lip chains run corner to corner.
const CURVES: [(&[u8], usize); 7] = [
    (&[51, 58, 57, 56, 55], LIP_SUBDIV),
    (&[59, 66, 65, 64, 63], LIP_SUBDIV),
    (&[27, 28, 29, 30], LID_SUBDIV),
    (&[30, 31, 32, 27], LID_SUBDIV),
    (&[33, 34, 35, 36], LID_SUBDIV),
    (&[36, 37, 38, 33], LID_SUBDIV),
    (&[59, 60, 61, 62, 63], LIP_SUBDIV),
];

/// The outer upper lip line, closed brow outlines and the open face contour,
/// constrained as drawn.
const PLAIN_OUTLINES: [(&[u8], bool); 4] = [
    (&[51, 52, 53, 54, 55], false),
    (&[17, 18, 19, 20, 21], true),
    (&[22, 23, 24, 25, 26], true),
    (&[2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16], false),
];

/// Pairs that may coincide on a closed mouth: (upper, lower).
const SEAM_PAIRS: [(u8, u8); 5] = [(51, 59), (55, 63), (56, 64), (57, 65), (58, 66)];

impl Mesh {
    /// Triangulates `face`'s neutral points with curve points and anchors.
    pub fn build(face: &Face) -> Mesh {
        let neutral = *face.landmarks.positions();
        let placed = nudged_seams(face);
        let (mut vertices, mut kinds, mut chains) = with_curves(&placed);
        // Chains 2–5: each eye's two lid lines; the upper one is the one
        // higher up the face.
        let height =
            |c: &[u32]| c.iter().map(|&i| vertices[i as usize].dot(face.axes.up)).sum::<f32>() / c.len() as f32;
        let eye = |a: usize, b: usize| {
            let (ca, cb) = (&chains[a], &chains[b]);
            if height(ca) >= height(cb) {
                (ca.clone(), cb.clone())
            } else {
                (cb.iter().rev().copied().collect(), ca.iter().rev().copied().collect())
            }
        };
        let eyes = [eye(2, 3), eye(4, 5)];
        for (upper, _) in &eyes {
            chains.push(lash_band(face, upper, &mut vertices, &mut kinds));
        }
        add_anchors(face, &mut vertices, &mut kinds);
        let triangles = triangulate(&vertices, &chains);
        let mut deps = vec![0u128; kinds.len()];
        for (i, kind) in kinds.iter().enumerate() {
            deps[i] = match *kind {
                VertexKind::Feature(id) => 1 << (id - 1),
                VertexKind::Curve(ids, _) => ids.iter().fold(0, |m, &id| m | 1 << (id - 1)),
                VertexKind::Follows { of, brow, .. } => deps[of as usize] | 1 << (brow - 1),
                VertexKind::Anchor => 0,
            };
        }
        Mesh {
            vertices,
            kinds,
            neutral,
            upper_inner: chains[0].clone(),
            lower_inner: chains[1].clone(),
            eyes,
            outer_lower: chains[6].clone(),
            deps,
            up: face.axes.up,
            triangles,
        }
    }

    /// Vertex positions for posed feature points: each vertex moves by the
    /// displacement of what it follows; anchors stay put.
    pub fn posed_vertices(&self, points: &[Vec2; N_POINTS]) -> Vec<Vec2> {
        let mut posed: Vec<Vec2> = self
            .vertices
            .iter()
            .zip(&self.kinds)
            .map(|(v, kind)| match *kind {
                VertexKind::Feature(id) => *v + (points[id as usize - 1] - self.neutral[id as usize - 1]),
                VertexKind::Curve(ids, t) => *v + (curve_point(points, ids, t) - curve_point(&self.neutral, ids, t)),
                VertexKind::Follows { .. } | VertexKind::Anchor => *v,
            })
            .collect();
        self.round_lower_lip(&mut posed);
        for (upper, lower) in &self.eyes {
            self.close_lid_line(upper, &mut posed);
            self.close_lid_line(lower, &mut posed);
        }
        // Followers come after what they follow.
        for (i, kind) in self.kinds.iter().enumerate() {
            if let VertexKind::Follows { of, brow, offset } = *kind {
                let (lid, lid0) = (posed[of as usize], self.vertices[of as usize]);
                let (b, b0) = (points[brow as usize - 1], self.neutral[brow as usize - 1]);
                let dir = offset.normalize_or_zero();
                let room = (b - lid).dot(dir) / (b0 - lid0).dot(dir).max(1e-3);
                posed[i] = lid + offset * room.clamp(0.0, 1.0);
            }
        }
        posed
    }

    /// The lower lip lines' vertices between their corners drop at least
    /// along an ellipse through their mid point (65, 61), as rig::round_lower_lip
    /// does for the feature points, so that an open mouth is a U: the
    /// curve through the few feature points alone runs straight from each
    /// corner to the point beside it.
    fn round_lower_lip(&self, posed: &mut [Vec2]) {
        self.round_line(&self.lower_inner, 65, 57, posed);
        self.round_line(&self.outer_lower, 61, 53, posed);
    }

    /// A closing lid's curve vertices close as its feature points do: each
    /// lid point's distance from the corner line shrinks to a share v of
    /// its drawn distance (rig: p' = f + v (p − f)), and a curve vertex's
    /// share is interpolated across the eye from its neighbours'. The curve
    /// through the feature points' displacements alone leaves the vertices
    /// near the corners short of the line, and a round eye shut that way
    /// keeps a sliver of white at each corner.
    fn close_lid_line(&self, chain: &[u32], posed: &mut [Vec2]) {
        let (a, b) = (chain[0] as usize, chain[chain.len() - 1] as usize);
        let (na, nb, pa, pb) = (self.vertices[a], self.vertices[b], posed[a], posed[b]);
        let across = (nb - na).normalize_or_zero();
        let span = (nb - na).dot(across).max(1e-3);
        let (n0, n1) = (across.perp(), (pb - pa).normalize_or_zero().perp());
        let t_of = |i: usize| ((self.vertices[i] - na).dot(across) / span).clamp(0.0, 1.0);
        let keys: Vec<(f32, f32)> = chain[1..chain.len() - 1]
            .iter()
            .map(|&i| i as usize)
            .filter(|&i| matches!(self.kinds[i], VertexKind::Feature(_)))
            .filter_map(|i| {
                let was = (self.vertices[i] - na).dot(n0);
                (was.abs() > 0.5).then(|| (t_of(i), ((posed[i] - pa).dot(n1) / was).max(0.0)))
            })
            .collect();
        if keys.is_empty() || keys.iter().all(|&(_, v)| v >= 1.0) {
            return;
        }
        let share = |t: f32| {
            let (first, last) = (keys[0], keys[keys.len() - 1]);
            if t <= first.0 {
                return first.1;
            }
            if t >= last.0 {
                return last.1;
            }
            keys.windows(2)
                .find(|w| t >= w[0].0 && t <= w[1].0)
                .map_or(last.1, |w| {
                    w[0].1 + (w[1].1 - w[0].1) * (t - w[0].0) / (w[1].0 - w[0].0).max(1e-6)
                })
        };
        for &i in &chain[1..chain.len() - 1] {
            let i = i as usize;
            if !matches!(self.kinds[i], VertexKind::Curve(..)) {
                continue;
            }
            let v = share(t_of(i));
            if v >= 1.0 {
                continue;
            }
            let want = (self.vertices[i] - na).dot(n0) * v;
            let have = (posed[i] - pa).dot(n1);
            if have.abs() > want.abs() && have * want >= 0.0 {
                posed[i] -= n1 * (have - want);
            }
        }
    }

    /// Rounds `chain` (corner to corner) through the feature point `mid`,
    /// by as much as `mid` has dropped more than the upper lip's point
    /// `above` it (as the rig's round lower lip).
    fn round_line(&self, chain: &[u32], mid: usize, above: usize, posed: &mut [Vec2]) {
        let (a, b) = (chain[0] as usize, chain[chain.len() - 1] as usize);
        let (na, nb) = (self.vertices[a], self.vertices[b]);
        let down = -self.up;
        let across = (nb - na).normalize_or_zero();
        let span = (nb - na).dot(across).max(1e-3);
        let t_of = |i: usize| ((self.vertices[i] - na).dot(across) / span).clamp(0.0, 1.0);
        let drop = |i: usize, posed: &[Vec2]| {
            let t = t_of(i);
            let now = (posed[i] - (posed[a] + (posed[b] - posed[a]) * t)).dot(down);
            let was = (self.vertices[i] - (na + (nb - na) * t)).dot(down);
            now - was
        };
        let mid = mid - 1;
        let d = drop(mid, posed) - drop(above - 1, posed).max(0.0);
        if d <= 0.0 {
            return;
        }
        let tm = t_of(mid).clamp(0.05, 0.95);
        for &i in &chain[1..chain.len() - 1] {
            let i = i as usize;
            if !matches!(self.kinds[i], VertexKind::Curve(..)) {
                continue;
            }
            let t = t_of(i);
            let s = if t < tm { (tm - t) / tm } else { (t - tm) / (1.0 - tm) };
            let want = d * (1.0 - s * s).max(0.0).sqrt();
            let have = drop(i, posed);
            if have < want {
                posed[i] += down * (want - have);
            }
        }
    }

    /// The mouth cavity outline for posed vertices: the upper inner lip line
    /// from corner to corner, then the lower one back.
    pub fn cavity(&self, posed: &[Vec2]) -> Vec<Vec2> {
        self.upper_inner
            .iter()
            .chain(self.lower_inner.iter().rev())
            .map(|&i| posed[i as usize])
            .collect()
    }

    /// Number of triangles that `posed` turns over (negative area). A triangle
    /// that collapses to a line (closed lids) is not a fold.
    pub fn folds(&self, posed: &[Vec2]) -> usize {
        self.folding(posed).len()
    }

    /// The triangles that `posed` turns over.
    pub fn folding(&self, posed: &[Vec2]) -> Vec<&[u32; 3]> {
        self.triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| posed[i as usize]);
                signed_area(a, b, c) < -FOLD_TOLERANCE
            })
            .collect()
    }
}

/// The feature points, with coinciding lip pairs nudged apart along the
/// face's up axis (so the triangulation sees two lines).
fn nudged_seams(face: &Face) -> [Vec2; N_POINTS] {
    let l = &face.landmarks;
    let neutral = *l.positions();
    let mut placed = neutral;
    let seam = face.lip_seam();
    for (a, b) in SEAM_PAIRS {
        let (pa, pb) = (l.get(a), l.get(b));
        let gap = (pa - pb).dot(face.axes.up);
        if gap < seam {
            let m = (pa + pb) * 0.5;
            let off = face.axes.up * (seam * 0.5);
            let along = (pa - pb) - face.axes.up * gap;
            placed[a as usize - 1] = m + off + along * 0.5;
            placed[b as usize - 1] = m - off - along * 0.5;
        }
    }
    placed
}

/// The points, then extra vertices along the lid and inner-lip curves
/// (`CURVES`), with their kinds and the vertex chain of each curve.
fn with_curves(placed: &[Vec2; N_POINTS]) -> (Vec<Vec2>, Vec<VertexKind>, Vec<Vec<u32>>) {
    let mut vertices: Vec<Vec2> = placed.to_vec();
    let mut kinds: Vec<VertexKind> = (1..=N_POINTS as u8).map(VertexKind::Feature).collect();
    let mut chains: Vec<Vec<u32>> = Vec::new();
    for (ids, subdiv) in CURVES {
        let n = ids.len();
        let mut chain = vec![ids[0] as u32 - 1];
        for i in 0..n - 1 {
            let closed = ids[0] == ids[n - 1];
            let p0 = if i > 0 {
                ids[i - 1]
            } else if closed {
                ids[n - 2]
            } else {
                ids[0]
            };
            let p3 = if i + 2 < n {
                ids[i + 2]
            } else if closed {
                ids[1]
            } else {
                ids[n - 1]
            };
            let ctrl = [p0, ids[i], ids[i + 1], p3];
            for k in 1..=subdiv {
                let t = k as f32 / (subdiv + 1) as f32;
                chain.push(vertices.len() as u32);
                vertices.push(curve_point(placed, ctrl, t));
                kinds.push(VertexKind::Curve(ctrl, t));
            }
            chain.push(ids[i + 1] as u32 - 1);
        }
        chains.push(chain);
    }
    (vertices, kinds, chains)
}

/// Share of the eye's width (corner to corner) that the lash band above an
/// upper lid spans: the lashes and the lid's edge, which move with the lid
/// as one piece when it closes.
pub const LASH_BAND: f32 = 0.14;

/// Adds the lash band above the upper lid chain `upper` (corner to corner):
/// a vertex above each inner lid vertex, [`LASH_BAND`] × the eye's width up
/// the face (less where the brow comes close), following that lid vertex.
/// Returns the band's chain, corner to corner, to constrain.
fn lash_band(face: &Face, upper: &[u32], vertices: &mut Vec<Vec2>, kinds: &mut Vec<VertexKind>) -> Vec<u32> {
    let (first, last) = (upper[0], upper[upper.len() - 1]);
    let width = vertices[first as usize].distance(vertices[last as usize]);
    let mut chain = vec![first];
    for &i in &upper[1..upper.len() - 1] {
        let at = vertices[i as usize];
        let (brow, room) = (17..=26u8)
            .map(|id| (id, face.landmarks.get(id).distance(at)))
            .fold((17, f32::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let offset = face.axes.up * (LASH_BAND * width).min(0.35 * room);
        chain.push(vertices.len() as u32);
        vertices.push(at + offset);
        kinds.push(VertexKind::Follows { of: i, brow, offset });
    }
    chain.push(last);
    chain
}

/// The fixed anchors: a ring around the face and the picture's border.
fn add_anchors(face: &Face, vertices: &mut Vec<Vec2>, kinds: &mut Vec<VertexKind>) {
    let (w, h) = (face.width as f32, face.height as f32);
    let mut anchors = ring_anchors(face);
    anchors.extend(border_anchors(w, h));
    // An anchor on top of a feature would pin it: skip those closer than
    // 2 px (less on a small image).
    let clearance = 2.0f32.min(0.02 * w.min(h));
    for a in anchors {
        if vertices.iter().all(|q| q.distance(a) > clearance) {
            vertices.push(a);
            kinds.push(VertexKind::Anchor);
        }
    }
}

/// The constrained Delaunay triangulation (spade) of `vertices`, with the
/// curve chains and the plain outlines as constraints; every triangle
/// counter-clockwise.
fn triangulate(vertices: &[Vec2], chains: &[Vec<u32>]) -> Vec<[u32; 3]> {
    let mut cdt: ConstrainedDelaunayTriangulation<V> = ConstrainedDelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(vertices.len());
    for (i, p) in vertices.iter().enumerate() {
        let v = V {
            p: Point2::new(p.x as f64, p.y as f64),
            index: i as u32,
        };
        handles.push(cdt.insert(v).ok());
    }
    let mut constrain = |a: u32, b: u32| {
        if let (Some(ha), Some(hb)) = (handles[a as usize], handles[b as usize])
            && ha != hb
            && cdt.can_add_constraint(ha, hb)
        {
            cdt.add_constraint(ha, hb);
        }
    };
    for chain in chains {
        for pair in chain.windows(2) {
            constrain(pair[0], pair[1]);
        }
    }
    for (ids, closed) in PLAIN_OUTLINES {
        for k in 0..ids.len() - usize::from(!closed) {
            constrain(ids[k] as u32 - 1, ids[(k + 1) % ids.len()] as u32 - 1);
        }
    }
    let mut triangles = Vec::new();
    for f in cdt.inner_faces() {
        let [a, b, c] = f.vertices().map(|v| v.data().index);
        let t = if signed_area(vertices[a as usize], vertices[b as usize], vertices[c as usize]) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        };
        triangles.push(t);
    }
    triangles
}

/// Twice-area below which a posed triangle counts as turned over (px²).
pub const FOLD_TOLERANCE: f32 = 1e-3;

/// The outcome of [`limit_folds`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited {
    /// The smallest share of its requested displacement any point got (1 =
    /// all of it, for every point).
    pub scale: f32,
    /// The feature points held back to `scale` (bit id − 1); the others
    /// moved in full. Every moved point when the whole pose was held.
    pub points: u128,
}

impl Limited {
    /// Nothing held back.
    pub const FULL: Limited = Limited { scale: 1.0, points: 0 };

    /// The IDs of the points held back, in order.
    pub fn ids(&self) -> Vec<u8> {
        (1..=N_POINTS as u8)
            .filter(|id| self.points >> (id - 1) & 1 == 1)
            .collect()
    }
}

/// docs/rendering.md fold-over guard. If `points` would turn a triangle
/// over, only the feature points those triangles move (and any that fold
/// against those when they are held) are held back: all by
/// one share, the largest that unfolds the mesh (bisection to 1/1024), then
/// each of them given its full displacement again where that folds nothing.
/// Only if holding them back entirely does not unfold the mesh is every
/// displacement from `neutral` scaled down instead, as one. Says by how much
/// and which points.
pub fn limit_folds(mesh: &Mesh, neutral: &[Vec2; N_POINTS], points: &mut [Vec2; N_POINTS]) -> Limited {
    let folding = mesh.folding(&mesh.posed_vertices(points));
    if folding.is_empty() {
        return Limited::FULL;
    }
    let moved: u128 = (0..N_POINTS)
        .filter(|&i| points[i] != neutral[i])
        .fold(0, |m, i| m | 1 << i);
    let deps_of = |tris: &[&[u32; 3]]| {
        tris.iter()
            .flat_map(|t| t.iter())
            .fold(0u128, |m, &v| m | mesh.deps[v as usize])
            & moved
    };
    let mut involved = deps_of(&folding);
    // Points of `held` at share `t`, the rest in full.
    let at = |held: u128, t: f32| -> [Vec2; N_POINTS] {
        let mut out = *points;
        for (i, o) in out.iter_mut().enumerate() {
            if held >> i & 1 == 1 {
                *o = neutral[i] + (points[i] - neutral[i]) * t;
            }
        }
        out
    };
    let unfolded = |p: &[Vec2; N_POINTS]| mesh.folds(&mesh.posed_vertices(p)) == 0;
    // Holding some points still may fold triangles between them and their
    // neighbours that move: those join, until nothing folds with them held.
    loop {
        let still = mesh.folding(&mesh.posed_vertices(&at(involved, 0.0)));
        let more = deps_of(&still);
        if still.is_empty() || more & !involved == 0 {
            break;
        }
        involved |= more;
    }
    let bisect = |held: u128| {
        let (mut lo, mut hi) = (0.0f32, 1.0f32);
        for _ in 0..10 {
            let mid = (lo + hi) * 0.5;
            if unfolded(&at(held, mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let held = if involved != 0 && unfolded(&at(involved, 0.0)) {
        let t = bisect(involved);
        // Give back what can be given back: each held point in full, if
        // that folds nothing.
        let mut held = involved;
        for i in 0..N_POINTS {
            let without = held & !(1u128 << i);
            if held >> i & 1 == 1 && unfolded(&at(without, t)) {
                held = without;
            }
        }
        Some((held, t))
    } else {
        None
    };
    let (held, t) = held.unwrap_or_else(|| (moved, bisect(moved)));
    *points = at(held, t);
    Limited { scale: t, points: held }
}

/// How far below the jaw's contour (in MNS) the anchor ring stays at least.
pub const JAW_ROOM: f32 = 1.6;

/// A ring of fixed anchors around the face: the face outline (forehead and
/// contour) pushed out from the face centre, kept inside the image.
fn ring_anchors(face: &Face) -> Vec<Vec2> {
    let l = &face.landmarks;
    let outline: Vec<Vec2> = std::iter::once(l.get(1)).chain((2..=16).map(|id| l.get(id))).collect();
    let centre = outline.iter().sum::<Vec2>() / outline.len() as f32;
    let (w, h) = (face.width as f32, face.height as f32);
    let mut ring = Vec::new();
    for k in 0..outline.len() {
        let (a, b) = (outline[k], outline[(k + 1) % outline.len()]);
        // Outline index k is point 1 (k = 0) or contour point k + 1.
        for (p, jaw) in [(a, (5..=11).contains(&k)), ((a + b) * 0.5, (5..=10).contains(&k))] {
            // 1.35 × the centre distance leaves room for the jaw to drop
            // (up to MNS) without squeezing the neck into a sliver; below
            // the jaw (contour 6–12) at least JAW_ROOM × MNS, so that a
            // short chin has that room too.
            let out = p - centre;
            let mut reach = out.length() * 0.35;
            if jaw {
                reach = reach.max(JAW_ROOM * face.fapu.mns);
            }
            let q = p + out.normalize_or_zero() * reach;
            if q.x > 1.0 && q.y > 1.0 && q.x < w - 1.0 && q.y < h - 1.0 {
                ring.push(q);
            }
        }
    }
    ring
}

/// Corners and evenly spaced points along the image border.
fn border_anchors(w: f32, h: f32) -> Vec<Vec2> {
    let n = 8;
    let mut out = Vec::new();
    for k in 0..n {
        let t = k as f32 / n as f32;
        out.push(Vec2::new(t * w, 0.0));
        out.push(Vec2::new(w, t * h));
        out.push(Vec2::new(w - t * w, h));
        out.push(Vec2::new(0.0, h - t * h));
    }
    out
}
