//! Closing eyes cover the eyeball instead of squashing it
//! (docs/rendering.md, "Eyelids"). mien has one picture, not an eyeball
//! layer under a lid layer, so it emulates the two: after the warp, the
//! part of each eye's opening that is still open is drawn again from the
//! neutral picture as it was, moved only as the eye's corners move (the
//! iris and the eye whites keep their shape and are clipped by the lids);
//! what the lid has covered shows the warped lid, whose lash band
//! (mesh::LASH_BAND) slides down with it. An eye that opens wider than
//! neutral keeps the warp (the eyeball stretched), and an eye whose lids
//! have not moved is left as the warp drew it, so neutral stays exact.
//! From half closed on, a lash line is drawn along the lid's edge, tapered
//! to the corners, in the lashes' colour (the darkest along the neutral
//! lid line), fully at full closure.

use glam::Vec2;
use image::RgbaImage;

use super::Bounds;
use super::draw::{Polyline, bbox, blend, luma, signed_distance, smooth_open};
use super::mesh::Mesh;
use super::warp::{Source, sample};

/// The eye's opening for vertex positions `v`: the upper lid line corner to
/// corner, then the lower one back.
fn opening(chains: &(Vec<u32>, Vec<u32>), v: &[Vec2]) -> Vec<Vec2> {
    chains
        .0
        .iter()
        .chain(chains.1.iter().skip(1).take(chains.1.len().saturating_sub(2)))
        .map(|&i| v[i as usize])
        .collect()
}

/// Twice the area of a polygon (positive either way round).
fn area(poly: &[Vec2]) -> f32 {
    (0..poly.len())
        .map(|i| poly[i].perp_dot(poly[(i + 1) % poly.len()]))
        .sum::<f32>()
        .abs()
}

/// The similarity (rotation, scale, shift) that takes `a0`, `b0` to `a1`,
/// `b1`, as a function; its inverse too.
fn similarity(a0: Vec2, b0: Vec2, a1: Vec2, b1: Vec2) -> (Vec2, Vec2, Vec2) {
    let (d0, d1) = (b0 - a0, b1 - a1);
    let l = d0.length_squared().max(1e-6);
    // d1 = R d0 with R = [[c, -s], [s, c]].
    let c = d0.dot(d1) / l;
    let s = d0.perp_dot(d1) / l;
    (Vec2::new(c, s), a0, a1)
}

/// `v` rotated and scaled by the complex number `rot`.
fn rotate(rot: Vec2, v: Vec2) -> Vec2 {
    Vec2::new(rot.x * v.x - rot.y * v.y, rot.y * v.x + rot.x * v.y)
}

/// Each eye's lash colour (see [`paint`]), taken once per face. `covers`
/// are the eyes' lid skin and white ([`cover_colours`]): an eye drawn
/// without lashes or an outline (its darkest pixels are skin) gets a lash
/// line of its skin at [`NO_LASHES_SHADE`] of its light instead, so a shut
/// eye still reads as a shut eye rather than as no eye.
pub fn lash_colours(source: &Source, mesh: &Mesh, covers: &[([u8; 4], [u8; 4]); 2]) -> [[u8; 4]; 2] {
    std::array::from_fn(|k| {
        let lid: Vec<Vec2> = mesh.eyes()[k].0.iter().map(|&i| mesh.vertices()[i as usize]).collect();
        let lash = lash_colour(source, &lid);
        let skin = covers[k].0;
        if luma(lash) > LASHES_DARKER * luma(skin) {
            let mut c = skin.map(|v| (v as f32 * NO_LASHES_SHADE).round() as u8);
            c[3] = 255;
            c
        } else {
            lash
        }
    })
}

/// Lashes darker than this share of the lid skin's luma count as drawn.
const LASHES_DARKER: f32 = 0.75;

/// The lash line of an eye drawn without lashes: its lid skin at this
/// share of its light.
pub const NO_LASHES_SHADE: f32 = 0.45;

