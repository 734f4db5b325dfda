//! RGBA ⇄ 8-bit 4:2:0 YUV (BT.601, studio range), the pictures VP9 codes.
//! Alpha travels as a second picture whose Y plane is the alpha (chroma
//! flat at 128), as libvpx and ffmpeg write it.

use image::RgbaImage;

/// A side rounded up to even: libvpx reads a picture of odd size from a
/// buffer of the next even size (it shows the odd size).
fn even(n: u32) -> usize {
    (n as usize).div_ceil(2) * 2
}

/// Bytes of an I420 picture as libvpx reads it: Y at even width × even
/// height, then U and V at half that.
pub fn i420_len(w: u32, h: u32) -> usize {
    let (we, he) = (even(w), even(h));
    we * he + 2 * (we / 2) * (he / 2)
}

fn luma(r: i32, g: i32, b: i32) -> u8 {
    (((66 * r + 129 * g + 25 * b + 128) >> 8) + 16) as u8
}

/// The colour picture (an odd last row or column repeated to the even
/// size). Chroma is the alpha-weighted mean of each 2×2 block, so a
/// transparent pixel's (meaningless) colour does not tint the edge of the
/// visible one beside it.
pub fn colour_i420(img: &RgbaImage, out: &mut Vec<u8>) {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (we, he) = (even(img.width()), even(img.height()));
    out.clear();
    out.resize(i420_len(img.width(), img.height()), 0);
    let raw = img.as_raw();
    let px = |x: usize, y: usize| {
        let i = 4 * (y.min(h - 1) * w + x.min(w - 1));
        &raw[i..i + 4]
    };
    let (y_plane, uv) = out.split_at_mut(we * he);
    let (u_plane, v_plane) = uv.split_at_mut((we / 2) * (he / 2));
    for y in 0..he {
        for x in 0..we {
            let p = px(x, y);
            y_plane[y * we + x] = luma(p[0] as i32, p[1] as i32, p[2] as i32);
        }
    }
    let cw = we / 2;
    for cy in 0..he / 2 {
        for cx in 0..cw {
            let (mut sum, mut weight, mut plain) = ([0i32; 3], 0i32, [0i32; 3]);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = px(2 * cx + dx, 2 * cy + dy);
                let a = p[3] as i32;
                for k in 0..3 {
                    sum[k] += p[k] as i32 * a;
                    plain[k] += p[k] as i32;
                }
                weight += a;
            }
            let [r, g, b] = if weight > 0 {
                sum.map(|s| (s + weight / 2) / weight)
            } else {
                plain.map(|s| (s + 2) / 4)
            };
            u_plane[cy * cw + cx] = (((-38 * r - 74 * g + 112 * b + 128) >> 8) + 128) as u8;
            v_plane[cy * cw + cx] = (((112 * r - 94 * g - 18 * b + 128) >> 8) + 128) as u8;
        }
    }
}

/// The alpha picture: Y = alpha (padded as the colour's), chroma 128.
pub fn alpha_i420(img: &RgbaImage, out: &mut Vec<u8>) {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (we, he) = (even(img.width()), even(img.height()));
    let raw = img.as_raw();
    out.clear();
    for y in 0..he {
        for x in 0..we {
            out.push(raw[4 * (y.min(h - 1) * w + x.min(w - 1)) + 3]);
        }
    }
    out.resize(i420_len(img.width(), img.height()), 128);
}

/// Back to RGBA (for decoding): the colour planes, and the alpha
/// picture's Y plane if there is one (else opaque).
pub fn to_rgba(w: u32, h: u32, y: &[u8], u: &[u8], v: &[u8], alpha: Option<&[u8]>) -> RgbaImage {
    let (wu, hu) = (w as usize, h as usize);
    let cw = wu.div_ceil(2);
    let mut out = RgbaImage::new(w, h);
    for row in 0..hu {
        for col in 0..wu {
            let i = row * wu + col;
            let c = (row / 2) * cw + col / 2;
            let yy = 1.164 * (y[i] as f32 - 16.0);
            let (uu, vv) = (u[c] as f32 - 128.0, v[c] as f32 - 128.0);
            let px = [yy + 1.596 * vv, yy - 0.392 * uu - 0.813 * vv, yy + 2.017 * uu]
                .map(|x| x.round().clamp(0.0, 255.0) as u8);
            let a = alpha.map_or(255, |a| a[i]);
            out.put_pixel(col as u32, row as u32, image::Rgba([px[0], px[1], px[2], a]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_round_trip_within_rounding() {
        // Flat colours (no chroma averaging); 4×2: 2×1 chroma.
        let colours = [[255u8, 0, 0], [0, 255, 0], [0, 0, 255], [250, 200, 160]];
        for c in colours {
            let img = RgbaImage::from_pixel(4, 2, image::Rgba([c[0], c[1], c[2], 200]));
            let (mut yuv, mut a) = (Vec::new(), Vec::new());
            colour_i420(&img, &mut yuv);
            alpha_i420(&img, &mut a);
            assert_eq!(yuv.len(), 8 + 2 * 2);
            let back = to_rgba(4, 2, &yuv[..8], &yuv[8..10], &yuv[10..], Some(&a[..8]));
            for p in back.pixels() {
                for k in 0..3 {
                    assert!((p[k] as i32 - c[k] as i32).abs() <= 3, "{c:?} → {p:?}");
                }
                assert_eq!(p[3], 200);
            }
        }
    }

    #[test]
    fn an_odd_picture_is_padded_to_even_by_repeating_its_edge() {
        assert_eq!(i420_len(3, 3), 16 + 2 * 4);
        let img = RgbaImage::from_fn(3, 1, |x, _| image::Rgba([0, 0, 0, 10 * x as u8]));
        let mut a = Vec::new();
        alpha_i420(&img, &mut a);
        assert_eq!(&a[..8], &[0, 10, 20, 20, 0, 10, 20, 20]);
    }

    #[test]
    fn a_transparent_neighbour_does_not_tint_the_chroma() {
        let mut img = RgbaImage::from_pixel(2, 2, image::Rgba([0, 0, 0, 0]));
        img.put_pixel(0, 0, image::Rgba([255, 0, 0, 255]));
        let mut yuv = Vec::new();
        colour_i420(&img, &mut yuv);
        let back = to_rgba(2, 2, &yuv[..4], &yuv[4..5], &yuv[5..6], None);
        assert!(back.get_pixel(0, 0)[0] > 240, "{:?}", back.get_pixel(0, 0));
    }
}
