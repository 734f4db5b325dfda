//! The triangle mesh: a constrained Delaunay triangulation (spade) of the neutral
//! feature points plus fixed anchors, built once per face and reused for every
//! pose; and the fold-over guard.
//!
//! Anchors sit on the image border and on a ring around the face; they never
//! move, so hair and background stay still (SPEC §6). Constraint edges follow
//! the lips, eyes, brows and the face outline so that no triangle straddles a
//! feature's edge. Points closer than [`MERGE_DISTANCE`] (the lip corners 51/59
//! of a closed mouth, say) share one vertex.

use glam::Vec2;
use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::face::{Face, N_POINTS};

/// Feature points closer than this (pixels) become one mesh vertex.
pub const MERGE_DISTANCE: f32 = 0.25;

/// What a mesh vertex is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VertexKind {
    /// Carries the feature points (IDs) merged into it; the first is its own.
    Feature,
    /// Fixed: image border or the ring around the face.
    Anchor,
}

#[derive(Debug, Clone)]
pub struct Mesh {
    /// Neutral vertex positions.
    pub vertices: Vec<Vec2>,
    pub kinds: Vec<VertexKind>,
    /// For each vertex, the feature point IDs it carries (empty for anchors).
    pub ids: Vec<Vec<u8>>,
    /// The vertex of each feature point, by ID − 1.
    pub vertex_of: [u32; N_POINTS],
    /// Triangles as vertex indices, counter-clockwise in image coordinates
    /// (y down), i.e. positive [`signed_area`].
    pub triangles: Vec<[u32; 3]>,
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

/// Closed outlines whose edges become constraints.
const OUTLINES: [&[u8]; 6] = [
    &[51, 52, 53, 54, 55, 56, 57, 58],
    &[59, 60, 61, 62, 63, 64, 65, 66],
    &[27, 28, 29, 30, 31, 32],
    &[33, 34, 35, 36, 37, 38],
    &[17, 18, 19, 20, 21],
    &[22, 23, 24, 25, 26],
];

impl Mesh {
    /// Triangulates `face`'s neutral points with the anchors.
    pub fn build(face: &Face) -> Mesh {
        let l = &face.landmarks;
        let (w, h) = (face.width as f32, face.height as f32);
        let mut vertices: Vec<Vec2> = Vec::new();
        let mut kinds = Vec::new();
        let mut ids: Vec<Vec<u8>> = Vec::new();
        let mut vertex_of = [0u32; N_POINTS];
        for id in 1..=N_POINTS as u8 {
            let p = l.get(id);
            match vertices.iter().position(|q| q.distance(p) < MERGE_DISTANCE) {
                Some(k) => {
                    vertex_of[id as usize - 1] = k as u32;
                    ids[k].push(id);
                }
                None => {
                    vertex_of[id as usize - 1] = vertices.len() as u32;
                    vertices.push(p);
                    kinds.push(VertexKind::Feature);
                    ids.push(vec![id]);
                }
            }
        }
        let mut anchors = ring_anchors(face);
        anchors.extend(border_anchors(w, h));
        for a in anchors {
            // An anchor on top of a feature point would pin it: skip those.
            if vertices.iter().all(|q| q.distance(a) > 2.0) {
                vertices.push(a);
                kinds.push(VertexKind::Anchor);
                ids.push(Vec::new());
            }
        }
        let mut cdt: ConstrainedDelaunayTriangulation<V> = ConstrainedDelaunayTriangulation::new();
        let mut handles = Vec::with_capacity(vertices.len());
        for (i, p) in vertices.iter().enumerate() {
            let v = V {
                p: Point2::new(p.x as f64, p.y as f64),
                index: i as u32,
            };
            // Positions are distinct (merged above), so insertion cannot fail;
            // a failure would only drop the vertex from the mesh.
            handles.push(cdt.insert(v).ok());
        }
        let mut constrain = |a: u8, b: u8| {
            let (va, vb) = (vertex_of[a as usize - 1], vertex_of[b as usize - 1]);
            if va == vb {
                return;
            }
            if let (Some(ha), Some(hb)) = (handles[va as usize], handles[vb as usize])
                && cdt.can_add_constraint(ha, hb)
            {
                cdt.add_constraint(ha, hb);
            }
        };
        for outline in OUTLINES {
            for k in 0..outline.len() {
                constrain(outline[k], outline[(k + 1) % outline.len()]);
            }
        }
        for id in 2..16u8 {
            constrain(id, id + 1);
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
        Mesh {
            vertices,
            kinds,
            ids,
            vertex_of,
            triangles,
        }
    }

    /// Vertex positions for posed feature points (anchors stay put). A vertex
    /// that carries several points takes their mean.
    pub fn posed_vertices(&self, points: &[Vec2; N_POINTS]) -> Vec<Vec2> {
        self.vertices
            .iter()
            .zip(&self.ids)
            .map(|(v, ids)| {
                if ids.is_empty() {
                    *v
                } else {
                    ids.iter().map(|&id| points[id as usize - 1]).sum::<Vec2>() / ids.len() as f32
                }
            })
            .collect()
    }

    /// Number of triangles that `posed` turns over (negative area). A triangle
    /// that collapses to a line (closed lids) is not a fold.
    pub fn folds(&self, posed: &[Vec2]) -> usize {
        self.triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| posed[i as usize]);
                signed_area(a, b, c) < -FOLD_TOLERANCE
            })
            .count()
    }
}

/// Twice-area below which a posed triangle counts as turned over (px²).
pub const FOLD_TOLERANCE: f32 = 1e-3;

/// The outcome of [`limit_folds`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited {
    /// Share of the requested displacement that was applied (1 = all of it).
    pub scale: f32,
}

/// SPEC §6 fold-over guard: if `points` would turn a triangle over, scale
/// every displacement from `neutral` down to the largest share that keeps the
/// mesh unfolded (bisection to 1/1024), and say by how much.
pub fn limit_folds(mesh: &Mesh, neutral: &[Vec2; N_POINTS], points: &mut [Vec2; N_POINTS]) -> Limited {
    if mesh.folds(&mesh.posed_vertices(points)) == 0 {
        return Limited { scale: 1.0 };
    }
    let at = |t: f32| -> [Vec2; N_POINTS] {
        let mut out = *neutral;
        for (o, p) in out.iter_mut().zip(points.iter()) {
            *o += (*p - *o) * t;
        }
        out
    };
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..10 {
        let mid = (lo + hi) * 0.5;
        if mesh.folds(&mesh.posed_vertices(&at(mid))) == 0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    *points = at(lo);
    Limited { scale: lo }
}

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
        for p in [a, (a + b) * 0.5] {
            // 1.35 × the centre distance leaves room for the jaw to drop
            // (up to MNS) without squeezing the neck into a sliver.
            let q = centre + (p - centre) * 1.35;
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
