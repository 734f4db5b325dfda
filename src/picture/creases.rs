//! Creases as shading (docs/rendering.md): the folds that make an expression
//! read — the nasolabial folds of a smile, the glabella's vertical lines when
//! the brows squeeze or drop, the forehead's lines when they rise — which a
//! geometric warp cannot make. Each crease is a soft dark line placed from
//! the posed points, multiplied into the frame in linear light, as deep as
//! the pose drives it ([`depths`]) times its strength in `rig.toml`.
//!
//! Takes the neutral face and the posed points; paints into the warped frame.
//! A pose that drives no crease paints nothing, so neutral stays exactly
//! neutral.

use glam::Vec2;
use image::RgbaImage;

use crate::face::{Face, N_POINTS};
use crate::picture::Bounds;
use crate::picture::draw::Polyline;

/// The creases, in the order [`depths`] gives them.
pub const NAMES: [&str; COUNT] = [
    "right nasolabial",
    "left nasolabial",
    "glabella",
    "forehead",
    "right crow's feet",
    "left crow's feet",
];

/// How many creases there are.
pub const COUNT: usize = 6;

/// Below this depth a crease is not painted.
const MIN_DEPTH: f32 = 0.004;

/// How deep each crease is for posed `points`, before its strength: 0 (not
/// at all) to 1 (as deep as it gets). A nasolabial fold deepens as its
/// mouth corner rises (fully at 0.3 × MH), the glabella as the inner brows
/// squeeze together (fully at 12 % of their distance) or drop (fully at
/// 0.3 × BRH), the forehead as the brows rise (fully at 0.5 × BRH), the
/// crow's feet at an eye's outer corner as its lower lid rises (fully at a
/// third of the eye's opening) or its mouth corner does (at 0.3 × MH, half).
pub fn drives(face: &Face, points: &[Vec2; N_POINTS]) -> [f32; COUNT] {
    let l = &face.landmarks;
    let u = &face.fapu;
    let up = face.axes.up;
    let lift = |id: u8| (points[id as usize - 1] - l.get(id)).dot(up);
    let unit = |x: f32| x.clamp(0.0, 1.0);
    let mh = u.mh.max(1e-3);
    let brh = ((u.brh[0] + u.brh[1]) * 0.5).max(1e-3);
    let inner = l.get(19).distance(l.get(24)).max(1e-3);
    let squeeze = (inner - points[18].distance(points[23])) / inner;
    let drop = -(lift(19) + lift(24)) * 0.5;
    // A lower lid's rise against a third of its eye's opening.
    let squint = |lower: [u8; 2], upper: [u8; 2]| {
        let open = ((l.get(upper[0]) + l.get(upper[1])) - (l.get(lower[0]) + l.get(lower[1]))).dot(up) * 0.5;
        (lift(lower[0]) + lift(lower[1])) * 0.5 / (open / 3.0).max(1e-3)
    };
    let smile = [lift(51) / (0.3 * mh), lift(55) / (0.3 * mh)];
    [
        unit(smile[0]),
        unit(smile[1]),
        unit((squeeze / 0.12).max(drop / (0.3 * brh))),
        unit((lift(18) + lift(23)) * 0.5 / (0.5 * brh)),
        unit(squint([31, 32], [28, 29]).max(0.5 * smile[0])),
        unit(squint([37, 38], [34, 35]).max(0.5 * smile[1])),
    ]
}

/// [`drives`] times each crease's strength (`strengths`: nasolabial,
/// glabella, forehead, crow's feet, from `rig.toml`).
pub fn depths(face: &Face, strengths: [f32; 4], points: &[Vec2; N_POINTS]) -> [f32; COUNT] {
    let d = drives(face, points);
    let s = strengths;
    [
        d[0] * s[0],
        d[1] * s[0],
        d[2] * s[1],
        d[3] * s[2],
        d[4] * s[3],
        d[5] * s[3],
    ]
}

/// One crease: a polyline, its half-width (the Gaussian's σ, px), its depth.
#[derive(Debug, Clone, PartialEq)]
struct Line {
    pts: Vec<Vec2>,
    sigma: f32,
    depth: f32,
}