/// Each eye's lid skin and eye white, taken once per face: the skin is the
/// 65th percentile (by luma) of a ring 3–6 px around the eye's opening
/// (lighter than lashes and brows, darker than highlights); the white is
/// the mean of the opening's brightest quarter.
pub fn cover_colours(source: &Source, mesh: &Mesh) -> [([u8; 4], [u8; 4]); 2] {
    let luma = |c: &[u8; 4]| c[0] as u32 * 299 + c[1] as u32 * 587 + c[2] as u32 * 114;
    let image = &source.image;
    mesh.eyes().clone().map(|chains| {
        let was = opening(&chains, mesh.vertices());
        let (x0, y0, x1, y1) = bbox(image, &was, 7.0);
        let (mut ring, mut inside) = (Vec::new(), Vec::new());
        for y in y0..y1 {
            for x in x0..x1 {
                let d = signed_distance(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &was);
                let c = image.get_pixel(x, y).0;
                if (3.0..6.0).contains(&d) {
                    ring.push(c);
                } else if d < -0.5 {
                    inside.push(c);
                }
            }
        }
        ring.sort_by_key(luma);
        inside.sort_by_key(|c| std::cmp::Reverse(luma(c)));
        let skin = ring.get(ring.len() * 65 / 100).copied().unwrap_or([0; 4]);
        let top = &inside[..inside.len() / 4];
        let mut white = [0u8; 4];
        if !top.is_empty() {
            for (k, w) in white.iter_mut().enumerate() {
                *w = (top.iter().map(|c| c[k] as u32).sum::<u32>() / top.len() as u32) as u8;
            }
        }
        (skin, white)
    })
}

/// How far past the drawn opening (px) a shut eye's leftover white is
/// covered with lid skin.
const COVER_REACH: f32 = 2.5;

/// How far apart (sum of the RGB differences) an eye's white and its skin
/// must be for leftover white to be covered.
const COVER_CONTRAST: f32 = 100.0;

/// One closing eye's drawing for a pose: what [`paint`] draws, and the
/// boxes it draws in ([`reach`]).
struct Closing {
    /// The neutral and the posed opening.
    was: Vec<Vec2>,
    now: Vec<Vec2>,
    /// The similarity taking the neutral corners to the posed ones.
    rot: Vec2,
    from: Vec2,
    to: Vec2,
    /// How far shut, 0–1, by area.
    closed: f32,
    /// The posed upper lid, and the neutral corners' distance.
    lid: Vec<Vec2>,
    width: f32,
}

impl Closing {
    /// Eye `chains`'s drawing for `posed`, if its lids moved and it closes.
    fn of(chains: &(Vec<u32>, Vec<u32>), neutral: &[Vec2], posed: &[Vec2]) -> Option<Closing> {
        let moved = chains
            .0
            .iter()
            .chain(&chains.1)
            .any(|&i| posed[i as usize] != neutral[i as usize]);
        if !moved {
            return None;
        }
        let (was, now) = (opening(chains, neutral), opening(chains, posed));
        if area(&now) >= area(&was) * 0.98 {
            // Opening wider (or barely closing): the warp's stretch.
            return None;
        }
        let (first, last) = (chains.0[0] as usize, chains.0[chains.0.len() - 1] as usize);
        let (rot, from, to) = similarity(neutral[first], neutral[last], posed[first], posed[last]);
        let closed = 1.0 - area(&now) / area(&was).max(1e-3);
        Some(Closing {
            was,
            now,
            rot,
            from,
            to,
            closed,
            lid: chains.0.iter().map(|&i| posed[i as usize]).collect(),
            width: neutral[first].distance(neutral[last]),
        })
    }

    /// Posed → neutral: p0 = from + R⁻¹ (p − to), R⁻¹ = Rᵀ / |R|².
    fn back(&self, p: Vec2) -> Vec2 {
        let (rot, k) = (self.rot, self.rot.length_squared().max(1e-6));
        let d = p - self.to;
        self.from + Vec2::new(rot.x * d.x + rot.y * d.y, -rot.y * d.x + rot.x * d.y) / k
    }

    /// The box of the open part drawn again (none for a shut eye).
    fn open_box(&self, w: u32, h: u32) -> Bounds {
        if area(&self.now) < 0.5 {
            Bounds::EMPTY
        } else {
            Bounds::of_points(&self.now, 1.0, w, h)
        }
    }

    /// How far the white left around the opening turns to skin, 0–1.
    fn shut(&self) -> f32 {
        ((self.closed - 0.85) / 0.15).clamp(0.0, 1.0)
    }

    /// The box where the white left turns to skin, and the neutral eye
    /// placed there.
    fn cover_box(&self, w: u32, h: u32) -> (Bounds, Vec<Vec2>) {
        let reach: Vec<Vec2> = self
            .was
            .iter()
            .map(|&q| self.to + rotate(self.rot, q - self.from))
            .collect();
        (Bounds::of_points(&reach, COVER_REACH + 1.0, w, h), reach)
    }

