//! The mouth interior (docs/rendering.md): when a pose opens the mouth, the cavity between
//! the inner lip lines is painted as a dark mouth with a band of upper teeth and
//! a hint of tongue, with an antialiased edge, instead of showing the lip pixels
//! that the warp stretched across the gap. The colours come from the face
//! ([`Palette`]): the cavity and tongue from its lips, the teeth from its
//! eye whites; all darken toward the corners, and the upper lip casts a
//! contact shadow on the teeth. Teeth the neutral picture shows are kept:
//! the upper ones stay where they are (with the skull), the lower ones move
//! with the chin (the jaw), and the painted interior shows only where
//! neither covers it.
//!
//! Takes the posed points and the neutral face; paints into the warped frame.
//! Nothing is painted while the mouth is no more open than as drawn, so neutral
//! stays exactly neutral.

use glam::Vec2;
use image::RgbaImage;

use crate::face::{Face, N_POINTS};
use crate::picture::Bounds;
use crate::picture::draw::{Polyline, bbox, blend, luma, signed_distance};
use crate::picture::mesh::Mesh;
use crate::picture::warp::{self, Source};

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx2;

/// The interior's colours, taken from the face once (Palette::of).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// The cavity: the lips' colour, more saturated, darkened to a quarter.
    pub cavity: [u8; 4],
    /// The tongue: the lips' colour, more saturated, a little darker.
    pub tongue: [u8; 4],
    /// The teeth: the teeth the picture shows (the brightest half of the
    /// closed mouth's inside) or else the eye whites' colour (their
    /// brightest quarter), a little darker: lit and white-balanced as the
    /// face is; never more saturated than [`TEETH_MAX_SATURATION`] nor
    /// duller than [`TEETH_OVER_LIPS`] × the lips.
    pub teeth: [u8; 4],
    /// The neutral picture shows teeth between the inner lips (they are
    /// kept when the mouth opens: [`paint`]).
    pub shows_teeth: bool,
    /// The picture's grain: the RMS (in luma, 0–255) of the lower lip's
    /// pixels less the mean of their 3 × 3 neighbours ([`grain`]); the
    /// painted interior gets noise up to this size (less where it is
    /// darker than the lips), so it is as fine-grained as the face around
    /// it (0 on a flat drawing).
    pub grain: f32,
    /// The luma of the lips' deepened colour (the tongue's, before its
    /// 80 %): where the grain is at full size.
    pub lip_luma: f32,
}

/// The most grain the painted interior gets ([`Palette::grain`]).
pub const MAX_GRAIN: f32 = 12.0;

/// The grain of `image` over the lower lip (outer line 59–63, inner line
/// back): the RMS, in luma, of each pixel less the mean of its 3 × 3
/// neighbourhood, over the pixels at least 1.5 px inside the lip (its
/// edges are outlines, not grain); at most [`MAX_GRAIN`].
pub fn grain(face: &Face, image: &RgbaImage) -> f32 {
    let l = &face.landmarks;
    let lip: Vec<Vec2> = [59u8, 60, 61, 62, 63, 64, 65, 66].iter().map(|&id| l.get(id)).collect();
    let (w, h) = image.dimensions();
    let luma = |x: u32, y: u32| luma(image.get_pixel(x, y).0);
    let (x0, y0, x1, y1) = bbox(image, &lip, 0.0);
    let (mut sum, mut n) = (0.0f32, 0u32);
    for y in y0.max(1)..y1.min(h - 1) {
        for x in x0.max(1)..x1.min(w - 1) {
            if signed_distance(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &lip) > -1.5 {
                continue;
            }
            let mean = (y - 1..=y + 1)
                .flat_map(|yy| (x - 1..=x + 1).map(move |xx| (xx, yy)))
                .map(|(xx, yy)| luma(xx, yy))
                .sum::<f32>()
                / 9.0;
            let d = luma(x, y) - mean;
            sum += d * d;
            n += 1;
        }
    }
    if n < 8 {
        0.0
    } else {
        (sum / n as f32).sqrt().min(MAX_GRAIN)
    }
}

/// `x.floor() as i32`, without the call to libm's `floorf` that the x86-64
/// baseline (no SSE4.1 rounding) makes of `floor`: per pixel of an open
/// mouth with grain, it was a tenth of the interior's time with
/// [`round_to_u8`]'s. Exact for |x| < 2³¹ (NaN gives 0, as the cast does).
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    let t = x as i32;
    t - i32::from(x < t as f32)
}

/// `x.round().clamp(0.0, 255.0) as u8` without libm's `roundf` (as
/// [`floor_i32`]): x's truncation, one more where the fraction left is at
/// least a half (a fraction of |x| < 2²³ is exact). Beyond that, where
/// every float is whole, the truncation is the rounding.
#[inline(always)]
fn round_to_u8(x: f32) -> u8 {
    let t = x as i32;
    let f = x - t as f32;
    t.saturating_add(i32::from(f >= 0.5) - i32::from(f <= -0.5))
        .clamp(0, 255) as u8
}

