//! The piecewise-affine warp: each posed triangle is filled by inverse-mapping
//! its pixels into the neutral triangle and sampling the input bilinearly,
//! compensated for bilinear's blur: a sample that falls between pixels
//! mixes in the same bilinear sample of a sharpened copy of the picture
//! (made once per face), by how far between pixels it falls. Plain bilinear
//! keeps only 0.71 of a fine pattern's contrast after a half-pixel shift;
//! the compensated sample keeps 0.88, as a Catmull-Rom cubic would, at the
//! cost of two bilinear samples instead of sixteen taps, so moved skin
//! stays about as sharp as the untouched skin beside it. At a cut-out's
//! edge (pixels of different alpha) sampling is plain bilinear, colours
//! weighted by alpha.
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

use crate::picture::Bounds;
use crate::picture::mesh::Mesh;

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx2;

/// Which span loops the warp runs. Both give the same bytes (the vector
/// loops do the portable loops' integer arithmetic lane by lane); the
/// portable ones are the reference and the fallback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One pixel at a time, in 16-bit lanes of a `u64`: any CPU.
    Portable,
    /// Eight pixels at a time with AVX2 (x86-64 CPUs since 2013).
    Avx2,
}

impl Kernel {
    /// The fastest kernel this CPU runs (detected at run time).
    pub fn best() -> Kernel {
        if Kernel::Avx2.available() {
            Kernel::Avx2
        } else {
            Kernel::Portable
        }
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 => false,
        }
    }

    /// Its name, as `mien bench` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2 => "AVX2",
        }
    }
}

/// 1.0 in the sampler's 16.16 fixed point.
const ONE: f32 = 65536.0;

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
    /// Every source pixel the triangle can sample has the same alpha.
    uniform: bool,
}

/// The input image packed one `u32` per pixel (little-endian RGBA), the form
/// the sampler reads; made once per face.
#[derive(Debug, Clone)]
pub struct Source {
    pub(crate) image: RgbaImage,
    packed: Vec<u32>,
    /// The picture sharpened ([`sharpened`]), packed and padded the same way.
    sharp: Vec<u32>,
    /// Per mesh triangle: whether all pixels its source triangle can sample
    /// (its bounding box, one pixel wider) share one alpha, so the sampler
    /// may take the sharpened path (one alpha, no alpha weighting).
    uniform_alpha: Vec<bool>,
}

impl Source {
    pub fn new(image: RgbaImage, mesh: &Mesh) -> Self {
        // Padded by one row and a pixel of transparent black, so the sampler
        // can always read its right and lower neighbours (with weight 0 at
        // the image's edge) without a branch.
        let (w, h) = (image.width() as usize, image.height() as usize);
        // Allocated at its padded size at once: collected, then padded, the
        // vector grew to twice the picture.
        let mut packed: Vec<u32> = Vec::with_capacity(w * h + w + 1);
        packed.extend(
            image
                .as_raw()
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])),
        );
        packed.resize(w * h + w + 1, 0);
        let uniform_alpha = mesh
            .triangles
            .iter()
            .map(|t| {
                let s = t.map(|i| mesh.vertices[i as usize]);
                let lo = s[0].min(s[1]).min(s[2]) - Vec2::splat(2.0);
                let hi = s[0].max(s[1]).max(s[2]) + Vec2::splat(2.0);
                let (x0, y0) = (lo.x.max(0.0) as usize, lo.y.max(0.0) as usize);
                let (x1, y1) = (hi.x.max(0.0) as usize, hi.y.max(0.0) as usize);
                // Near the right or bottom edge the sampler may read the
                // transparent padding: not uniform then.
                if x1 >= w || y1 >= h || x0 >= w || y0 >= h {
                    return false;
                }
                let a = packed[y0 * w + x0] >> 24;
                (y0..=y1).all(|y| packed[y * w + x0..=y * w + x1].iter().all(|p| p >> 24 == a))
            })
            .collect();
        let sharp = sharpened(&packed, w, h);
        Source {
            image,
            packed,
            sharp,
            uniform_alpha,
        }
    }
}

/// Warps `source` into `out` (same size) for the posed vertices `posed`
/// (one per mesh vertex, as [`Mesh::posed_vertices`] gives), with the
/// fastest [`Kernel`] this CPU has.
pub fn warp(source: &Source, mesh: &Mesh, posed: &[Vec2], out: &mut RgbaImage) {
    warp_with(Kernel::best(), source, mesh, posed, out);
}