    /// How strong the lash line is, 0–1.
    fn lash_strength(&self) -> f32 {
        ((self.closed - 0.5) / 0.45).clamp(0.0, 1.0)
    }

    /// Every pixel [`paint`] may change for this eye.
    fn reach(&self, w: u32, h: u32, apart: f32) -> Bounds {
        let mut b = self.open_box(w, h);
        if self.shut() > 0.0 && apart >= COVER_CONTRAST {
            b = b.union(self.cover_box(w, h).0);
        }
        if self.lash_strength() > 0.0 {
            b = b.union(lash_box(&self.lid, self.width, w, h).0);
        }
        b
    }
}

/// The colour distance of a white from a skin (the sum of the channels').
fn colour_distance(a: [u8; 4], b: [u8; 4]) -> f32 {
    (0..3).map(|k| (a[k] as f32 - b[k] as f32).abs()).sum::<f32>()
}

/// Every pixel [`paint`] may change for `posed`: nothing where no eye
/// closes.
pub fn reach(mesh: &Mesh, covers: &[([u8; 4], [u8; 4]); 2], posed: &[Vec2], w: u32, h: u32) -> Bounds {
    let neutral = mesh.vertices();
    mesh.eyes()
        .iter()
        .zip(covers)
        .filter_map(|(chains, &(skin, white))| {
            Closing::of(chains, neutral, posed).map(|c| c.reach(w, h, colour_distance(white, skin)))
        })
        .fold(Bounds::EMPTY, Bounds::union)
}

/// What [`paint`] reads of a pose: each eye's lid vertices.
pub fn inputs(mesh: &Mesh, posed: &[Vec2]) -> Vec<Vec2> {
    mesh.eyes()
        .iter()
        .flat_map(|chains| chains.0.iter().chain(&chains.1))
        .map(|&i| posed[i as usize])
        .collect()
}

/// Draws, in `out`, each closing eye's still open part from the neutral
/// picture (see the module's comment). `posed`: the posed mesh vertices;
/// `lashes`: [`lash_colours`]; `covers`: [`cover_colours`]. Only the
/// pixels in `clip` are written (each as a whole frame's drawing writes it).
pub fn paint(
    source: &Source,
    mesh: &Mesh,
    lashes: &[[u8; 4]; 2],
    covers: &[([u8; 4], [u8; 4]); 2],
    posed: &[Vec2],
    out: &mut RgbaImage,
    clip: Bounds,
) {
    let neutral = mesh.vertices();
    let (w, h) = out.dimensions();
    for ((chains, &lash), &(skin, white)) in mesh.eyes().iter().zip(lashes).zip(covers) {
        let Some(eye) = Closing::of(chains, neutral, posed) else {
            continue;
        };
        let (was, now) = (&eye.was, &eye.now);
        let b = eye.open_box(w, h).meet(clip);
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // Antialiased edge: a pixel's share inside the opening, and
                // inside where the eyeball was (a lid that moved out shows
                // the warp there).
                let open = (0.5 - signed_distance(p, now)).clamp(0.0, 1.0);
                if open <= 0.0 {
                    continue;
                }
                let q = eye.back(p);
                let cover = open * (0.5 - signed_distance(q, was)).clamp(0.0, 1.0);
                if cover <= 0.0 {
                    continue;
                }
                let c = sample(source, q);
                let px = &mut out.get_pixel_mut(x, y).0;
                for (o, n) in px.iter_mut().zip(c) {
                    *o = (*o as f32 + (n as f32 - *o as f32) * cover).round() as u8;
                }
            }
        }
        // Nearly shut: what still looks like the eye white around the drawn
        // opening (a round eye white reaching past the lid curves near the
        // corners, stretched by the skin triangles there) turns to the
        // lid's skin, so a shut eye shows no white.
        let shut = eye.shut();
        // Only where the white stands out from the skin (a drawn eye; on a
        // photo the two are near and a flat patch of skin would show).
        let apart = colour_distance(white, skin);
        if shut > 0.0 && apart >= COVER_CONTRAST {
            let b = eye.cover_box(w, h).0.meet(clip);
            for y in b.y0..b.y1 {
                for x in b.x0..b.x1 {
                    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    if signed_distance(eye.back(p), was) > COVER_REACH {
                        continue;
                    }
                    let px = &mut out.get_pixel_mut(x, y).0;
                    let dw = colour_distance(*px, white);
                    // Fully where the pixel is within 70 % of the way from the
                    // white to the skin (an antialiased edge), not at all from
                    // 95 % on (skin itself is 100 %).
                    let w = shut * ((0.95 - dw / apart) * 4.0).clamp(0.0, 1.0);
                    if w > 0.0 {
                        for k in 0..3 {
                            px[k] = (px[k] as f32 + (skin[k] as f32 - px[k] as f32) * w).round() as u8;
                        }
                    }
                }
            }
        }
        let strength = eye.lash_strength();
        if strength > 0.0 {
            lash_line(out, &eye.lid, lash, eye.width, strength, clip);
        }
    }
}

