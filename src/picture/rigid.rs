//! Rigid regions: parts of the picture that must not bend (glasses, a hat's
//! brim, a microphone in front of the chin). mien moves no head, so a rigid
//! region stays where it is drawn and the face moves behind it, as if the
//! region were a layer on top (docs/rendering.md, "Rigid regions").
//!
//! Three steps, all but the last once per face:
//!
//! 1. [`Rigid::new`] marks the region's pixels: those whose centre lies in
//!    an outline and in none of its holes, grown by one pixel so the
//!    antialiased edge the picture drew around the region is kept too.
//! 2. [`fill`] makes the picture the warp samples: the region's pixels are
//!    filled in from the skin around them (mirrored across the region,
//!    keeping its grain), so skin that moves near the region never drags a
//!    copy of it along.
//! 3. [`Rigid::paint`], every frame, copies the region's own pixels back
//!    over the frame, last, so nothing drawn before (lids, the mouth,
//!    creases) shows through it.
//!
//! Neutral in is still neutral out: outside the region the filled picture
//! is the picture, and inside it the region is copied back.

use glam::Vec2;
use image::RgbaImage;

use crate::face::RigidRegion as Region;
use crate::picture::draw::inside;

/// The pixels of a picture that are rigid, as runs along rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Rigid {
    width: u32,
    height: u32,
    /// Per rigid run: row, first column, one past the last column.
    runs: Vec<(u32, u32, u32)>,
}

impl Rigid {
    /// The pixels of `regions` on a `width` × `height` picture; `None` when
    /// no pixel is rigid.
    pub fn new(regions: &[Region], width: u32, height: u32) -> Option<Rigid> {
        let (w, h) = (width as usize, height as usize);
        let mut mask = vec![false; w * h];
        let mut any = false;
        for r in regions {
            if r.outline.len() < 3 {
                continue;
            }
            let (lo, hi) = r.bounds();
            let (x0, y0) = (lo.x.floor().max(0.0) as usize, lo.y.floor().max(0.0) as usize);
            let (x1, y1) = (
                (hi.x.ceil().max(0.0) as usize).min(w),
                (hi.y.ceil().max(0.0) as usize).min(h),
            );
            for y in y0..y1 {
                for x in x0..x1 {
                    let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    if inside(c, &r.outline) && !r.holes.iter().any(|hole| inside(c, hole)) {
                        mask[y * w + x] = true;
                        any = true;
                    }
                }
            }
        }
        if !any {
            return None;
        }
        // Grown by one pixel (3 × 3), to keep the region's antialiased edge.
        let mut grown = mask.clone();
        for y in 0..h {
            for x in 0..w {
                if mask[y * w + x] {
                    for yy in y.saturating_sub(1)..(y + 2).min(h) {
                        for xx in x.saturating_sub(1)..(x + 2).min(w) {
                            grown[yy * w + xx] = true;
                        }
                    }
                }
            }
        }
        let mut runs = Vec::new();
        for y in 0..h {
            let row = &grown[y * w..(y + 1) * w];
            let mut x = 0;
            while x < w {
                if row[x] {
                    let start = x;
                    while x < w && row[x] {
                        x += 1;
                    }
                    runs.push((y as u32, start as u32, x as u32));
                } else {
                    x += 1;
                }
            }
        }
        Some(Rigid { width, height, runs })
    }

    /// Whether pixel (x, y) is rigid.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        // Runs are in row order, left to right: the last one starting at or
        // before (x, y) is the only one that can hold it.
        let i = self.runs.partition_point(|&(ry, a, _)| (ry, a) <= (y, x));
        i > 0 && {
            let (ry, a, b) = self.runs[i - 1];
            ry == y && (a..b).contains(&x)
        }
    }

    /// How many pixels are rigid.
    pub fn pixels(&self) -> usize {
        self.runs.iter().map(|&(_, a, b)| (b - a) as usize).sum()
    }

    /// Copies the rigid pixels of `picture` (the input as loaded) over `out`.
    pub fn paint(&self, picture: &RgbaImage, out: &mut RgbaImage) {
        debug_assert_eq!(picture.dimensions(), (self.width, self.height));
        debug_assert_eq!(out.dimensions(), (self.width, self.height));
        let w = self.width as usize;
        let (src, dst) = (picture.as_raw(), &mut **out);
        for &(y, a, b) in &self.runs {
            let (i, j) = ((y as usize * w + a as usize) * 4, (y as usize * w + b as usize) * 4);
            dst[i..j].copy_from_slice(&src[i..j]);
        }
    }
}