/// A uniform value in [−1, 1] for the cell (i, j): the same cell always
/// gets the same value, whatever the thread (a hash, not a generator).
fn cell_noise(i: i32, j: i32) -> f32 {
    let mut h = (i as u32).wrapping_mul(0x9E37_79B1) ^ (j as u32).wrapping_mul(0x85EB_CA77);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297A_2D39);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 23) as f32 - 1.0
}

impl Palette {
    /// Fallbacks where the face has no lip or eye pixels to sample.
    const LIP: [f32; 3] = [178.0, 72.0, 84.0];
    const WHITE: [f32; 3] = [240.0, 236.0, 228.0];

    /// Samples the neutral picture: the lower lip between its outer and
    /// inner lines (the median of 15 points), the eye openings (the mean
    /// of their brightest quarter of pixels).
    pub fn of(face: &Face, mesh: &Mesh, image: &RgbaImage) -> Palette {
        let l = &face.landmarks;
        let at = |p: Vec2| {
            let (x, y) = (p.x.max(0.0) as u32, p.y.max(0.0) as u32);
            (x < image.width() && y < image.height()).then(|| image.get_pixel(x, y).0)
        };
        let luma = |c: &[u8; 4]| c[0] as u32 * 299 + c[1] as u32 * 587 + c[2] as u32 * 114;
        let mut lip: Vec<[u8; 4]> = [(60, 66), (61, 65), (62, 64)]
            .iter()
            .flat_map(|&(o, i)| (1..=5).map(move |k| (o, i, k as f32 / 6.0)))
            .filter_map(|(o, i, t)| at(l.get(o) + (l.get(i) - l.get(o)) * t))
            .filter(|c| c[3] > 200)
            .collect();
        lip.sort_by_key(luma);
        let lip = lip
            .get(lip.len() / 2)
            .map_or(Self::LIP, |c| [c[0] as f32, c[1] as f32, c[2] as f32]);
        let lip_u8 = [lip[0] as u8, lip[1] as u8, lip[2] as u8];
        // Inside, the lips' hue runs deeper: saturation × 1.6.
        let grey = (lip[0] + lip[1] + lip[2]) / 3.0;
        let deep = lip.map(|c| (grey + (c - grey) * 1.6).clamp(0.0, 255.0));
        let mut white: Vec<[u8; 4]> = Vec::new();
        for (upper, lower) in mesh.eyes() {
            let poly: Vec<Vec2> = upper
                .iter()
                .chain(&lower[1..lower.len() - 1])
                .map(|&i| mesh.vertices()[i as usize])
                .collect();
            white.extend(pixels_inside(image, &poly));
        }
        white.retain(|c| c[3] > 200);
        white.sort_by_key(|c| std::cmp::Reverse(luma(c)));
        let mut top = &white[..white.len() / 4];
        // Teeth the picture shows already (a smile) are the best sample:
        // the brightest half of the closed mouth's inside.
        let mut shown = pixels_inside(image, &mesh.cavity(mesh.vertices()));
        shown.retain(|c| c[3] > 200);
        shown.sort_by_key(|c| std::cmp::Reverse(luma(c)));
        let teeth_shown = &shown[..shown.len() / 2];
        let mean_luma = |v: &[[u8; 4]]| (v.iter().map(|c| luma(c) as u64).sum::<u64>() / v.len().max(1) as u64) as u32;
        // Bright enough to be teeth: as bright as the eye whites' brightest
        // quarter, give or take a fifth, and brighter than the lips.
        let shows_teeth = teeth_shown.len() >= 12
            && mean_luma(teeth_shown) * 5 >= mean_luma(top) * 4
            && mean_luma(teeth_shown) > luma(&[lip_u8[0], lip_u8[1], lip_u8[2], 255]);
        if shows_teeth {
            top = teeth_shown;
        }
        let white = if top.is_empty() {
            Self::WHITE
        } else {
            let n = top.len() as f32;
            let sum = top.iter().fold([0.0f32; 3], |a, c| {
                [a[0] + c[0] as f32, a[1] + c[1] as f32, a[2] + c[2] as f32]
            });
            [sum[0] / n, sum[1] / n, sum[2] / n]
        };
        // Teeth are near white whatever the light: where the eye whites'
        // sample is coloured (eye whites hidden by glasses or a squint give
        // skin), pull it toward its grey until its saturation is at most
        // TEETH_MAX_SATURATION, and keep it brighter than the lips. Teeth
        // the picture shows are taken as they are.
        let white = if shows_teeth {
            white
        } else {
            let (max, min) = (
                white[0].max(white[1]).max(white[2]),
                white[0].min(white[1]).min(white[2]),
            );
            let grey = (white[0] + white[1] + white[2]) / 3.0;
            let mut c = white;
            if max > 0.0 && (max - min) / max > TEETH_MAX_SATURATION {
                // Saturation of grey + k (c − grey) is k (max − min) / (grey + k (max − grey)).
                let k = TEETH_MAX_SATURATION * grey / ((max - min) - TEETH_MAX_SATURATION * (max - grey));
                c = white.map(|v| grey + (v - grey) * k.clamp(0.0, 1.0));
            }
            let luma = |c: [f32; 3]| 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
            let want = (TEETH_OVER_LIPS * luma(lip)).min(230.0);
            if luma(c) < want && luma(c) > 0.0 {
                let k = want / luma(c);
                c = c.map(|v| (v * k).min(255.0));
            }
            c
        };
        let scaled = |c: [f32; 3], k: f32| [(c[0] * k) as u8, (c[1] * k) as u8, (c[2] * k).min(255.0) as u8, 255];
        // The lips' colour, deepened, at 80 %.
        let tongue = scaled(deep, 0.8);
        Palette {
            cavity: scaled(deep, 0.25),
            tongue,
            teeth: scaled(white, 0.94),
            shows_teeth,
            grain: grain(face, image),
            lip_luma: (crate::picture::draw::luma(tongue) / 0.8).max(1.0),
        }
    }
}

