//! Turned square crops of the picture, resampled to a network's input.
//!
//! The picture is kept as a pyramid of halvings (2×2 box averages) so that a
//! crop many times smaller than its region samples a level of about its own
//! resolution instead of aliasing.

use glam::Vec2;
use image::RgbaImage;

/// A square region of the picture, turned by `angle` (radians, the direction
/// of the crop's x axis in the picture): its centre and side, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Square {
    pub centre: Vec2,
    pub side: f32,
    pub angle: f32,
}

impl Square {
    /// The picture point at crop position (u, v), each in [0, 1].
    pub fn to_image(&self, u: f32, v: f32) -> Vec2 {
        let d = Vec2::new(u - 0.5, v - 0.5) * self.side;
        let (s, c) = self.angle.sin_cos();
        self.centre + Vec2::new(d.x * c - d.y * s, d.x * s + d.y * c)
    }
}

/// A crop samples the coarsest level whose pixels are at most this many
/// crop pixels wide: a little softer than the crop's own resolution, which
/// the networks (trained on camera pictures) prefer. Measured on the test
/// pictures against 1.0: mean error 3.78 → 3.59 % on one photo, 6.15 → 5.94 %
/// on line art, no case worse by more than 0.15 %.
const LEVEL_SLACK: f32 = 2.0;

struct Level {
    w: usize,
    h: usize,
    /// Picture pixels per pixel of this level.
    scale: f32,
    rgb: Vec<[f32; 3]>,
}

/// The picture on white (transparent pixels count as white, as a drawing on
/// a transparent sheet is seen), in [0, 1], at halving resolutions.
pub struct Pyramid {
    levels: Vec<Level>,
}

/// What lies outside the picture in a crop.
#[derive(Debug, Clone, Copy)]
pub enum Border {
    /// Black, as a letterboxed picture.
    Black,
    /// The nearest edge pixel.
    Edge,
}

impl Pyramid {
    pub fn new(img: &RgbaImage) -> Pyramid {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let rgb = img
            .pixels()
            .map(|p| {
                let a = p[3] as f32 / 255.0;
                let f = |c: u8| (c as f32 / 255.0) * a + (1.0 - a);
                [f(p[0]), f(p[1]), f(p[2])]
            })
            .collect();
        let mut levels = vec![Level { w, h, scale: 1.0, rgb }];
        while let Some(l) = levels.last().filter(|l| l.w >= 64 && l.h >= 64) {
            let (nw, nh) = (l.w / 2, l.h / 2);
            let mut rgb = Vec::with_capacity(nw * nh);
            for y in 0..nh {
                for x in 0..nw {
                    let at = |dx: usize, dy: usize| l.rgb[(2 * y + dy) * l.w + 2 * x + dx];
                    let (a, b, c, d) = (at(0, 0), at(1, 0), at(0, 1), at(1, 1));
                    rgb.push(std::array::from_fn(|i| (a[i] + b[i] + c[i] + d[i]) * 0.25));
                }
            }
            let scale = l.scale * 2.0;
            levels.push(Level {
                w: nw,
                h: nh,
                scale,
                rgb,
            });
        }
        Pyramid { levels }
    }

    /// The picture's size.
    pub fn size(&self) -> Vec2 {
        Vec2::new(self.levels[0].w as f32, self.levels[0].h as f32)
    }

    /// The square resampled to `n`×`n`, planar RGB (channels first), each
    /// value mapped from [0, 1] to [lo, hi].
    pub fn crop(&self, sq: &Square, n: usize, lo: f32, hi: f32, border: Border) -> Vec<f32> {
        let step = sq.side / n as f32;
        let level = self
            .levels
            .iter()
            .rev()
            .find(|l| l.scale <= step * LEVEL_SLACK)
            .unwrap_or(&self.levels[0]);
        let mut out = vec![0.0; 3 * n * n];
        let inv = 1.0 / level.scale;
        for v in 0..n {
            for u in 0..n {
                let p = sq.to_image((u as f32 + 0.5) / n as f32, (v as f32 + 0.5) / n as f32) * inv;
                let rgb = bilinear(level, p.x - 0.5, p.y - 0.5, border);
                for (c, value) in rgb.into_iter().enumerate() {
                    out[c * n * n + v * n + u] = lo + value * (hi - lo);
                }
            }
        }
        out
    }
}

fn bilinear(l: &Level, x: f32, y: f32, border: Border) -> [f32; 3] {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let fetch = |xi: f32, yi: f32| -> [f32; 3] {
        let inside = xi >= 0.0 && yi >= 0.0 && xi < l.w as f32 && yi < l.h as f32;
        match border {
            Border::Black if !inside => [0.0; 3],
            _ => {
                let xc = xi.clamp(0.0, (l.w - 1) as f32) as usize;
                let yc = yi.clamp(0.0, (l.h - 1) as f32) as usize;
                l.rgb[yc * l.w + xc]
            }
        }
    };
    let (a, b) = (fetch(x0, y0), fetch(x0 + 1.0, y0));
    let (c, d) = (fetch(x0, y0 + 1.0), fetch(x0 + 1.0, y0 + 1.0));
    std::array::from_fn(|i| {
        let top = a[i] + (b[i] - a[i]) * fx;
        let bottom = c[i] + (d[i] - c[i]) * fx;
        top + (bottom - top) * fy
    })
}