/// The pixels a drawn line darkens, at most: those within 3 σ of its
/// points' box (none for a line too shallow to draw).
fn drawn_box(line: &Line, w: u32, h: u32) -> Bounds {
    if line.depth < MIN_DEPTH {
        return Bounds::EMPTY;
    }
    let reach = 3.0 * line.sigma;
    let lo = line.pts.iter().fold(Vec2::splat(f32::INFINITY), |a, &b| a.min(b)) - Vec2::splat(reach);
    let hi = line.pts.iter().fold(Vec2::splat(f32::NEG_INFINITY), |a, &b| a.max(b)) + Vec2::splat(reach);
    Bounds {
        x0: lo.x.max(0.0) as u32,
        y0: lo.y.max(0.0) as u32,
        x1: (hi.x.max(0.0) as u32 + 1).min(w),
        y1: (hi.y.max(0.0) as u32 + 1).min(h),
    }
    .meet(Bounds::whole(w, h))
}

/// Every pixel where [`paint`] for (`points`, `depths`) and for
/// (`points_b`, `depths_b`) may differ: the boxes of the lines that differ,
/// as drawn in either.
pub fn changed(
    face: &Face,
    (points, depths): (&[Vec2; N_POINTS], [f32; COUNT]),
    (points_b, depths_b): (&[Vec2; N_POINTS], [f32; COUNT]),
    w: u32,
    h: u32,
) -> Bounds {
    let (a, b) = (lines(face, points, depths), lines(face, points_b, depths_b));
    let drawn = |l: &Line| drawn_box(l, w, h);
    if a.len() != b.len() {
        return a.iter().chain(&b).map(drawn).fold(Bounds::EMPTY, Bounds::union);
    }
    a.iter()
        .zip(&b)
        .filter(|(p, q)| p != q)
        .map(|(p, q)| drawn(p).union(drawn(q)))
        .fold(Bounds::EMPTY, Bounds::union)
}

/// The crease lines for posed `points` at `depths`.
fn lines(face: &Face, points: &[Vec2; N_POINTS], depths: [f32; COUNT]) -> Vec<Line> {
    let p = |id: u8| points[id as usize - 1];
    let (up, h) = (face.axes.up, face.axes.horizontal);
    let u = &face.fapu;
    let (mw, mns) = (u.mw.max(1.0), u.mns.max(1.0));
    let sigma = (0.012 * mw).max(0.8);
    let mut out = Vec::new();
    // Nasolabial: from beside the nose wing, bowing outward, to beyond the
    // mouth corner. The subject's right is the image's left (−h).
    for (k, (wing, corner, outward)) in [(42u8, 51u8, -h), (46, 55, h)].into_iter().enumerate() {
        let start = p(wing) + outward * (0.1 * mw) + up * (0.2 * mns);
        let end = p(corner) + outward * (0.1 * mw) - up * (0.45 * mns);
        let mid = (start + end) * 0.5 + outward * (0.07 * mw);
        out.push(Line {
            pts: bend(start, mid, end),
            sigma,
            depth: depths[k],
        });
    }
    // Glabella: two short upright lines between the inner brow tips.
    let (r, l) = (p(19), p(24));
    let span = r.distance(l);
    for t in [0.38, 0.62] {
        let base = r + (l - r) * t;
        out.push(Line {
            pts: vec![base - up * (0.05 * span), base + up * (0.35 * span)],
            sigma: sigma * 0.8,
            depth: depths[2],
        });
    }
    // Forehead: two arcs above the brows, between their middles.
    let (a, b) = (p(18), p(23));
    let rise = (p(1) - (a + b) * 0.5).dot(up).max(1.0);
    for k in [0.3, 0.5] {
        let (s, e) = (a + up * (k * rise), b + up * (k * rise));
        out.push(Line {
            pts: bend(s, (s + e) * 0.5 + up * (0.08 * rise), e),
            sigma: sigma * 1.2,
            depth: depths[3],
        });
    }
    // Crow's feet: three short rays fanning out from each eye's outer
    // corner, a little beyond it, the middle one along the eye's line.
    for (k, (corner, inner, outward)) in [(27u8, 30u8, -h), (36, 33, h)].into_iter().enumerate() {
        let eye = p(corner).distance(p(inner)).max(1.0);
        let start = p(corner) + outward * (0.07 * eye);
        for tilt in [-0.45f32, 0.0, 0.45] {
            let dir = (outward + up * tilt).normalize_or_zero();
            out.push(Line {
                pts: vec![start + dir * (0.02 * eye), start + dir * (0.3 * eye)],
                sigma: sigma * 0.8,
                depth: depths[4 + k],
            });
        }
    }
    out
}