/// The most saturation the teeth's colour may have ([`Palette::of`]).
pub const TEETH_MAX_SATURATION: f32 = 0.18;
/// The teeth are at least this much brighter than the lips (luma), up to 230.
pub const TEETH_OVER_LIPS: f32 = 1.35;

/// The pixels of `image` whose centres lie inside `poly`.
fn pixels_inside(image: &RgbaImage, poly: &[Vec2]) -> Vec<[u8; 4]> {
    let (x0, y0, x1, y1) = bbox(image, poly, 0.0);
    let mut out = Vec::new();
    for y in y0..y1 {
        for x in x0..x1 {
            if crate::picture::draw::inside(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), poly) {
                out.push(image.get_pixel(x, y).0);
            }
        }
    }
    out
}

/// A colour darkened to `k` (shading).
fn shade(c: [u8; 4], k: f32) -> [u8; 4] {
    [
        (c[0] as f32 * k) as u8,
        (c[1] as f32 * k) as u8,
        (c[2] as f32 * k) as u8,
        c[3],
    ]
}
/// Opening (px beyond the drawn gap) over which the interior fades in.
const FADE_IN_PX: f32 = 2.0;

/// How far the inner lips are apart beyond the neutral gap, in pixels (the
/// largest of the three inner pairs).
pub fn opening(face: &Face, points: &[Vec2; N_POINTS]) -> f32 {
    let up = face.axes.up;
    let l = &face.landmarks;
    [(57, 65), (56, 64), (58, 66)]
        .iter()
        .map(|&(a, b)| {
            let gap = |p: Vec2, q: Vec2| (p - q).dot(up);
            gap(points[a as usize - 1], points[b as usize - 1]) - gap(l.get(a), l.get(b))
        })
        .fold(0.0, f32::max)
}

/// How far a point of a pixel-sized cell can lie from its centre (half the
/// diagonal, √½), with a margin for the float rounding of the distances.
const CELL_REACH: f32 = 0.7072 + 0.01;

/// The teeth a neutral picture shows, measured once per face: the drawn gap
/// between the inner lips and its two lines, as heights across the face
/// from the gap's centre. In a posed frame the upper half of the gap
/// (above the line midway between the lips) stays put, the lower half
/// moves with the chin ([`paint`]).
#[derive(Debug, Clone)]
pub struct Teeth {
    /// The neutral gap's outline, and its box a pixel wider.
    gap: Vec<Vec2>,
    lo: Vec2,
    hi: Vec2,
    /// The gap's signed distance at the centre of each pixel-sized cell of
    /// the box, row by row, `columns` a row ([`Teeth::cover`]).
    cells: Vec<f32>,
    columns: usize,
    centre: Vec2,
    h_axis: Vec2,
    up: Vec2,
    upper: Heights,
    lower: Heights,
}

impl Teeth {
    /// How much of the pixel at `s` (inside the box) the gap covers:
    /// 0.5 − its signed distance, clamped to 0–1. A point lies within
    /// [`CELL_REACH`] of its cell's centre and the distance changes no
    /// faster than the point moves, so where the cell's distance is at
    /// least that far past ±0.5 the clamp's result is known without
    /// measuring (the same, bit for bit): only pixels near the gap's
    /// outline walk it.
    fn cover(&self, s: Vec2) -> f32 {
        let c = s - self.lo;
        let (i, j) = (c.x.max(0.0) as usize, c.y.max(0.0) as usize);
        let rows = self.cells.len() / self.columns.max(1);
        if let Some(&d) = (i < self.columns && j < rows).then(|| &self.cells[j * self.columns + i]) {
            if d - CELL_REACH >= 0.5 {
                return 0.0;
            }
            if d + CELL_REACH <= -0.5 {
                return 1.0;
            }
        }
        (0.5 - signed_distance(s, &self.gap)).clamp(0.0, 1.0)
    }