/// `picture` with its rigid pixels filled in from the pixels around them,
/// keeping their grain: each rigid pixel looks across the region along the
/// shorter of its row's and its column's rigid run, and mixes the pixels
/// mirrored across the run's two ends (the nearer end weighs more), so the
/// skin on either side of a thin frame is continued into it. Where a
/// mirrored pixel is off the picture or rigid itself, a smooth push-pull
/// fill (`push_pull`) stands in for it. Every other pixel is left exactly
/// as it was.
pub fn fill(picture: &RgbaImage, rigid: &Rigid) -> RgbaImage {
    let (w, h) = (picture.width() as usize, picture.height() as usize);
    let mut mask = vec![false; w * h];
    for &(y, a, b) in &rigid.runs {
        mask[y as usize * w + a as usize..y as usize * w + b as usize].fill(true);
    }
    let weight: Vec<f32> = mask.iter().map(|&m| if m { 0.0 } else { 1.0 }).collect();
    let colour: Vec<[f32; 4]> = picture
        .as_raw()
        .chunks_exact(4)
        .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32])
        .collect();
    let smooth = push_pull(colour.clone(), weight, w, h);
    // The mirrored pixel at `m` (along the run), or the smooth fill at `here`.
    let take = |m: isize, len: usize, at: &dyn Fn(usize) -> usize, here: usize| -> [f32; 4] {
        if m >= 0 && (m as usize) < len && !mask[at(m as usize)] {
            colour[at(m as usize)]
        } else {
            smooth[here]
        }
    };
    let mut out = picture.clone();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !mask[i] {
                continue;
            }
            // The rigid run through (x, y) along its row and its column.
            let run = |pos: usize, len: usize, at: &dyn Fn(usize) -> usize| {
                let mut a = pos;
                while a > 0 && mask[at(a - 1)] {
                    a -= 1;
                }
                let mut b = pos + 1;
                while b < len && mask[at(b)] {
                    b += 1;
                }
                (a, b)
            };
            let row = |xx: usize| y * w + xx;
            let col = |yy: usize| yy * w + x;
            let (ra, rb) = run(x, w, &row);
            let (ca, cb) = run(y, h, &col);
            let (pos, a, b, len, at): (usize, usize, usize, usize, &dyn Fn(usize) -> usize) = if rb - ra <= cb - ca {
                (x, ra, rb, w, &row)
            } else {
                (y, ca, cb, h, &col)
            };
            // Distances (in pixels) to the run's ends, and the pixels mirrored
            // across them.
            let (d1, d2) = ((pos - a + 1) as f32, (b - pos) as f32);
            let before = take(2 * a as isize - 1 - pos as isize, len, at, i);
            let after = take(2 * b as isize - 1 - pos as isize, len, at, i);
            let (k1, k2) = (d2 / (d1 + d2), d1 / (d1 + d2));
            let c: [f32; 4] = std::array::from_fn(|n| k1 * before[n] + k2 * after[n]);
            out.as_mut()[i * 4..i * 4 + 4].copy_from_slice(&c.map(|v| v.round().clamp(0.0, 255.0) as u8));
        }
    }
    out
}