/// A smooth curve through three points (a quadratic Bézier with its middle
/// control point placed so the curve passes through `mid`), 8 segments.
fn bend(a: Vec2, mid: Vec2, b: Vec2) -> Vec<Vec2> {
    let c = mid * 2.0 - (a + b) * 0.5;
    (0..=8)
        .map(|k| {
            let t = k as f32 / 8.0;
            a * (1.0 - t) * (1.0 - t) + c * 2.0 * t * (1.0 - t) + b * t * t
        })
        .collect()
}

/// sRGB level → linear light (0..1), and linear light in 1/4095 → sRGB
/// level: tables made once.
struct Tables {
    linear: [f32; 256],
    srgb: Vec<u8>,
}

fn tables() -> &'static Tables {
    static TABLES: std::sync::OnceLock<Tables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let mut linear = [0.0f32; 256];
        for (c, l) in linear.iter_mut().enumerate() {
            let s = c as f32 / 255.0;
            *l = if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            };
        }
        let srgb = (0..4096)
            .map(|k| {
                let x = k as f32 / 4095.0;
                let s = if x <= 0.003_130_8 {
                    x * 12.92
                } else {
                    1.055 * x.powf(1.0 / 2.4) - 0.055
                };
                (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
            })
            .collect();
        Tables { linear, srgb }
    })
}

/// Paints the creases at `depths` ([`depths`]) for posed `points`, only
/// the pixels in `clip` (each as a whole frame's painting paints it).
pub fn paint(face: &Face, points: &[Vec2; N_POINTS], depths: [f32; COUNT], frame: &mut RgbaImage, clip: Bounds) {
    if depths.iter().all(|&d| d < MIN_DEPTH) {
        return;
    }
    let (w, h) = frame.dimensions();
    let t = tables();
    for line in lines(face, points, depths) {
        let reach = 3.0 * line.sigma;
        let b = drawn_box(&line, w, h).meet(clip);
        if b.is_empty() {
            continue;
        }
        // Arc length along the line, to taper its ends.
        let mut at = vec![0.0f32];
        for s in line.pts.windows(2) {
            at.push(at.last().unwrap() + s[0].distance(s[1]));
        }
        let length = at.last().copied().unwrap_or(0.0).max(1e-3);
        let polyline = Polyline::new(&line.pts);
        // Each segment's box, a pixel wider than the reach (more than any
        // float error): a pixel centre outside every box it shares rows
        // with is farther than the reach from the line, so is skipped as
        // the test below would skip it. Most of a slanted line's box is.
        let margin = reach + 1.0;
        let boxes: Vec<(Vec2, Vec2)> = line
            .pts
            .windows(2)
            .map(|s| {
                (
                    s[0].min(s[1]) - Vec2::splat(margin),
                    s[0].max(s[1]) + Vec2::splat(margin),
                )
            })
            .collect();
        for y in b.y0..b.y1 {
            let yc = y as f32 + 0.5;
            let (lo, hi) = boxes
                .iter()
                .filter(|(lo, hi)| (lo.y..=hi.y).contains(&yc))
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), (lo, hi)| {
                    (l.min(lo.x), h.max(hi.x))
                });
            // Centres x + 0.5 in [lo, hi].
            let x0 = ((lo - 0.5).max(0.0) as u32).max(b.x0);
            let x1 = ((hi.max(0.0) as u32).saturating_add(1)).min(b.x1);
            for x in x0..x1 {
                let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // Nearest point of the polyline: distance and where along.
                let Some((best, k, part)) = polyline.nearest(q) else {
                    continue;
                };
                if best > reach {
                    continue;
                }
                let along = (at[k] + part * polyline.vector(k).length()) / length;
                let taper = (std::f32::consts::PI * along).sin().max(0.0).sqrt();
                let k = line.depth * taper * (-0.5 * (best / line.sigma).powi(2)).exp();
                if k < 1.0 / 512.0 {
                    continue;
                }
                let keep = (1.0 - k) * 4095.0;
                let px = &mut frame.get_pixel_mut(x, y).0;
                for c in &mut px[..3] {
                    // Rounded to the nearest of 4096 linear levels; no
                    // darkened level rounds above where it was.
                    let darker = t.srgb[((t.linear[*c as usize] * keep) + 0.5) as usize];
                    *c = darker.min(*c);
                }
            }
        }
    }
}