    pub fn of(face: &Face, mesh: &Mesh) -> Teeth {
        let l = &face.landmarks;
        let (h_axis, up) = (face.axes.horizontal, face.axes.up);
        let centre = (l.get(57) + l.get(65)) * 0.5;
        let rest = mesh.vertices();
        let line = |ids: &[u32]| {
            let pts: Vec<Vec2> = ids
                .iter()
                .map(|&i| {
                    let q = rest[i as usize] - centre;
                    Vec2::new(q.dot(h_axis), q.dot(up))
                })
                .collect();
            Heights::new(&pts)
        };
        let gap = mesh.cavity(rest);
        let lo = gap.iter().fold(Vec2::splat(f32::INFINITY), |a, &b| a.min(b)) - Vec2::ONE;
        let hi = gap.iter().fold(Vec2::splat(f32::NEG_INFINITY), |a, &b| a.max(b)) + Vec2::ONE;
        let cells_across = |a: f32, b: f32| if b >= a { (b - a).ceil() as usize + 1 } else { 0 };
        let (columns, rows) = (cells_across(lo.x, hi.x), cells_across(lo.y, hi.y));
        let cells = (0..rows * columns)
            .map(|k| {
                let centre = lo + Vec2::new((k % columns) as f32 + 0.5, (k / columns) as f32 + 0.5);
                signed_distance(centre, &gap)
            })
            .collect();
        Teeth {
            gap,
            lo,
            hi,
            cells,
            columns,
            centre,
            h_axis,
            up,
            upper: line(&mesh.upper_inner),
            lower: line(&mesh.lower_inner),
        }
    }
}

/// [`Teeth`] in one posed frame: the lower half moves by `jaw`.
struct Kept<'a> {
    teeth: &'a Teeth,
    source: &'a Source,
    jaw: Vec2,
    /// How far past the gap's edge the teeth are drawn on.
    reach: f32,
}

impl Kept<'_> {
    /// The kept teeth's colour and weight at `pos` (0 where none show).
    /// Where the upper lip has drawn back beyond the drawn gap, the teeth's
    /// top row is drawn on, up to `reach` pixels: more of the same teeth
    /// shows, not a painted band.
    fn at(&self, pos: Vec2, colour: &mut [u8; 4]) {
        for (mut s, upper_half) in [(pos - self.jaw, false), (pos, true)] {
            let f = Vec2::new(
                (s - self.teeth.centre).dot(self.teeth.h_axis),
                (s - self.teeth.centre).dot(self.teeth.up),
            );
            // The height of this half's lip line here, and (below) of the
            // other's: drawing on moves only across them, so both stay the
            // heights at the point drawn from.
            let edge = if upper_half {
                self.teeth.upper.at(f.x)
            } else {
                self.teeth.lower.at(f.x)
            };
            // Beyond the gap's edge row (1.5 px inside its line), by `over`.
            let over = if upper_half {
                f.y - (edge - 1.5)
            } else {
                (edge + 1.5) - f.y
            };
            // Only the upper teeth are drawn on: the gap's lower edge is
            // mostly lip, which drawn on would streak.
            if over > if upper_half { self.reach } else { 0.0 } {
                continue;
            }
            let mut f = f;
            if over > 0.0 {
                let back = if upper_half { -over } else { over };
                s += self.teeth.up * back;
                f.y += back;
            }
            if s.x < self.teeth.lo.x || s.y < self.teeth.lo.y || s.x > self.teeth.hi.x || s.y > self.teeth.hi.y {
                continue;
            }
            let other = if upper_half {
                self.teeth.lower.at(f.x)
            } else {
                self.teeth.upper.at(f.x)
            };
            // (The sum is the same float either way round.)
            let mid = 0.5 * (edge + other);
            let half = if upper_half { f.y - mid } else { mid - f.y };
            // The other half's side of the midline: no weight, whatever the
            // gap's cover (which may walk the gap's outline) would be.
            let in_half = (half + 0.5).clamp(0.0, 1.0);
            if in_half <= 0.0 {
                continue;
            }
            let w = self.teeth.cover(s) * in_half;
            if w > 0.0 {
                mix(colour, warp::sample(self.source, s), w);
            }
        }
    }
}