/// [`warp`] with the given span loops; a kernel this CPU cannot run
/// ([`Kernel::available`]) falls back to the portable one.
pub fn warp_with(kernel: Kernel, source: &Source, mesh: &Mesh, posed: &[Vec2], out: &mut RgbaImage) {
    let whole = Bounds::whole(out.width(), out.height());
    warp_within(kernel, source, mesh, posed, out, whole);
}

/// [`warp_with`] for the pixels in `clip` only: each is written as the
/// whole picture's warp writes it, and every pixel outside is left as it
/// was (a frame redrawn only where it changes).
pub fn warp_within(kernel: Kernel, source: &Source, mesh: &Mesh, posed: &[Vec2], out: &mut RgbaImage, clip: Bounds) {
    let kernel = if kernel.available() { kernel } else { Kernel::Portable };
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
    let clip = clip.meet(Bounds::whole(src.width(), src.height()));
    if clip == Bounds::whole(src.width(), src.height()) {
        out.copy_from_slice(src);
    } else {
        for y in clip.y0 as usize..clip.y1 as usize {
            let span = (y * w + clip.x0 as usize) * 4..(y * w + clip.x1 as usize) * 4;
            (**out)[span.clone()].copy_from_slice(&src.as_raw()[span]);
        }
    }
    if clip.is_empty() {
        return;
    }
    let (cx0, cx1) = (clip.x0 as f32, clip.x1 as f32);
    let jobs: Vec<Job> = mesh
        .triangles
        .iter()
        .zip(&source.uniform_alpha)
        .filter_map(|(t, &uniform)| {
            let s = t.map(|i| mesh.vertices[i as usize]);
            let d = t.map(|i| posed[i as usize]);
            if s == d {
                return None;
            }
            // Wholly left or right of the clip: a pixel's centre inside is
            // between the triangle's extremes.
            let (lo, hi) = (d[0].x.min(d[1].x).min(d[2].x), d[0].x.max(d[1].x).max(d[2].x));
            if hi < cx0 || lo > cx1 {
                return None;
            }
            job(s, d, h).map(|j| Job { uniform, ..j })
        })
        .filter(|j| j.y1 > j.y0.max(clip.y0 as usize) && j.y0 < clip.y1 as usize)
        .collect();
    if jobs.is_empty() {
        return;
    }
    let n_bands = h.div_ceil(BAND);
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); n_bands];
    for (k, j) in jobs.iter().enumerate() {
        let last = ((j.y1.min(clip.y1 as usize) - 1) / BAND).min(n_bands - 1);
        for bucket in &mut buckets[j.y0.max(clip.y0 as usize) / BAND..=last] {
            bucket.push(k as u32);
        }
    }
    let src_px: &[u32] = &source.packed;
    let sharp: &[u32] = &source.sharp;
    let columns = (clip.x0 as usize, clip.x1 as usize);
    out.par_chunks_mut(BAND * w * 4)
        .zip(buckets.par_iter())
        .enumerate()
        .filter(|(_, (_, bucket))| !bucket.is_empty())
        .for_each(|(band, (rows, bucket))| {
            let first = band * BAND;
            let last = (first + BAND).min(h);
            let within = (first.max(clip.y0 as usize), last.min(clip.y1 as usize));
            for &k in bucket {
                fill_rows(
                    kernel,
                    &jobs[k as usize],
                    (first, within),
                    columns,
                    (w, h),
                    src_px,
                    sharp,
                    rows,
                );
            }
        });
}

/// The source's colour at `p` (image coordinates: pixel i's centre is at
/// i + 0.5), sampled as the warp samples: bilinear, clamped to the image.
pub fn sample(source: &Source, p: Vec2) -> [u8; 4] {
    let (w, h) = source.image.dimensions();
    let u = ((p.x - 0.5) * ONE).clamp(0.0, ((w - 1) as f32) * ONE) as i32;
    let v = ((p.y - 0.5) * ONE).clamp(0.0, ((h - 1) as f32) * ONE) as i32;
    bilinear(&source.packed, w as usize, u, v)
}

