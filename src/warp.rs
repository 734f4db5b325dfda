//! The piecewise-affine warp: each posed triangle is filled by inverse-mapping
//! its pixels into the neutral triangle and sampling the input bilinearly.
//!
//! Takes the input image, the [`Mesh`] and posed vertex positions; writes into a
//! buffer the caller gives. Pixels are assigned by their centres with half-open
//! spans in x and y, and shared edges are intersected by one formula from both
//! sides, so seams have neither gaps nor double-painted pixels. Triangles that
//! did not move are not touched: the output starts as a copy of the input (the
//! fast path, and why neutral in is exactly neutral out). Rows are split into
//! bands rendered in parallel with rayon; every pixel depends only on its own
//! inputs, so any thread count gives the same bytes.

use glam::Vec2;
use image::RgbaImage;
use rayon::prelude::*;

use crate::mesh::Mesh;

/// Rows per parallel work item.
const BAND: usize = 16;

/// One posed triangle, ready to rasterise.
struct Job {
    /// Destination vertices.
    d: [Vec2; 3],
    /// Affine map destination → source: s = m · (x, y) + o.
    m: [f32; 4],
    o: Vec2,
    /// Rows whose centres may lie inside.
    y0: usize,
    y1: usize,
}

/// The input image packed one `u32` per pixel (little-endian RGBA), the form
/// the sampler reads; made once per face.
#[derive(Debug, Clone)]
pub struct Source {
    pub image: RgbaImage,
    packed: Vec<u32>,
}

impl Source {
    pub fn new(image: RgbaImage) -> Self {
        let packed = image
            .as_raw()
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        Source { image, packed }
    }
}

/// Warps `source` into `out` (same size) for the posed vertices `posed`
/// (one per mesh vertex, as [`Mesh::posed_vertices`] gives).
pub fn warp(source: &Source, mesh: &Mesh, posed: &[Vec2], out: &mut RgbaImage) {
    let src = &source.image;
    assert_eq!(
        src.dimensions(),
        out.dimensions(),
        "warp: output size differs from input"
    );
    assert_eq!(
        posed.len(),
        mesh.vertices.len(),
        "warp: one posed position per mesh vertex"
    );
    let (w, h) = (src.width() as usize, src.height() as usize);
    out.copy_from_slice(src);
    let jobs: Vec<Job> = mesh
        .triangles
        .iter()
        .filter_map(|t| {
            let s = t.map(|i| mesh.vertices[i as usize]);
            let d = t.map(|i| posed[i as usize]);
            if s == d {
                return None;
            }
            job(s, d, h)
        })
        .collect();
    if jobs.is_empty() {
        return;
    }
    let n_bands = h.div_ceil(BAND);
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); n_bands];
    for (k, j) in jobs.iter().enumerate().filter(|(_, j)| j.y1 > j.y0) {
        let last = ((j.y1 - 1) / BAND).min(n_bands - 1);
        for bucket in &mut buckets[j.y0 / BAND..=last] {
            bucket.push(k as u32);
        }
    }
    let src_px: &[u32] = &source.packed;
    out.par_chunks_mut(BAND * w * 4)
        .zip(buckets.par_iter())
        .enumerate()
        .for_each(|(band, (rows, bucket))| {
            let first = band * BAND;
            let last = (first + BAND).min(h);
            for &k in bucket {
                let j = &jobs[k as usize];
                for y in j.y0.max(first)..j.y1.min(last) {
                    let row = &mut rows[(y - first) * w * 4..(y - first + 1) * w * 4];
                    fill_row(j, y, w, h, src_px, row);
                }
            }
        });
}

fn job(s: [Vec2; 3], d: [Vec2; 3], h: usize) -> Option<Job> {
    let (e1, e2) = (d[1] - d[0], d[2] - d[0]);
    let det = e1.perp_dot(e2);
    if det.abs() < 1e-6 {
        return None; // collapsed: covers no pixel centre worth painting
    }
    // Columns of S · D⁻¹, D = [e1 e2], S = [s1 − s0, s2 − s0].
    let (f1, f2) = (s[1] - s[0], s[2] - s[0]);
    let inv = [e2.y / det, -e2.x / det, -e1.y / det, e1.x / det];
    let m = [
        f1.x * inv[0] + f2.x * inv[2],
        f1.x * inv[1] + f2.x * inv[3],
        f1.y * inv[0] + f2.y * inv[2],
        f1.y * inv[1] + f2.y * inv[3],
    ];
    let o = s[0] - Vec2::new(m[0] * d[0].x + m[1] * d[0].y, m[2] * d[0].x + m[3] * d[0].y);
    let ymin = d.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let ymax = d.iter().map(|p| p.y).fold(f32::NEG_INFINITY, f32::max);
    // Row y is inside when its centre y + 0.5 lies in [ymin, ymax).
    let y0 = (ymin - 0.5).ceil().max(0.0) as usize;
    let y1 = ((ymax - 0.5).ceil().max(0.0) as usize).min(h);
    Some(Job { d, m, o, y0, y1 })
}

/// Where the edge a–b crosses the horizontal line `yc`, if its half-open
/// y-range [low, high) holds `yc`. Endpoints are ordered the same way for
/// both triangles that share the edge, so both get the same float.
fn crossing(a: Vec2, b: Vec2, yc: f32) -> Option<f32> {
    let (p, q) = if (a.y, a.x) < (b.y, b.x) { (a, b) } else { (b, a) };
    if p.y == q.y || yc < p.y || yc >= q.y {
        return None;
    }
    Some(p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y))
}