/// Paints the interior into `frame` for posed `points` (and the mesh
/// vertices posed from them, whose inner lip lines outline the cavity).
/// `source` is the neutral picture, whose `teeth` are kept (given where
/// `palette.shows_teeth`: [`Teeth::of`]). Only the pixels in `clip` are
/// written, each as a whole frame's painting writes it.
#[allow(clippy::too_many_arguments)]
pub fn paint(
    face: &Face,
    mesh: &Mesh,
    source: &Source,
    palette: &Palette,
    teeth: Option<&Teeth>,
    points: &[Vec2; N_POINTS],
    vertices: &[Vec2],
    frame: &mut RgbaImage,
    clip: Bounds,
) {
    let open = opening(face, points);
    let fade = (open / FADE_IN_PX).clamp(0.0, 1.0);
    if fade <= 0.0 {
        paint_contact(face, mesh, points, vertices, frame, clip);
        return;
    }
    let p = |id: u8| points[id as usize - 1];
    let poly = mesh.cavity(vertices);
    let (h_axis, up) = (face.axes.horizontal, face.axes.up);
    let centre = (p(57) + p(65)) * 0.5;
    // The inner lip lines as heights over the across-axis, in the face's frame.
    let to_face = |q: Vec2| Vec2::new((q - centre).dot(h_axis), (q - centre).dot(up));
    let upper: Vec<Vec2> = mesh
        .upper_inner
        .iter()
        .map(|&i| to_face(vertices[i as usize]))
        .collect();
    let lower: Vec<Vec2> = mesh
        .lower_inner
        .iter()
        .map(|&i| to_face(vertices[i as usize]))
        .collect();
    let gap = (p(57) - p(65)).dot(up).max(0.0);
    // Upper incisors show about a tenth of the mouth's width.
    let teeth_band = (0.11 * face.fapu.mw).min(0.3 * gap);
    let tongue = 0.3 * gap;
    let half_width = (p(55) - p(51)).dot(h_axis).abs() * 0.5;
    let (upper, lower) = (Heights::new(&upper), Heights::new(&lower));
    let kept = teeth.map(|teeth| Kept {
        teeth,
        source,
        jaw: p(9) - face.landmarks.get(9),
        reach: teeth_band,
    });
    let interior = Interior {
        centre,
        h_axis,
        up,
        half_width: half_width.max(1.0),
        tongue,
        teeth_band,
        palette,
        upper: &upper,
        lower: &lower,
    };
    let kernel = warp::Kernel::best();
    let (x0, y0, x1, y1) = bbox(frame, &poly, 1.0);
    let mut cover = vec![0.0f32; (x1 - x0) as usize];
    // A row's coverage is found across the whole box (its sums start at
    // the box's edge), then used only inside `clip`.
    let within = Bounds { x0, y0, x1, y1 }.meet(clip);
    let ks = (within.x0.saturating_sub(x0) as usize)..(within.x1.saturating_sub(x0) as usize);
    for y in within.y0..within.y1 {
        row_coverage(&poly, y, x0, &mut cover);
        // [`LANES`] pixels' colours at a time, where any of them is inside.
        for from in ks.clone().step_by(LANES) {
            let to = (from + LANES).min(ks.end);
            if cover[from..to].iter().all(|&c| c <= 0.0) {
                continue;
            }
            let colours = interior.colours(kernel, x0 + from as u32, y, to - from);
            for (k, mut colour) in (from..to).zip(colours) {
                let c = cover[k];
                if c <= 0.0 {
                    continue;
                }
                let x = x0 + k as u32;
                if let Some(kept) = &kept {
                    kept.at(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &mut colour);
                }
                let px = &mut frame.get_pixel_mut(x, y).0;
                if c * fade >= 1.0 {
                    *px = colour;
                } else {
                    blend(px, colour, c * fade);
                }
            }
        }
    }
}

/// Pixels whose painted colour [`Interior::colours`] finds at once.
const LANES: usize = 8;

/// What the painted interior's colour at a pixel depends on in one posed
/// frame ([`paint`]): the face's frame at the mouth, the mouth's half
/// width (at least 1), the tongue's and the teeth's heights, the colours,
/// and the inner lip lines as heights over the across-axis.
struct Interior<'a> {
    centre: Vec2,
    h_axis: Vec2,
    up: Vec2,
    half_width: f32,
    tongue: f32,
    teeth_band: f32,
    palette: &'a Palette,
    upper: &'a Heights,
    lower: &'a Heights,
}

impl Interior<'_> {
    /// The painted colours of the `n` (at most [`LANES`]) pixels from
    /// (x, y) along the row (the rest of the array is unused): with AVX2,
    /// eight at once, the same bytes as [`Self::colour`] gives each.
    fn colours(&self, kernel: warp::Kernel, x: u32, y: u32, n: usize) -> [[u8; 4]; LANES] {
        #[cfg(target_arch = "x86_64")]
        if kernel == warp::Kernel::Avx2 && n == LANES {
            // SAFETY: `Kernel::Avx2` is only chosen where the CPU has AVX2.
            #[allow(unsafe_code)]
            return unsafe { avx2::colours(self, x, y) };
        }
        let _ = kernel;
        std::array::from_fn(|l| if l < n { self.colour(x + l as u32, y) } else { [0; 4] })
    }

    /// The painted colour of pixel (x, y), before any kept teeth.
    fn colour(&self, x: u32, y: u32) -> [u8; 4] {
        let palette = self.palette;
        let d = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) - self.centre;
        // In the face's frame.
        let q = Vec2::new(d.dot(self.h_axis), d.dot(self.up));
        // Teeth hang from the upper lip, the tongue rests on the lower;
        // both taper toward the corners, with 1 px ramps.
        let across = (q.x / self.half_width).clamp(-1.0, 1.0);
        let taper = (1.0 - across * across).sqrt();
        // Darker toward the corners, where less light gets in.
        let light = 0.55 + 0.45 * taper;
        let mut colour = shade(palette.cavity, light);
        let above_lower = q.y - self.lower.at(q.x);
        mix(
            &mut colour,
            shade(palette.tongue, light),
            0.7 * (self.tongue * taper - above_lower + 0.5).clamp(0.0, 1.0),
        );
        let below_upper = self.upper.at(q.x) - q.y;
        // The upper lip's contact shadow on the teeth: a pixel's worth.
        let contact = 0.8 + 0.2 * below_upper.clamp(0.0, 1.0);
        mix(
            &mut colour,
            shade(palette.teeth, light.sqrt() * contact),
            (self.teeth_band * taper - below_upper + 0.5).clamp(0.0, 1.0),
        );
        if palette.grain > 0.0 {
            // Grain fixed to the face (cells of its own frame): uniform
            // noise up to the face's RMS at the lips' brightness, less
            // in the dark (as a photo's noise is).
            let lit = (luma(colour) / palette.lip_luma).clamp(0.2, 1.5);
            let n = cell_noise(floor_i32(q.x), floor_i32(q.y)) * palette.grain * lit;
            for c in &mut colour[..3] {
                *c = round_to_u8(*c as f32 + n);
            }
        }
        colour
    }
}