fn job(s: [Vec2; 3], d: [Vec2; 3], h: usize) -> Option<Job> {
    let (e1, e2) = (d[1] - d[0], d[2] - d[0]);
    let det = e1.perp_dot(e2);
    // A collapsed triangle (a shut eye's interior) has no inside; painting
    // the float noise of its area would claim pixels on the line it became.
    if det.abs() < crate::picture::mesh::FOLD_TOLERANCE {
        return None;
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
    Some(Job {
        d,
        m,
        o,
        y0,
        y1,
        uniform: false,
    })
}

/// `(x.ceil().max(0.0) as usize).min(limit)`, without the call to libm's
/// `ceilf` that the x86-64 baseline (no SSE4.1 rounding) makes of `ceil`: a
/// span's ends are found twice per row of every moved triangle. `limit`
/// is below 2⁶³ (an image side).
#[inline(always)]
fn ceil_index(x: f32, limit: usize) -> usize {
    // Truncation toward zero (saturating), then up by one where that fell
    // below x (a positive fraction); NaN truncates to 0, as `ceil` then
    // `max` give.
    let t = x as i64;
    (t.saturating_add(i64::from((t as f32) < x)).max(0) as u64).min(limit as u64) as usize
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

/// The pixels `[x0, x1)` of row `y` whose centres lie inside triangle `d`:
/// half-open in x (centre in [left, right)) as in y (see [`job`]).
fn span(d: &[Vec2; 3], y: usize, w: usize) -> Option<(usize, usize, f32)> {
    let yc = y as f32 + 0.5;
    let mut xs = [0.0f32; 3];
    let mut n = 0;
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        if let Some(x) = crossing(d[a], d[b], yc) {
            xs[n] = x;
            n += 1;
        }
    }
    if n < 2 {
        return None;
    }
    let (xl, xr) = (xs[0].min(xs[1]), xs[0].max(xs[1]));
    let x0 = ceil_index(xl - 0.5, w);
    let x1 = ceil_index(xr - 0.5, w);
    (x0 < x1).then_some((x0, x1, yc))
}

/// How many pixels the warp repaints for `posed`: those whose centres lie
/// in a triangle that moved (the rest keep the input's copy).
pub fn moved_pixels(mesh: &Mesh, posed: &[Vec2], w: usize, h: usize) -> usize {
    mesh.triangles
        .iter()
        .filter_map(|t| {
            let (s, d) = (t.map(|i| mesh.vertices[i as usize]), t.map(|i| posed[i as usize]));
            (s != d).then(|| job(s, d, h)).flatten()
        })
        .map(|j| {
            (j.y0..j.y1)
                .filter_map(|y| span(&j.d, y, w))
                .map(|(x0, x1, _)| x1 - x0)
                .sum::<usize>()
        })
        .sum()
}

/// How many posed triangles claim each pixel (row-major), by the same rule
/// the warp paints with. A mesh without folds covering the image gives 1
/// everywhere (no gaps, no double-painted seams), except on a line where
/// triangles collapsed (shut lids): there the two sides' edges are the same
/// line cut at different points, and a pixel centre lying on it to within
/// float rounding may be claimed by 0 or 2.
pub fn coverage(mesh: &Mesh, posed: &[Vec2], w: usize, h: usize) -> Vec<u8> {
    let mut count = vec![0u8; w * h];
    for t in &mesh.triangles {
        let d = t.map(|i| posed[i as usize]);
        if let Some(j) = job(d, d, h) {
            for y in j.y0..j.y1 {
                if let Some((x0, x1, _)) = span(&j.d, y, w) {
                    for c in &mut count[y * w + x0..y * w + x1] {
                        *c = c.saturating_add(1);
                    }
                }
            }
        }
    }
    count
}

/// A row's span of a triangle: its pixels `[x0, x1)` of row `y` and the
/// source position of the first, 16.16 fixed point in pixel-index space.
#[derive(Debug, Clone, Copy, Default)]
struct Located {
    y: usize,
    x0: usize,
    x1: usize,
    u: i64,
    v: i64,
}

/// Where row `y` crosses triangle `j`, if it has pixels there.
#[inline(always)]
fn locate(j: &Job, y: usize, w: usize) -> Option<Located> {
    let (x0, x1, yc) = span(&j.d, y, w)?;
    // Source position of the first pixel centre in pixel-index space (the
    // centre of pixel i is at i + 0.5), then stepped in 16.16 fixed point: over
    // a 4096-pixel span the rounding drifts by under 0.04 px.
    let xc = x0 as f32 + 0.5;
    let sx = j.m[0] * xc + j.m[1] * yc + j.o.x - 0.5;
    let sy = j.m[2] * xc + j.m[3] * yc + j.o.y - 0.5;
    Some(Located {
        y,
        x0,
        x1,
        u: (sx * ONE) as i64,
        v: (sy * ONE) as i64,
    })
}

/// The per-pixel step of a triangle's source position along a row, 16.16.
fn steps(j: &Job) -> (i64, i64) {
    ((j.m[0] * ONE) as i64, (j.m[2] * ONE) as i64)
}

/// Fills the rows of triangle `j` that lie in `within` (first row, last
/// row + 1) and the columns in `columns` (first, last + 1); `rows` holds the
/// output's rows from row `first`. Every row's span is found first and
/// then painted: finding them is a chain of dependent float steps per row,
/// and the rows' chains overlap when they do not wait for painting.
#[allow(clippy::too_many_arguments)]
fn fill_rows(
    kernel: Kernel,
    j: &Job,
    (first, within): (usize, (usize, usize)),
    columns: (usize, usize),
    (w, h): (usize, usize),
    src: &[u32],
    sharp: &[u32],
    rows: &mut [u8],
) {
    let mut found = [Located::default(); BAND];
    let mut n = 0;
    for y in j.y0.max(within.0)..j.y1.min(within.1) {
        if let Some(l) = locate(j, y, w) {
            found[n] = l;
            n += 1;
        }
    }
    let (du, dv) = steps(j);
    for l in &found[..n] {
        let (x0, x1) = (l.x0.max(columns.0), l.x1.min(columns.1));
        if x0 >= x1 {
            continue;
        }
        let at = (l.y - first) * w * 4;
        fill_span(
            kernel,
            j.uniform,
            l,
            x0 - l.x0,
            (du, dv),
            (w, h),
            src,
            sharp,
            &mut rows[at + x0 * 4..at + x1 * 4],
        );
    }
}

/// Paints one located span's pixels from `skip` on into `row` (as many
/// as it holds): each as painting the whole span paints it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fill_span(
    kernel: Kernel,
    uniform: bool,
    l: &Located,
    skip: usize,
    (du, dv): (i64, i64),
    (w, h): (usize, usize),
    src: &[u32],
    sharp: &[u32],
    row: &mut [u8],
) {
    // In range: a picture is at most MAX_IMAGE_SIDE (32 767) a side
    // (`Subject::new` refuses more), so (w − 1) << 16 and every clamped
    // position fit an i32.
    let (max_u, max_v) = (((w - 1) as i64) << 16, ((h - 1) as i64) << 16);
    let n = (l.x1 - l.x0) as i64;
    let (u_end, v_end) = (l.u + du * (n - 1), l.v + dv * (n - 1));
    let inside = |a: i64, b: i64, max: i64| a.min(b) >= 0 && a.max(b) <= max;
    // Which loop paints is the whole span's choice, so that a part of it
    // is painted as the whole is.
    let (u, v) = (l.u + du * skip as i64, l.v + dv * skip as i64);
    if inside(l.u, u_end, max_u) && inside(l.v, v_end, max_v) {
        let (u, v, du, dv) = (u as i32, v as i32, du as i32, dv as i32);
        match (kernel, uniform) {
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx2, true) => avx2::sharp_span(src, sharp, w, row, u, v, du, dv),
            #[cfg(target_arch = "x86_64")]
            (Kernel::Avx2, false) => avx2::span(src, w, row, u, v, du, dv),
            (_, true) => sharp_loop(src, sharp, w, row, u, v, du, dv),
            (_, false) => span_loop(src, w, row, u, v, du, dv),
        }
    } else {
        let (mut u, mut v) = (u, v);
        for px in row.chunks_exact_mut(4) {
            px.copy_from_slice(&bilinear(src, w, u.clamp(0, max_u) as i32, v.clamp(0, max_v) as i32));
            u += du;
            v += dv;
        }
    }
}