/// The lashes' colour: the darkest of the neutral picture's pixels along
/// the lid line `lid` and a little above it.
fn lash_colour(source: &Source, lid: &[Vec2]) -> [u8; 4] {
    let curve = smooth_open(lid, 6);
    let width = lid[0].distance(lid[lid.len() - 1]);
    let up = (lid[lid.len() / 2] - (lid[0] + lid[lid.len() - 1]) * 0.5).normalize_or_zero();
    let mut samples: Vec<[u8; 4]> = curve[1..curve.len() - 1]
        .iter()
        .flat_map(|&p| (0..4).map(move |k| p + up * (k as f32 * 0.03 * width)))
        .map(|p| sample(source, p))
        .filter(|c| c[3] > 0)
        .collect();
    samples.sort_by_key(|c| c[0] as u32 * 299 + c[1] as u32 * 587 + c[2] as u32 * 114);
    // The 10th percentile, not the very darkest (a stray pixel).
    let mut c = samples.get(samples.len() / 10).copied().unwrap_or([40, 30, 30, 255]);
    c[3] = 255;
    c
}

/// The lash line's curve and thickness, and its box.
fn lash_box(lid: &[Vec2], width: f32, w: u32, h: u32) -> (Bounds, Vec<Vec2>, f32) {
    // The lid's vertices are curve points already: a little smoothing.
    let curve = smooth_open(lid, 2);
    let thick = (0.06 * width).max(1.2);
    (Bounds::of_points(&curve, thick + 1.0, w, h), curve, thick)
}

/// A tapered, antialiased line along `lid` (its ends at the eye's corners):
/// `strength` × full opacity, up to 6 % of the eye's `width` thick in the
/// middle, thinning to nothing at the corners.
fn lash_line(out: &mut RgbaImage, lid: &[Vec2], colour: [u8; 4], width: f32, strength: f32, clip: Bounds) {
    let (b, curve, thick) = lash_box(lid, width, out.width(), out.height());
    let mut length = vec![0.0f32];
    for w in curve.windows(2) {
        length.push(length[length.len() - 1] + w[0].distance(w[1]));
    }
    let total = length[length.len() - 1].max(1e-3);
    let b = b.meet(clip);
    let line = Polyline::new(&curve);
    for y in b.y0..b.y1 {
        for x in b.x0..b.x1 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let Some((d, k, t)) = line.nearest(p) else {
                continue;
            };
            let along = (length[k] + t * (length[k + 1] - length[k])) / total;
            let half = 0.5 * thick * (std::f32::consts::PI * along).sin().sqrt();
            let cover = (half - d + 0.5).clamp(0.0, 1.0) * strength;
            if cover > 0.0 {
                blend(&mut out.get_pixel_mut(x, y).0, colour, cover);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_similarity_maps_the_corners() {
        let (a0, b0, a1, b1) = (
            Vec2::new(10.0, 10.0),
            Vec2::new(30.0, 12.0),
            Vec2::new(11.0, 9.0),
            Vec2::new(31.0, 14.0),
        );
        let (rot, from, to) = similarity(a0, b0, a1, b1);
        let fwd = |p: Vec2| {
            let d = p - from;
            to + Vec2::new(rot.x * d.x - rot.y * d.y, rot.y * d.x + rot.x * d.y)
        };
        assert!(fwd(a0).distance(a1) < 1e-4 && fwd(b0).distance(b1) < 1e-4);
        assert!((area(&[a0, b0, Vec2::new(10.0, 20.0)]) - 200.0).abs() < 1e-3);
    }
}
