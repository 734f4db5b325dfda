//! Small antialiased drawing helpers: polygons, strokes, ellipses, smooth
//! curves through points, and 8×8 bitmap text (font8x8).
//!
//! Used by the sample-face generator, the mouth interior, `sheet` and
//! `inspect`. Coverage comes from the signed distance to the shape, which is
//! exact enough for one-pixel antialiasing and needs no supersampling.

use glam::Vec2;
use image::RgbaImage;

use crate::picture::Bounds;
use crate::picture::mesh::catmull_rom;

/// Straight-alpha "over": paints `colour` onto `px` with `coverage` (0..1).
pub fn blend(px: &mut [u8], colour: [u8; 4], coverage: f32) {
    let ca = colour[3] as f32 / 255.0 * coverage.clamp(0.0, 1.0);
    if ca <= 0.0 {
        return;
    }
    let da = px[3] as f32 / 255.0;
    let oa = ca + da * (1.0 - ca);
    for k in 0..3 {
        let c = colour[k] as f32 * ca + px[k] as f32 * da * (1.0 - ca);
        px[k] = (c / oa + 0.5).min(255.0) as u8;
    }
    px[3] = (oa * 255.0 + 0.5).min(255.0) as u8;
}

/// Distance from `p` to segment a–b.
pub fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    segment_distance_squared(p, a, b).sqrt()
}

/// [`segment_distance`] squared: a polygon's nearest edge is found without
/// a square root per edge (the root is monotonic and correctly rounded, so
/// the root of the least square is the least root, bit for bit).
fn segment_distance_squared(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance_squared(a + ab * t)
}

/// An open polyline's segments, ready for nearest-point queries: each
/// one's start, vector and squared length (floored at 1e-6), worked out
/// once rather than once a pixel.
pub struct Polyline {
    segments: Vec<(Vec2, Vec2, f32)>,
}

impl Polyline {
    pub fn new(points: &[Vec2]) -> Polyline {
        let segments = points
            .windows(2)
            .map(|w| (w[0], w[1] - w[0], (w[1] - w[0]).length_squared().max(1e-6)))
            .collect();
        Polyline { segments }
    }

    /// The segment nearest to `p` (the first of equally near ones): its
    /// distance, its index and how far along it the nearest point lies
    /// (0–1); `None` for fewer than two points (or none nearer than
    /// infinity). A segment farther
    /// (squared) than the best yet cannot be nearer and takes no square
    /// root; the comparison stays on the roots, ties and all.
    pub fn nearest(&self, p: Vec2) -> Option<(f32, usize, f32)> {
        let (mut best, mut best_sq, mut found) = ((f32::INFINITY, 0, 0.0), f32::INFINITY, false);
        for (k, &(a, ab, len_sq)) in self.segments.iter().enumerate() {
            let t = ((p - a).dot(ab) / len_sq).clamp(0.0, 1.0);
            let d_sq = p.distance_squared(a + ab * t);
            if d_sq > best_sq {
                continue;
            }
            let d = d_sq.sqrt();
            if d < best.0 {
                (best, best_sq, found) = ((d, k, t), d_sq, true);
            }
        }
        found.then_some(best)
    }

    /// Segment `k`'s vector, end minus start.
    pub fn vector(&self, k: usize) -> Vec2 {
        self.segments[k].1
    }
}

/// A colour's luma (Rec. 601 weights), 0–255.
pub fn luma(c: [u8; 4]) -> f32 {
    0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32
}

/// Even-odd point-in-polygon.
pub fn inside(p: Vec2, poly: &[Vec2]) -> bool {
    let mut c = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        if crosses(p, poly[i], poly[j]) {
            c = !c;
        }
        j = i;
    }
    c
}