/// A span whose samples all fall inside the image (the map is affine, so
/// its ends bound it): no clamping per pixel.
#[inline(always)]
fn span_loop(src: &[u32], w: usize, row: &mut [u8], mut u: i32, mut v: i32, du: i32, dv: i32) {
    for px in row.chunks_exact_mut(4) {
        px.copy_from_slice(&bilinear(src, w, u, v));
        u += du;
        v += dv;
    }
}

/// A span of one alpha whose samples all fall inside the image: bilinear
/// samples of the picture and of its sharpened copy, mixed by [`BETWEEN`]
/// and clamped, channel by channel, to the range of the four pixels the
/// sample falls between, so an edge gains no halo.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sharp_loop(src: &[u32], sharp: &[u32], w: usize, row: &mut [u8], mut u: i32, mut v: i32, du: i32, dv: i32) {
    for px in row.chunks_exact_mut(4) {
        let k = BETWEEN[((u >> 8) & 0xFF) as usize].max(BETWEEN[((v >> 8) & 0xFF) as usize]) as u64;
        let (a, lo, hi) = bilinear_range(src, w, u, v);
        let b = bilinear_lanes(sharp, w, u, v);
        // Lanes hold at most 255 × 256 + 128: no carry between them.
        let x = ((a * (256 - k) + b * k + 0x0080_0080_0080_0080) >> 8) & LANES;
        px.copy_from_slice(&pack(lane_min(lane_max(x, lo), hi)));
        u += du;
        v += dv;
    }
}