/// Every pixel [`paint`] may change for posed `points` (and `vertices`):
/// nothing while the mouth is as drawn or shut as drawn; the line where
/// the lips meet while they close a drawn gap.
pub fn reach(face: &Face, mesh: &Mesh, points: &[Vec2; N_POINTS], vertices: &[Vec2], w: u32, h: u32) -> Bounds {
    if opening(face, points) / FADE_IN_PX <= 0.0 {
        if closure(face, points) <= 0.0 {
            return Bounds::EMPTY;
        }
        return Bounds::of_points(&mesh.cavity(vertices), CONTACT_HALF_WIDTH + 1.0, w, h);
    }
    Bounds::of_points(&mesh.cavity(vertices), 1.0, w, h)
}

/// How far the lips have closed a gap the picture draws between them: 0
/// as drawn, 1 met (the largest share of the three inner pairs whose drawn
/// gap is wider than the line where lips touch, `LIP_CONTACT`).
pub fn closure(face: &Face, points: &[Vec2; N_POINTS]) -> f32 {
    let up = face.axes.up;
    [(57, 65), (56, 64), (58, 66)]
        .iter()
        .filter_map(|&(a, b)| {
            let drawn = face.parted_gap(a, b)?;
            let now = (points[a as usize - 1] - points[b as usize - 1]).dot(up);
            Some(((drawn - now) / drawn).clamp(0.0, 1.0))
        })
        .fold(0.0, f32::max)
}

/// Half the width (px) of the shadow where closed lips meet.
const CONTACT_HALF_WIDTH: f32 = 1.3;
/// How dark that shadow is at its middle, fully closed: the share of the
/// way from the pixel to its own colour deepened ([`CONTACT_SHADE`]).
const CONTACT_DEPTH: f32 = 0.8;
/// The shadow's colour: each channel of the pixel under it scaled, red
/// least (a lip's shadow is warm, and keeps the skin's own texture).
const CONTACT_SHADE: [f32; 3] = [0.55, 0.42, 0.40];

/// Where lips close over a gap the picture draws (teeth, or parted lips),
/// the warp squeezes what showed in it into the seam between them, and a
/// photo's teeth show there as a dotted white line. Closed lips meet in a
/// soft shadow instead: along the line midway between the inner lip lines,
/// each pixel within [`CONTACT_HALF_WIDTH`] is darkened toward its own
/// colour in shadow, by up to [`CONTACT_DEPTH`] as the lips close (nothing
/// as drawn).
fn paint_contact(
    face: &Face,
    mesh: &Mesh,
    points: &[Vec2; N_POINTS],
    vertices: &[Vec2],
    frame: &mut RgbaImage,
    clip: Bounds,
) {
    let shut = closure(face, points);
    if shut <= 0.0 || mesh.upper_inner.len() != mesh.lower_inner.len() {
        return;
    }
    let seam: Vec<Vec2> = mesh
        .upper_inner
        .iter()
        .zip(&mesh.lower_inner)
        .map(|(&a, &b)| (vertices[a as usize] + vertices[b as usize]) * 0.5)
        .collect();
    let line = Polyline::new(&seam);
    let (w, h) = frame.dimensions();
    let area = Bounds::of_points(&seam, CONTACT_HALF_WIDTH + 1.0, w, h).meet(clip);
    if area.is_empty() {
        return;
    }
    let strength = shut * CONTACT_DEPTH;
    for y in area.y0..area.y1 {
        for x in area.x0..area.x1 {
            let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let Some((d, _, _)) = line.nearest(c) else { return };
            let t = (1.0 - d / CONTACT_HALF_WIDTH).max(0.0);
            if t > 0.0 {
                let px = frame.get_pixel_mut(x, y);
                let mut colour = px.0;
                let target = [
                    (colour[0] as f32 * CONTACT_SHADE[0]) as u8,
                    (colour[1] as f32 * CONTACT_SHADE[1]) as u8,
                    (colour[2] as f32 * CONTACT_SHADE[2]) as u8,
                    colour[3],
                ];
                mix(&mut colour, target, strength * t * t * (3.0 - 2.0 * t));
                px.0 = colour;
            }
        }
    }
}

/// What [`paint`] reads of a pose: the points its opening, axes, jaw and
/// corners come from, and the inner lip lines and cavity.
pub fn inputs(mesh: &Mesh, points: &[Vec2; N_POINTS], vertices: &[Vec2]) -> Vec<Vec2> {
    let p = |id: u8| points[id as usize - 1];
    let mut v: Vec<Vec2> = [9, 51, 55, 56, 57, 58, 64, 65, 66].map(p).to_vec();
    v.extend(mesh.cavity(vertices));
    v.extend(
        mesh.upper_inner
            .iter()
            .chain(&mesh.lower_inner)
            .map(|&i| vertices[i as usize]),
    );
    v
}