/// Whether the edge a–b crosses the ray from `p` to the right ([`inside`]'s
/// even-odd test; the order of a and b changes the float near the crossing).
#[inline(always)]
fn crosses(p: Vec2, a: Vec2, b: Vec2) -> bool {
    (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x
}

/// Signed distance to a closed polygon's outline: negative inside
/// (infinite for no points).
///
/// One pass over the edges, each taken as the point before it to the point
/// (the last point's edge to the first comes first): the nearest edge as
/// [`segment_distance`] measures it, and [`inside`]'s crossing test on the
/// same edge the other way round, as it takes it, so that both are the
/// same floats as in two passes.
pub fn signed_distance(p: Vec2, poly: &[Vec2]) -> f32 {
    let Some(&last) = poly.last() else {
        return f32::INFINITY;
    };
    let (mut nearest, mut inside, mut before) = (f32::INFINITY, false, last);
    for &at in poly {
        nearest = nearest.min(segment_distance_squared(p, before, at));
        // As inside() takes the edge: a = `at`, b = the point before it.
        if crosses(p, at, before) {
            inside = !inside;
        }
        before = at;
    }
    let d = nearest.sqrt();
    if inside { -d } else { d }
}

/// Pixel bounding box of points grown by `pad`, clipped to the image:
/// (x0, y0, x1, y1), half-open.
pub fn bbox(img: &RgbaImage, pts: &[Vec2], pad: f32) -> (u32, u32, u32, u32) {
    let b = Bounds::of_points(pts, pad, img.width(), img.height());
    (b.x0, b.y0, b.x1, b.y1)
}

/// Fills a closed polygon with antialiased edges.
pub fn fill_polygon(img: &mut RgbaImage, poly: &[Vec2], colour: [u8; 4]) {
    let (x0, y0, x1, y1) = bbox(img, poly, 1.0);
    for y in y0..y1 {
        for x in x0..x1 {
            let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let cov = 0.5 - signed_distance(c, poly);
            if cov > 0.0 {
                blend(&mut img.get_pixel_mut(x, y).0, colour, cov);
            }
        }
    }
}

/// Strokes a polyline of `width` pixels.
pub fn stroke(img: &mut RgbaImage, pts: &[Vec2], closed: bool, width: f32, colour: [u8; 4]) {
    if pts.len() < 2 {
        return;
    }
    let (x0, y0, x1, y1) = bbox(img, pts, width + 1.0);
    let n = if closed { pts.len() } else { pts.len() - 1 };
    for y in y0..y1 {
        for x in x0..x1 {
            let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let d = (0..n)
                .map(|i| segment_distance(c, pts[i], pts[(i + 1) % pts.len()]))
                .fold(f32::INFINITY, f32::min);
            let cov = width * 0.5 + 0.5 - d;
            if cov > 0.0 {
                blend(&mut img.get_pixel_mut(x, y).0, colour, cov);
            }
        }
    }
}

/// A line from `a` to `b`, one pixel wide (fast: walks the line, no bbox scan).
pub fn line(img: &mut RgbaImage, a: Vec2, b: Vec2, colour: [u8; 4]) {
    let steps = (a.distance(b) * 1.5).ceil().max(1.0) as usize;
    for k in 0..=steps {
        let p = a.lerp(b, k as f32 / steps as f32);
        if p.x >= 0.0 && p.y >= 0.0 && (p.x as u32) < img.width() && (p.y as u32) < img.height() {
            blend(&mut img.get_pixel_mut(p.x as u32, p.y as u32).0, colour, 0.6);
        }
    }
}

/// An ellipse as a polygon.
pub fn ellipse(c: Vec2, rx: f32, ry: f32) -> Vec<Vec2> {
    (0..72)
        .map(|k| {
            let t = k as f32 / 72.0 * std::f32::consts::TAU;
            c + Vec2::new(rx * t.cos(), ry * t.sin())
        })
        .collect()
}

/// A smooth closed curve through `pts` (uniform Catmull-Rom).
pub fn smooth_closed(pts: &[Vec2], per_span: usize) -> Vec<Vec2> {
    let n = pts.len();
    let mut out = Vec::with_capacity(n * per_span);
    for i in 0..n {
        let (p0, p1, p2, p3) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n], pts[(i + 2) % n]);
        for k in 0..per_span {
            out.push(catmull_rom(p0, p1, p2, p3, k as f32 / per_span as f32));
        }
    }
    out
}

/// A smooth open curve through `pts`, ends included.
pub fn smooth_open(pts: &[Vec2], per_span: usize) -> Vec<Vec2> {
    let n = pts.len();
    let mut out = Vec::new();
    for i in 0..n - 1 {
        let p0 = if i == 0 { pts[0] * 2.0 - pts[1] } else { pts[i - 1] };
        let p3 = if i + 2 < n {
            pts[i + 2]
        } else {
            pts[n - 1] * 2.0 - pts[n - 2]
        };
        for k in 0..per_span {
            out.push(catmull_rom(p0, pts[i], pts[i + 1], p3, k as f32 / per_span as f32));
        }
    }
    out.push(pts[n - 1]);
    out
}