const HIGH: u64 = 0x8000_8000_8000_8000;

/// All ones in each 16-bit lane where a ≥ b (lanes of at most 255).
#[inline(always)]
fn lane_ge(a: u64, b: u64) -> u64 {
    ((((a | HIGH) - b) & HIGH) >> 15) * 0xFFFF
}

#[inline(always)]
fn lane_max(a: u64, b: u64) -> u64 {
    let m = lane_ge(a, b);
    (a & m) | (b & !m)
}

#[inline(always)]
fn lane_min(a: u64, b: u64) -> u64 {
    let m = lane_ge(a, b);
    (b & m) | (a & !m)
}

/// [`bilinear_lanes`], with the lanes' minimum and maximum over the four
/// pixels sampled.
#[inline(always)]
fn bilinear_range(src: &[u32], w: usize, u: i32, v: i32) -> (u64, u64, u64) {
    let (px, wts) = neighbours(src, w, u, v);
    let px = px.map(spread);
    let lo = lane_min(lane_min(px[0], px[1]), lane_min(px[2], px[3]));
    let hi = lane_max(lane_max(px[0], px[1]), lane_max(px[2], px[3]));
    (weigh(px, wts), lo, hi)
}

/// How far between pixels a fraction f/256 falls, 4 f (1 − f), in 1/256:
/// 0 on a pixel (the sample is the pixel, exactly), 256 halfway, where
/// bilinear blurs most.
const BETWEEN: [u16; 256] = between_table();

const fn between_table() -> [u16; 256] {
    let mut t = [0u16; 256];
    let mut f = 0;
    while f < 256 {
        t[f] = ((4 * f * (256 - f) + 128) / 256) as u16;
        f += 1;
    }
    t
}

/// Per axis, the sharpening kernel's side taps, −1/SHARP_DIV each (and
/// 1 + 2/SHARP_DIV in the middle): a pattern of period 4 px gains 1.25 ×
/// its contrast, which a half-pixel bilinear sample's 0.71 brings to 0.88.
const SHARP_DIV: i32 = 8;

/// The picture sharpened by a separable [−1/8, 5/4, −1/8] kernel (edges
/// repeated), alpha unchanged; its overshoot at edges is clamped away where
/// it is sampled ([`sharp_loop`]). Packed and padded as the sampler reads
/// it.
fn sharpened(packed: &[u32], w: usize, h: usize) -> Vec<u32> {
    let mut out = packed.to_vec();
    if w == 0 || h == 0 {
        return out;
    }
    let at = |x: usize, y: usize| packed[y * w + x].to_le_bytes();
    // The horizontal pass, in 1/SHARP_DIV, of row y into `row`.
    let horizontal = |y: usize, row: &mut [[i32; 3]]| {
        for (x, out) in row.iter_mut().enumerate() {
            let (l, c, r) = (at(x.saturating_sub(1), y), at(x, y), at((x + 1).min(w - 1), y));
            for ch in 0..3 {
                out[ch] = (SHARP_DIV + 2) * c[ch] as i32 - l[ch] as i32 - r[ch] as i32;
            }
        }
    };
    // Three rows of the horizontal pass at a time (row y in slot y % 3),
    // not the whole picture's: at 12 bytes a pixel, that was three times
    // the picture's own size (576 MB for a 48-megapixel photo).
    let mut ring = vec![[0i32; 3]; 3 * w];
    let slot = |y: usize| (y % 3) * w..(y % 3 + 1) * w;
    for y in 0..h.min(2) {
        horizontal(y, &mut ring[slot(y)]);
    }
    for y in 0..h {
        if y >= 1 && y + 1 < h {
            // Over row y − 2's slot, which no row from y on reads.
            horizontal(y + 1, &mut ring[slot(y + 1)]);
        }
        let (up, mid, down) = (
            &ring[slot(y.saturating_sub(1))],
            &ring[slot(y)],
            &ring[slot((y + 1).min(h - 1))],
        );
        for x in 0..w {
            out[y * w + x] = vertical(up[x], mid[x], down[x], at(x, y));
        }
    }
    out
}