/// Height of a polyline (points sorted by x, in either direction) at `x`,
/// held flat beyond its ends.
fn height_at(line: &[Vec2], x: f32) -> f32 {
    let (first, last) = (line[0], line[line.len() - 1]);
    let (lo, hi) = if first.x <= last.x {
        (first, last)
    } else {
        (last, first)
    };
    if x <= lo.x {
        return lo.y;
    }
    if x >= hi.x {
        return hi.y;
    }
    for s in line.windows(2) {
        let (a, b) = if s[0].x <= s[1].x { (s[0], s[1]) } else { (s[1], s[0]) };
        if x >= a.x && x <= b.x {
            return if b.x > a.x {
                a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x)
            } else {
                a.y
            };
        }
    }
    lo.y
}

/// A polyline's height tabulated every half pixel across, so each pixel
/// looks its height up instead of walking the line.
#[derive(Debug, Clone)]
struct Heights {
    start: f32,
    values: Vec<f32>,
}

impl Heights {
    const STEP: f32 = 0.5;
    fn new(line: &[Vec2]) -> Self {
        let lo = line.iter().map(|p| p.x).fold(f32::INFINITY, f32::min) - 2.0;
        let hi = line.iter().map(|p| p.x).fold(f32::NEG_INFINITY, f32::max) + 2.0;
        let n = ((hi - lo) / Self::STEP).ceil().max(1.0) as usize + 1;
        let values = (0..n).map(|k| height_at(line, lo + k as f32 * Self::STEP)).collect();
        Heights { start: lo, values }
    }
    fn at(&self, x: f32) -> f32 {
        let f = ((x - self.start) / Self::STEP).clamp(0.0, (self.values.len() - 1) as f32);
        let k = (f as usize).min(self.values.len().saturating_sub(2));
        let t = f - k as f32;
        let next = self.values.get(k + 1).copied().unwrap_or(self.values[k]);
        self.values[k] + (next - self.values[k]) * t
    }
}