/// Fills the pixels of weight below 1 from coarser levels; returns the
/// filled colours (known pixels unchanged).
fn push_pull(colour: Vec<[f32; 4]>, weight: Vec<f32>, w: usize, h: usize) -> Vec<[f32; 4]> {
    if w <= 1 && h <= 1 {
        return colour;
    }
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let mut cc = vec![[0.0f32; 4]; cw * ch];
    let mut cwt = vec![0.0f32; cw * ch];
    for y in 0..h {
        for x in 0..w {
            let (i, j) = (y * w + x, (y / 2) * cw + x / 2);
            let k = weight[i];
            for (s, v) in cc[j].iter_mut().zip(colour[i]) {
                *s += k * v;
            }
            cwt[j] += k;
        }
    }
    for (c, k) in cc.iter_mut().zip(cwt.iter_mut()) {
        if *k > 0.0 {
            *c = c.map(|v| v / *k);
        }
        // A coarse pixel is known when any of its pixels is.
        *k = k.min(1.0);
    }
    let coarse = push_pull(cc, cwt, cw, ch);
    let mut out = colour;
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let k = weight[i];
            if k >= 1.0 {
                continue;
            }
            // Bilinear in the coarse level: pixel centres at (x + 0.5) / 2.
            let fx = ((x as f32 + 0.5) / 2.0 - 0.5).clamp(0.0, (cw - 1) as f32);
            let fy = ((y as f32 + 0.5) / 2.0 - 0.5).clamp(0.0, (ch - 1) as f32);
            let (x0, y0) = (fx as usize, fy as usize);
            let (x1, y1) = ((x0 + 1).min(cw - 1), (y0 + 1).min(ch - 1));
            let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
            let at = |xx: usize, yy: usize| coarse[yy * cw + xx];
            let mut c = [0.0f32; 4];
            for (n, v) in c.iter_mut().enumerate() {
                let top = at(x0, y0)[n] * (1.0 - tx) + at(x1, y0)[n] * tx;
                let bottom = at(x0, y1)[n] * (1.0 - tx) + at(x1, y1)[n] * tx;
                *v = top * (1.0 - ty) + bottom * ty;
            }
            for (o, v) in out[i].iter_mut().zip(c) {
                *o = k * *o + (1.0 - k) * v;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f32, y0: f32, x1: f32, y1: f32) -> Vec<Vec2> {
        vec![
            Vec2::new(x0, y0),
            Vec2::new(x1, y0),
            Vec2::new(x1, y1),
            Vec2::new(x0, y1),
        ]
    }

    #[test]
    fn holes_are_cut_and_the_edge_grows_by_one_pixel() {
        let r = Region {
            outline: square(10.0, 10.0, 30.0, 20.0),
            holes: vec![square(14.0, 12.0, 26.0, 18.0)],
            name: None,
        };
        let rigid = Rigid::new(&[r], 40, 30).unwrap();
        // Centres inside the outline: x 10..30, y 10..20; grown: 9..31, 9..21.
        assert!(rigid.contains(9, 9) && rigid.contains(30, 20));
        assert!(!rigid.contains(8, 15) && !rigid.contains(31, 15) && !rigid.contains(20, 21));
        // The hole (centres x 14..26, y 12..18) shrinks by the growth.
        assert!(rigid.contains(14, 15) && !rigid.contains(15, 15) && !rigid.contains(20, 13));
        assert!(rigid.contains(20, 11) && rigid.contains(25, 18) && !rigid.contains(24, 16));
        let ring = 22 * 12 - 10 * 4;
        assert_eq!(rigid.pixels(), ring);
    }

    #[test]
    fn an_empty_or_degenerate_region_is_no_region() {
        assert!(Rigid::new(&[], 10, 10).is_none());
        let line = Region {
            outline: vec![Vec2::new(1.0, 1.0), Vec2::new(5.0, 5.0)],
            holes: vec![],
            name: None,
        };
        assert!(Rigid::new(&[line], 10, 10).is_none());
        let outside = Region {
            outline: square(20.0, 20.0, 30.0, 30.0),
            holes: vec![],
            name: None,
        };
        assert!(Rigid::new(&[outside], 10, 10).is_none());
    }

    #[test]
    fn fill_changes_only_rigid_pixels_and_takes_their_surroundings() {
        // Left half red, right half blue; a black bar across the middle rows.
        let mut img = RgbaImage::from_fn(64, 32, |x, _| {
            if x < 32 {
                image::Rgba([200, 20, 20, 255])
            } else {
                image::Rgba([20, 20, 200, 255])
            }
        });
        for y in 14..18 {
            for x in 8..56 {
                img.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
            }
        }
        let r = Region {
            outline: square(8.0, 14.0, 56.0, 18.0),
            holes: vec![],
            name: None,
        };
        let rigid = Rigid::new(&[r], 64, 32).unwrap();
        let filled = fill(&img, &rigid);
        for (x, y, p) in filled.enumerate_pixels() {
            if !rigid.contains(x, y) {
                assert_eq!(p, img.get_pixel(x, y), "({x}, {y}) is not rigid");
            }
        }
        // The bar is gone: far from the red/blue border it takes its side's colour.
        let left = filled.get_pixel(14, 16).0;
        let right = filled.get_pixel(50, 16).0;
        assert!(left[0] > 180 && left[2] < 40, "{left:?}");
        assert!(right[2] > 180 && right[0] < 40, "{right:?}");
        // Painting the region back restores the picture exactly.
        let mut out = filled.clone();
        rigid.paint(&img, &mut out);
        assert_eq!(out, img);
    }
}