/// The vertical pass of [`sharpened`] at one pixel: its horizontal pass
/// `mid` and those of the rows above and below, back to 8 bits; alpha as
/// the pixel `c` has it.
fn vertical(up: [i32; 3], mid: [i32; 3], down: [i32; 3], mut c: [u8; 4]) -> u32 {
    for ch in 0..3 {
        let s = (SHARP_DIV + 2) * mid[ch] - up[ch] - down[ch];
        let d = SHARP_DIV * SHARP_DIV;
        c[ch] = (s + d / 2).div_euclid(d).clamp(0, 255) as u8;
    }
    u32::from_le_bytes(c)
}

/// The 16-bit lanes (r, b, g, a) of the spread sum, packed back to RGBA.
#[inline(always)]
fn pack(x: u64) -> [u8; 4] {
    ((x as u32 & 0x00FF_00FF) | ((x >> 24) as u32 & 0xFF00_FF00)).to_le_bytes()
}

const LANES: u64 = 0x00FF_00FF_00FF_00FF;

/// The four pixels around (u, v) (16.16 fixed point, pixel-index space) and
/// their bilinear weights, from 8-bit fractions: the weights sum to exactly
/// 256.
#[inline(always)]
fn neighbours(src: &[u32], w: usize, u: i32, v: i32) -> ([u32; 4], [u32; 4]) {
    let (x0, y0) = ((u >> 16) as usize, (v >> 16) as usize);
    let fx = ((u >> 8) & 0xFF) as u32;
    let fy = ((v >> 8) & 0xFF) as u32;
    let i = y0 * w + x0;
    let (top, bottom) = (&src[i..i + 2], &src[i + w..i + w + 2]);
    let w11 = (fx * fy + 128) >> 8;
    (
        [top[0], top[1], bottom[0], bottom[1]],
        [256 + w11 - fx - fy, fx - w11, fy - w11, w11],
    )
}

/// One pixel's channels spread into the 16-bit lanes of a u64 (r, b, g, a).
#[inline(always)]
fn spread(p: u32) -> u64 {
    let p = p as u64;
    (p | (p << 24)) & LANES
}

/// Four spread pixels weighed (weights summing to 256) and rounded: one
/// multiply weighs a whole pixel; a lane holds at most 255 × 256 + 128.
#[inline(always)]
fn weigh(px: [u64; 4], wts: [u32; 4]) -> u64 {
    let mut acc = 0x0080_0080_0080_0080u64;
    for (p, wt) in px.iter().zip(wts) {
        acc += p * wt as u64;
    }
    (acc >> 8) & LANES
}

/// Bilinear sample at (u, v) of pixels of one alpha, left in the 16-bit
/// lanes of a u64 (r, b, g, a), each at most 255.
#[inline(always)]
fn bilinear_lanes(src: &[u32], w: usize, u: i32, v: i32) -> u64 {
    let (px, wts) = neighbours(src, w, u, v);
    weigh(px.map(spread), wts)
}