/// Draws `text` with its top-left corner at (x, y), each font pixel `scale`
/// image pixels wide.
pub fn text(img: &mut RgbaImage, x: i32, y: i32, scale: u32, colour: [u8; 4], s: &str) {
    use font8x8::UnicodeFonts;
    for (i, ch) in s.chars().enumerate() {
        let glyph = font8x8::BASIC_FONTS.get(ch).unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = x + ((i * 8 + col) as u32 * scale + dx) as i32;
                        let py = y + (row as u32 * scale + dy) as i32;
                        if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                            blend(&mut img.get_pixel_mut(px as u32, py as u32).0, colour, 1.0);
                        }
                    }
                }
            }
        }
    }
}

/// Width in pixels of `s` drawn at `scale`.
pub fn text_width(s: &str, scale: u32) -> u32 {
    s.chars().count() as u32 * 8 * scale
}

/// Fills each `(polygon, colour)` of `layers` in order on a layer of its
/// own, clipped to the polygon `clip`, and blends that layer over `img` (an
/// iris and its pupil inside the eye's white, say).
pub fn fill_clipped(img: &mut RgbaImage, layers: &[(Vec<Vec2>, [u8; 4])], clip: &[Vec2]) {
    let (w, h) = img.dimensions();
    let mut layer = RgbaImage::new(w, h);
    for (poly, colour) in layers {
        fill_polygon(&mut layer, poly, *colour);
    }
    let mut mask = RgbaImage::new(w, h);
    fill_polygon(&mut mask, clip, [255, 255, 255, 255]);
    for (dst, (src, m)) in img.pixels_mut().zip(layer.pixels().zip(mask.pixels())) {
        let mut c = src.0;
        c[3] = (c[3] as u32 * m.0[3] as u32 / 255) as u8;
        blend(&mut dst.0, c, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-pass definition: the least distance to each edge i → i + 1
    /// (wrapping), negated where the even-odd test puts `p` inside.
    fn two_passes(p: Vec2, poly: &[Vec2]) -> f32 {
        let d = (0..poly.len())
            .map(|i| segment_distance_squared(p, poly[i], poly[(i + 1) % poly.len()]))
            .fold(f32::INFINITY, f32::min)
            .sqrt();
        if inside(p, poly) { -d } else { d }
    }

    #[test]
    fn one_pass_signed_distance_is_the_two_passes_bit_for_bit() {
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut next = move || rng.unit();
        let mut inside_seen = (0, 0);
        for round in 0..400 {
            let n = 1 + round % 13;
            // Points on a coarse grid repeat and line up (zero-length and
            // collinear edges, points on edges), as well as falling anywhere.
            let coarse = round % 3 == 0;
            let point = |next: &mut dyn FnMut() -> f32| {
                let v = Vec2::new(next() * 40.0, next() * 40.0);
                if coarse { v.round() } else { v }
            };
            let poly: Vec<Vec2> = (0..n).map(|_| point(&mut next)).collect();
            // Points exactly on an edge's crossing of their row, as the
            // even-odd test computes it, and an ulp either side: where the
            // order of an edge's ends would change the answer.
            for k in 0..n {
                let (a, b) = (poly[k], poly[(k + n - 1) % n]);
                if a.y == b.y {
                    continue;
                }
                let y = a.y.min(b.y) + (a.y - b.y).abs() * next();
                let x = (b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x;
                for x in [x, x.next_down(), x.next_up()] {
                    let p = Vec2::new(x, y);
                    let (got, want) = (signed_distance(p, &poly), two_passes(p, &poly));
                    assert_eq!(got.to_bits(), want.to_bits(), "p {p} poly {poly:?}: {got} ≠ {want}");
                }
            }
            for _ in 0..50 {
                let p = point(&mut next)
                    + if coarse {
                        Vec2::splat(0.5) * (round % 2) as f32
                    } else {
                        Vec2::ZERO
                    };
                let (got, want) = (signed_distance(p, &poly), two_passes(p, &poly));
                assert_eq!(got.to_bits(), want.to_bits(), "p {p} poly {poly:?}: {got} ≠ {want}");
                if got < 0.0 {
                    inside_seen.0 += 1;
                } else {
                    inside_seen.1 += 1;
                }
            }
        }
        assert!(inside_seen.0 > 1000 && inside_seen.1 > 1000, "{inside_seen:?}");
        assert_eq!(signed_distance(Vec2::ZERO, &[]), f32::INFINITY);
    }
}