fn fill_row(j: &Job, y: usize, w: usize, h: usize, src: &[u32], row: &mut [u8]) {
    let yc = y as f32 + 0.5;
    let mut xs = [0.0f32; 3];
    let mut n = 0;
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        if let Some(x) = crossing(j.d[a], j.d[b], yc) {
            xs[n] = x;
            n += 1;
        }
    }
    if n < 2 {
        return;
    }
    let (xl, xr) = (xs[0].min(xs[1]), xs[0].max(xs[1]));
    // Pixel x is inside when its centre x + 0.5 lies in [xl, xr).
    let x0 = ((xl - 0.5).ceil().max(0.0) as usize).min(w);
    let x1 = ((xr - 0.5).ceil().max(0.0) as usize).min(w);
    if x0 >= x1 {
        return;
    }
    // Source position of the first pixel centre in pixel-index space (the
    // centre of pixel i is at i + 0.5), then stepped in 16.16 fixed point: over
    // a 4096-pixel span the rounding drifts by under 0.04 px.
    let xc = x0 as f32 + 0.5;
    let sx = j.m[0] * xc + j.m[1] * yc + j.o.x - 0.5;
    let sy = j.m[2] * xc + j.m[3] * yc + j.o.y - 0.5;
    const ONE: f32 = 65536.0;
    let (mut u, mut v) = ((sx * ONE) as i64, (sy * ONE) as i64);
    let (du, dv) = ((j.m[0] * ONE) as i64, (j.m[2] * ONE) as i64);
    let (max_u, max_v) = (((w - 1) as i64) << 16, ((h - 1) as i64) << 16);
    for px in row[x0 * 4..x1 * 4].chunks_exact_mut(4) {
        let (cu, cv) = (u.clamp(0, max_u), v.clamp(0, max_v));
        px.copy_from_slice(&bilinear(src, w, cu, cv));
        u += du;
        v += dv;
    }
}

/// Bilinear sample at (u, v), pixel-index space in 16.16 fixed point, already
/// clamped into the image. Where the four neighbours' alphas differ, colours
/// are weighted by alpha, so transparent pixels do not bleed their
/// (meaningless) colour into the edge.
#[inline]
fn bilinear(src: &[u32], w: usize, u: i64, v: i64) -> [u8; 4] {
    let (x0, y0) = ((u >> 16) as usize, (v >> 16) as usize);
    // 8-bit fractions: the weights below sum to exactly 256.
    let fx = ((u >> 8) & 0xFF) as u32;
    let fy = ((v >> 8) & 0xFF) as u32;
    let i = y0 * w + x0;
    let dx = usize::from(fx > 0);
    let dy = if fy > 0 { w } else { 0 };
    let px = [src[i], src[i + dx], src[i + dy], src[i + dy + dx]];
    let w11 = (fx * fy + 128) >> 8;
    let wts = [256 - fx - fy + w11, fx - w11, fy - w11, w11];
    let a0 = px[0] >> 24;
    if px.iter().all(|p| p >> 24 == a0) {
        // Equal alphas: plain interpolation, two channels per multiply
        // (each 16-bit lane holds at most 255 × 256 + 128).
        let (mut lo, mut hi) = (0u32, 0u32);
        for (p, wt) in px.iter().zip(wts) {
            lo += (p & 0x00FF_00FF) * wt;
            hi += ((p >> 8) & 0x00FF_00FF) * wt;
        }
        lo += 0x0080_0080;
        hi += 0x0080_0080;
        let out = ((lo >> 8) & 0x00FF_00FF) | (hi & 0xFF00_FF00);
        return out.to_le_bytes();
    }
    let mut acc = [0u32; 4];
    for (p, wt) in px.iter().zip(wts) {
        let c = p.to_le_bytes();
        let aw = c[3] as u32 * wt;
        for k in 0..3 {
            acc[k] += c[k] as u32 * aw;
        }
        acc[3] += aw;
    }
    if acc[3] == 0 {
        return [0, 0, 0, 0];
    }
    let mut out = [0u8; 4];
    for k in 0..3 {
        out[k] = ((acc[k] + acc[3] / 2) / acc[3]).min(255) as u8;
    }
    out[3] = ((acc[3] + 128) >> 8).min(255) as u8;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_maps_destination_vertices_onto_source_vertices() {
        let s = [Vec2::new(10.0, 10.0), Vec2::new(50.0, 12.0), Vec2::new(20.0, 60.0)];
        let d = [Vec2::new(12.0, 8.0), Vec2::new(55.0, 20.0), Vec2::new(18.0, 70.0)];
        let j = job(s, d, 100).unwrap();
        for k in 0..3 {
            let p = d[k];
            let q = Vec2::new(j.m[0] * p.x + j.m[1] * p.y, j.m[2] * p.x + j.m[3] * p.y) + j.o;
            assert!(q.distance(s[k]) < 1e-3, "vertex {k}: {q} vs {}", s[k]);
        }
    }

    #[test]
    fn bilinear_hits_pixels_and_weights_by_alpha() {
        // 2×1: opaque red, fully transparent green.
        let src = [u32::from_le_bytes([255, 0, 0, 255]), u32::from_le_bytes([0, 255, 0, 0])];
        assert_eq!(bilinear(&src, 2, 0, 0), [255, 0, 0, 255]);
        // Halfway: the transparent neighbour halves alpha but adds no green.
        assert_eq!(bilinear(&src, 2, 1 << 15, 0), [255, 0, 0, 128]);
        // Equal alphas interpolate plainly.
        let grey = [
            u32::from_le_bytes([0, 0, 0, 255]),
            u32::from_le_bytes([200, 100, 50, 255]),
        ];
        assert_eq!(bilinear(&grey, 2, 1 << 15, 0), [100, 50, 25, 255]);
    }
}