/// Bilinear sample at (u, v), pixel-index space in 16.16 fixed point, already
/// clamped into the image. Where the four neighbours' alphas differ, colours
/// are weighted by alpha, so transparent pixels do not bleed their
/// (meaningless) colour into the edge.
// Inlined into its span loops: as a call it cost a third of the warp.
#[inline(always)]
fn bilinear(src: &[u32], w: usize, u: i32, v: i32) -> [u8; 4] {
    let (px, wts) = neighbours(src, w, u, v);
    let a0 = px[0] >> 24;
    if px.iter().all(|p| p >> 24 == a0) {
        return pack(weigh(px.map(spread), wts));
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

    /// The sharpening as first written: the whole picture's horizontal pass
    /// held, then the vertical one.
    fn sharpened_whole(packed: &[u32], w: usize, h: usize) -> Vec<u32> {
        let mut out = packed.to_vec();
        let at = |x: usize, y: usize| packed[y * w + x].to_le_bytes();
        let mut rows = vec![[0i32; 3]; w * h];
        for y in 0..h {
            for x in 0..w {
                let (l, c, r) = (at(x.saturating_sub(1), y), at(x, y), at((x + 1).min(w - 1), y));
                for ch in 0..3 {
                    rows[y * w + x][ch] = (SHARP_DIV + 2) * c[ch] as i32 - l[ch] as i32 - r[ch] as i32;
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                out[y * w + x] = vertical(
                    rows[y.saturating_sub(1) * w + x],
                    rows[y * w + x],
                    rows[(y + 1).min(h - 1) * w + x],
                    at(x, y),
                );
            }
        }
        out
    }

    #[test]
    fn sharpening_three_rows_at_a_time_gives_the_whole_pictures_bytes() {
        let mut seed = 0x9e37_79b9u32;
        for (w, h) in [(1, 1), (1, 5), (5, 1), (2, 2), (3, 3), (7, 9), (16, 4)] {
            let mut packed: Vec<u32> = (0..w * h)
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 17;
                    seed ^= seed << 5;
                    seed
                })
                .collect();
            packed.resize(w * h + w + 1, 0);
            assert_eq!(sharpened(&packed, w, h), sharpened_whole(&packed, w, h), "{w}×{h}");
        }
    }

    /// Spans of every length from 1 to 40 (so every tail the lane mask
    /// takes), at random positions and steps (backwards, steep, sub-pixel),
    /// on a random picture half opaque and half of random alphas: the AVX2
    /// loops write the portable loops' bytes.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_loops_write_the_portable_loops_bytes() {
        if !Kernel::Avx2.available() {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        }
        let mut rng = crate::test_rng::Lcg::new(0x9E37_79B9_7F4A_7C15u64);
        let mut next = || rng.next_u32();
        let (w, h) = (67usize, 41usize);
        let mut src: Vec<u32> = (0..w * h)
            .map(|i| {
                let a: u32 = if i % w < w / 2 {
                    255
                } else {
                    [0, 255, next() % 256][next() as usize % 3]
                };
                (next() & 0x00FF_FFFF) | (a << 24)
            })
            .collect();
        src.resize(w * h + w + 1, 0);
        let sharp = sharpened(&src, w, h);
        let (max_u, max_v) = (((w - 1) << 16) as u32, ((h - 1) << 16) as u32);
        let (mut mixed, mut uniform) = (0, 0);
        for trial in 0..6000 {
            let n = 1 + trial % 40;
            let (u0, v0) = ((next() % (max_u + 1)) as i32, (next() % (max_v + 1)) as i32);
            let (u1, v1) = ((next() % (max_u + 1)) as i32, (next() % (max_v + 1)) as i32);
            let steps = (n as i32 - 1).max(1);
            let (du, dv) = ((u1 - u0) / steps, (v1 - v0) / steps);
            let (mut a, mut b) = (vec![0u8; 4 * n], vec![1u8; 4 * n]);
            sharp_loop(&src, &sharp, w, &mut a, u0, v0, du, dv);
            avx2::sharp_span(&src, &sharp, w, &mut b, u0, v0, du, dv);
            assert_eq!(a, b, "sharp, {n} px from ({u0}, {v0}) by ({du}, {dv})");
            span_loop(&src, w, &mut a, u0, v0, du, dv);
            avx2::span(&src, w, &mut b, u0, v0, du, dv);
            assert_eq!(a, b, "bilinear, {n} px from ({u0}, {v0}) by ({du}, {dv})");
            let (x, y) = ((u0 >> 16) as usize, (v0 >> 16) as usize);
            let alphas = [0, 1, w, w + 1].map(|d| src[y * w + x + d] >> 24);
            if alphas.iter().all(|&a| a == alphas[0]) {
                uniform += 1;
            } else {
                mixed += 1;
            }
        }
        // Both of the alpha-weighted loop's paths were taken.
        assert!(mixed > 500 && uniform > 500, "{mixed} mixed, {uniform} uniform");
    }

    #[test]
    fn ceil_index_is_ceil() {
        let mut xs = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1e30, -1e30];
        for i in -2000..2000 {
            let x = i as f32 / 16.0;
            xs.extend([x, x.next_up(), x.next_down()]);
        }
        xs.extend((0..24).flat_map(|e| [(1u32 << e) as f32 + 0.5, 8_388_607.5, 16_777_217.0]));
        for x in xs {
            for limit in [0, 1, 512, 1 << 20, 1 << 40] {
                assert_eq!(ceil_index(x, limit), (x.ceil().max(0.0) as usize).min(limit), "{x}");
            }
        }
    }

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

    /// A fine pattern (a sine of period 4 px across) shifted by half a
    /// pixel: the compensated sample keeps its contrast within 0.85–0.95
    /// of the true shifted sine's, as a Catmull-Rom cubic would; plain
    /// bilinear only 0.71. On whole pixels it is the pixel, exactly.
    #[test]
    fn the_sharpened_mix_keeps_fine_detail_that_bilinear_blurs() {
        let (w, h) = (32usize, 8usize);
        let value = |x: f32| 128.0 + 100.0 * (std::f32::consts::FRAC_PI_2 * x).sin();
        let mut src: Vec<u32> = (0..w * h)
            .map(|i| {
                let g = value((i % w) as f32).round() as u8;
                u32::from_le_bytes([g, g, g, 255])
            })
            .collect();
        src.resize(w * h + w + 1, 0);
        let sharp = sharpened(&src, w, h);
        let sample = |u: i32, v: i32| {
            let mut px = [0u8; 4];
            sharp_loop(&src, &sharp, w, &mut px, u, v, 0, 0);
            px
        };
        let (mut err, mut bilinear_err, mut range) = (0.0f32, 0.0f32, [255u8, 0u8]);
        for x in 4..24 {
            let (u, v) = ((x << 16) + (1 << 15), 3 << 16);
            let c = sample(u, v)[0];
            let b = bilinear(&src, w, u, v)[0];
            let truth = value(x as f32 + 0.5);
            err = err.max((c as f32 - truth).abs());
            bilinear_err = bilinear_err.max((b as f32 - truth).abs());
            range = [range[0].min(c), range[1].max(c)];
        }
        let contrast = (range[1] - range[0]) as f32 / (2.0 * 100.0 * std::f32::consts::FRAC_1_SQRT_2);
        assert!((0.85..=0.95).contains(&contrast), "contrast {contrast}");
        assert!(err < bilinear_err * 0.5, "off by {err}, bilinear by {bilinear_err}");
        for x in 0..31 {
            assert_eq!(sample((x as i32) << 16, 3 << 16), src[3 * w + x].to_le_bytes());
        }
        assert_eq!(BETWEEN[0], 0);
        assert_eq!(BETWEEN[128], 256);
    }

    /// A step edge sampled anywhere across it: no overshoot past either side.
    #[test]
    fn the_sharpened_copy_adds_no_halo() {
        let (w, h) = (16usize, 6usize);
        let mut src: Vec<u32> = (0..w * h)
            .map(|i| {
                let g = if i % w < 8 { 20 } else { 230 };
                u32::from_le_bytes([g, g, g, 255])
            })
            .collect();
        src.resize(w * h + w + 1, 0);
        let sharp = sharpened(&src, w, h);
        for f in 0..16 {
            for x in 0..14 {
                let mut px = [0u8; 4];
                sharp_loop(&src, &sharp, w, &mut px, (x << 16) + (f << 12), 2 << 16, 0, 0);
                assert!((20..=230).contains(&px[0]), "x {x} + {f}/16: {}", px[0]);
            }
        }
    }

    #[test]
    fn bilinear_hits_pixels_and_weights_by_alpha() {
        // 2×1: opaque red, fully transparent green.
        // Rows of 2 plus the padding the sampler may read.
        let src = [
            u32::from_le_bytes([255, 0, 0, 255]),
            u32::from_le_bytes([0, 255, 0, 0]),
            0,
            0,
            0,
        ];
        assert_eq!(bilinear(&src, 2, 0, 0), [255, 0, 0, 255]);
        // Halfway: the transparent neighbour halves alpha but adds no green.
        assert_eq!(bilinear(&src, 2, 1 << 15, 0), [255, 0, 0, 128]);
        // Equal alphas interpolate plainly.
        let grey = [
            u32::from_le_bytes([0, 0, 0, 255]),
            u32::from_le_bytes([200, 100, 50, 255]),
            0,
            0,
            0,
        ];
        assert_eq!(bilinear(&grey, 2, 1 << 15, 0), [100, 50, 25, 255]);
    }
}