/// Area coverage of the pixels of row `y` (from column `x0`) by the polygon:
/// four sub-scanlines, each span credited to the pixels it overlaps by length.
fn row_coverage(poly: &[Vec2], y: u32, x0: u32, cover: &mut [f32]) {
    cover.fill(0.0);
    const SUB: usize = 4;
    let mut xs: Vec<f32> = Vec::with_capacity(poly.len());
    for s in 0..SUB {
        let yc = y as f32 + (s as f32 + 0.5) / SUB as f32;
        xs.clear();
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y > yc) != (b.y > yc) {
                xs.push(a.x + (yc - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        xs.sort_by(f32::total_cmp);
        for pair in xs.chunks_exact(2) {
            let (l, r) = (
                (pair[0] - x0 as f32).max(0.0),
                (pair[1] - x0 as f32).min(cover.len() as f32),
            );
            if r <= l {
                continue;
            }
            let (first, last) = (l as usize, (r.ceil() as usize).min(cover.len()));
            if last <= first + 1 {
                cover[first] += (r - l) / SUB as f32;
                continue;
            }
            cover[first] += (first as f32 + 1.0 - l) / SUB as f32;
            for c in &mut cover[first + 1..last - 1] {
                *c += 1.0 / SUB as f32;
            }
            cover[last - 1] += (r - (last - 1) as f32) / SUB as f32;
        }
    }
}

/// `a` moved toward `b` by `t` (0 to 1), rounded: each channel
/// `(a + (b − a) t + 0.5) as u8`, the four in one vector (the same floats,
/// lane by lane; truncated and packed to bytes with saturation, which is
/// the cast's clamp for every value short of 2³¹ and for NaN). Called two
/// to four times a pixel of an open mouth, it was a sixth of its time as
/// four scalar channels.
#[inline(always)]
fn mix(a: &mut [u8; 4], b: [u8; 4], t: f32) {
    use wide::f32x4;
    let (x, y) = (f32x4::from(a.map(f32::from)), f32x4::from(b.map(f32::from)));
    let v = (x + (y - x) * f32x4::splat(t) + f32x4::splat(0.5)).fast_trunc_int();
    *a = crate::lanes::saturated_bytes(v).to_le_bytes();
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_interiors_colours_eight_at_a_time_are_its_colours_one_at_a_time() {
        let mut rng = crate::test_rng::Lcg::new(3);
        let mut next = move || rng.unit();
        let simd = warp::Kernel::Avx2.available();
        let (mut checked, mut grained, mut toothy) = (0, 0, 0);
        for round in 0..300 {
            let mut byte = || (next() * 256.0) as u8;
            let colour = |b: &mut dyn FnMut() -> u8| [b(), b(), b(), if round % 4 == 0 { b() } else { 255 }];
            let palette = Palette {
                cavity: colour(&mut byte),
                tongue: colour(&mut byte),
                teeth: colour(&mut byte),
                shows_teeth: false,
                grain: if round % 3 == 0 { 0.0 } else { next() * MAX_GRAIN },
                lip_luma: 1.0 + next() * 200.0,
            };
            // A mouth somewhere in a 512² frame, turned by up to ±0.4 rad,
            // its lip lines wavy polylines across it.
            let angle = (next() - 0.5) * 0.8;
            let h_axis = Vec2::new(angle.cos(), angle.sin());
            let up = Vec2::new(angle.sin(), -angle.cos());
            let centre = Vec2::new(100.0 + next() * 300.0, 100.0 + next() * 300.0);
            let width = 10.0 + next() * 80.0;
            let line = |lift: f32, next: &mut dyn FnMut() -> f32| {
                let n = 3 + (next() * 8.0) as usize;
                (0..n)
                    .map(|k| {
                        let x = -width + 2.0 * width * k as f32 / (n - 1) as f32;
                        Vec2::new(x, lift + (next() - 0.5) * 6.0)
                    })
                    .collect::<Vec<_>>()
            };
            let gap = next() * 30.0;
            let (upper, lower) = (
                Heights::new(&line(gap * 0.5, &mut next)),
                Heights::new(&line(-gap * 0.5, &mut next)),
            );
            let interior = Interior {
                centre,
                h_axis,
                up,
                half_width: (width * (0.5 + next())).max(1.0),
                tongue: 0.3 * gap,
                teeth_band: next() * 0.3 * gap,
                palette: &palette,
                upper: &upper,
                lower: &lower,
            };
            for _ in 0..40 {
                let x = (centre.x - width * 1.5 + next() * width * 3.0).max(0.0) as u32;
                let y = (centre.y - width + next() * width * 2.0).max(0.0) as u32;
                let one: [[u8; 4]; LANES] = std::array::from_fn(|l| interior.colour(x + l as u32, y));
                assert_eq!(interior.colours(warp::Kernel::Portable, x, y, LANES), one);
                let some = interior.colours(warp::Kernel::Avx2, x, y, 3);
                assert_eq!(some[..3], one[..3]);
                if simd {
                    assert_eq!(
                        interior.colours(warp::Kernel::Avx2, x, y, LANES),
                        one,
                        "round {round}, pixels from ({x}, {y})"
                    );
                    checked += 1;
                }
                grained += usize::from(palette.grain > 0.0);
                toothy += one.iter().filter(|c| c[..3] != palette.cavity[..3]).count();
            }
        }
        assert!(grained > 1000 && toothy > 10_000, "{grained} {toothy}");
        if !simd {
            eprintln!("no AVX2 here: only the portable path was checked");
        } else {
            assert_eq!(checked, 12_000);
        }
    }

    #[test]
    fn mixing_four_lanes_at_once_is_mixing_each_channel() {
        let mut rng = crate::test_rng::Lcg::new(5u64);
        let mut next = || rng.next_u32();
        for k in 0..200_000 {
            let a: [u8; 4] = std::array::from_fn(|_| next() as u8);
            let b: [u8; 4] = std::array::from_fn(|_| next() as u8);
            let t = match k % 4 {
                0 => 0.0,
                1 => 1.0,
                _ => (next() % 4097) as f32 / 4096.0,
            };
            let mut got = a;
            mix(&mut got, b, t);
            let want: [u8; 4] = std::array::from_fn(|c| (a[c] as f32 + (b[c] as f32 - a[c] as f32) * t + 0.5) as u8);
            assert_eq!(got, want, "{a:?} {b:?} {t}");
        }
    }

    #[test]
    fn floor_and_round_without_libm_are_libms() {
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut values: Vec<f32> = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            254.5,
            255.5,
            256.0,
            -300.7,
            f32::NAN,
        ];
        for k in -2000..2000 {
            let x = k as f32 * 0.25;
            values.extend([
                x,
                f32::from_bits(x.to_bits() + 1),
                f32::from_bits(x.to_bits().saturating_sub(1)),
            ]);
        }
        for _ in 0..100_000 {
            values.push((rng.unit() - 0.5) * 700.0);
        }
        values.extend([0.49999997f32, -0.49999997, 8388607.5, 1e9, -1e9]);
        for x in values {
            assert_eq!(round_to_u8(x), x.round().clamp(0.0, 255.0) as u8, "{x}");
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
    }

    /// The shortcut through the cells gives, at every point of the box
    /// (a grid finer than the cells, and the cells' own edges), what
    /// measuring the distance gives, bit for bit; most of the points lie
    /// where the clamp gives 0 or 1, as the shortcut needs.
    #[test]
    fn the_gaps_cells_give_the_measured_cover() {
        // The sample face's points, as the repository ships them.
        let text = include_str!("../../faces/sample.json");
        let (landmarks, _) = crate::face::parse_fdp_json(text, Path::new("sample.json")).unwrap();
        let face = Face::new(landmarks, 512, 512, Path::new("sample.json")).unwrap();
        let mesh = Mesh::build(&face);
        let teeth = Teeth::of(&face, &mesh);
        let (mut known, mut all) = (0, 0);
        let size = teeth.hi - teeth.lo;
        for j in 0..=(size.y * 8.0) as i32 {
            for i in 0..=(size.x * 8.0) as i32 {
                let s = teeth.lo + Vec2::new(i as f32 / 8.0, j as f32 / 8.0);
                let exact = (0.5 - signed_distance(s, &teeth.gap)).clamp(0.0, 1.0);
                assert_eq!(teeth.cover(s).to_bits(), exact.to_bits(), "at {s}");
                all += 1;
                known += usize::from(exact == 0.0 || exact == 1.0);
            }
        }
        assert!(known * 2 > all, "{known} of {all} points past the outline's band");
    }
}
