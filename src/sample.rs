//! The sample face that mien ships: a cartoon portrait drawn by this code from
//! its own exact feature points, so the landmarks are right by construction.
//!
//! `mien sample-face` writes `faces/sample.png` and `faces/sample.json`; the
//! committed copies were made so, and a test checks that the committed points
//! still equal [`landmarks`].

use glam::Vec2;
use image::RgbaImage;

use crate::face::{Landmarks, N_POINTS};
use crate::picture::draw::{ellipse, fill_clipped, fill_polygon, smooth_closed, smooth_open, stroke};

pub const SIZE: u32 = 512;

/// Mirror of an x coordinate about the face's vertical midline.
fn mx(x: f32) -> f32 {
    SIZE as f32 - x
}

/// The sample face's 66 points (docs/points.md layout), frontal, 512 × 512.
pub fn landmarks() -> Landmarks {
    let mut p = [Vec2::ZERO; N_POINTS];
    let mut set = |id: u8, x: f32, y: f32| p[id as usize - 1] = Vec2::new(x, y);
    set(1, 256.0, 112.0);
    // Contour 2..16: right temple (image left) → chin 9 → left temple.
    for k in 0..15 {
        let phi = std::f32::consts::PI * k as f32 / 14.0;
        let s = phi.sin().max(0.0);
        // A rounded jaw that narrows toward the chin.
        let half_width = 150.0 * (1.0 - 0.22 * s * s * s);
        set(2 + k as u8, 256.0 - half_width * phi.cos(), 236.0 + 196.0 * s.powf(0.9));
    }
    // Right brow (image left): outer tip, upper mid, upper inner, lower inner, lower mid.
    let brow = [
        (152.0, 192.0),
        (186.0, 170.0),
        (228.0, 178.0),
        (228.0, 192.0),
        (188.0, 185.0),
    ];
    for (k, (x, y)) in brow.iter().enumerate() {
        set(17 + k as u8, *x, *y);
        set(22 + k as u8, mx(*x), *y);
    }
    // Right eye: outer corner, upper outer, upper inner, inner corner, lower inner, lower outer.
    let right_eye = [
        (158.0, 242.0),
        (178.0, 222.0),
        (208.0, 221.0),
        (228.0, 240.0),
        (208.0, 256.0),
        (178.0, 257.0),
    ];
    for (k, (x, y)) in right_eye.iter().enumerate() {
        set(27 + k as u8, *x, *y);
    }
    // Left eye mirrors it: inner corner, upper inner, upper outer, outer corner, lower outer, lower inner.
    for (id, k) in [(33, 3), (34, 2), (35, 1), (36, 0), (37, 5), (38, 4)] {
        let (x, y) = right_eye[k];
        set(id, mx(x), y);
    }
    // Nose.
    for (id, x, y) in [
        (39, 256.0, 228.0),
        (40, 256.0, 280.0),
        (41, 256.0, 316.0),
        (42, 235.0, 313.0),
        (43, 244.0, 326.0),
        (44, 256.0, 330.0),
    ] {
        set(id, x, y);
    }
    set(45, mx(244.0), 326.0);
    set(46, mx(235.0), 313.0);
    set(47, 193.0, 240.0);
    set(48, mx(193.0), 240.0);
    set(49, 186.0, 306.0);
    set(50, mx(186.0), 306.0);
    // Upper lip: corners, outer right-mid, top-mid, outer left-mid, inner line.
    set(51, 210.0, 372.0);
    set(52, 233.0, 357.0);
    set(53, 256.0, 361.0);
    set(54, mx(233.0), 357.0);
    set(55, mx(210.0), 372.0);
    set(56, mx(234.0), 371.0);
    set(57, 256.0, 372.0);
    set(58, 234.0, 371.0);
    // Lower lip: the corners coincide with the upper lip's (a closed mouth).
    set(59, 210.0, 372.0);
    set(60, 232.0, 387.0);
    set(61, 256.0, 392.0);
    set(62, mx(232.0), 387.0);
    set(63, mx(210.0), 372.0);
    set(64, mx(234.0), 373.0);
    set(65, 256.0, 374.0);
    set(66, 234.0, 373.0);
    Landmarks::new(p, [false; N_POINTS])
}

const SKIN: [u8; 4] = [246, 206, 176, 255];
const SKIN_SHADE: [u8; 4] = [226, 176, 146, 255];
const HAIR: [u8; 4] = [84, 52, 38, 255];
const LINE: [u8; 4] = [70, 40, 30, 255];
const WHITE: [u8; 4] = [252, 252, 250, 255];
const IRIS: [u8; 4] = [70, 120, 160, 255];
const PUPIL: [u8; 4] = [20, 20, 28, 255];
const LIP_UPPER: [u8; 4] = [196, 84, 92, 255];
const LIP_LOWER: [u8; 4] = [214, 104, 110, 255];
const BLUSH: [u8; 4] = [240, 130, 130, 70];
const SHIRT: [u8; 4] = [70, 130, 110, 255];

/// Draws the sample portrait on a transparent background.
pub fn draw() -> RgbaImage {
    let l = landmarks();
    let p = |id: u8| l.get(id);
    let pts = |ids: &[u8]| ids.iter().map(|&id| p(id)).collect::<Vec<_>>();
    let mut img = RgbaImage::new(SIZE, SIZE);
    // Hair behind the head.
    fill_polygon(&mut img, &ellipse(Vec2::new(256.0, 210.0), 178.0, 170.0), HAIR);
    fill_polygon(&mut img, &ellipse(Vec2::new(256.0, 300.0), 176.0, 120.0), HAIR);
    // Shirt and neck.
    fill_polygon(&mut img, &ellipse(Vec2::new(256.0, 560.0), 200.0, 110.0), SHIRT);
    let neck = vec![
        Vec2::new(212.0, 380.0),
        Vec2::new(300.0, 380.0),
        Vec2::new(306.0, 470.0),
        Vec2::new(206.0, 470.0),
    ];
    fill_polygon(&mut img, &neck, SKIN_SHADE);
    // Ears.
    fill_polygon(&mut img, &ellipse(Vec2::new(108.0, 262.0), 18.0, 30.0), SKIN);
    fill_polygon(&mut img, &ellipse(Vec2::new(404.0, 262.0), 18.0, 30.0), SKIN);
    // Face: the contour, closed over the top of the head.
    let mut face: Vec<Vec2> = (2..=16).map(p).collect();
    for k in 1..12 {
        let t = std::f32::consts::PI * k as f32 / 12.0;
        face.push(Vec2::new(256.0 + 150.0 * t.cos(), 236.0 - 150.0 * t.sin()));
    }
    let face = smooth_closed(&face, 6);
    fill_polygon(&mut img, &face, SKIN);
    stroke(
        &mut img,
        &smooth_open(&pts(&(2..=16).collect::<Vec<u8>>()), 6),
        false,
        2.5,
        LINE,
    );
    // Fringe: hair over the forehead down to the hairline (point 1).
    let mut fringe = vec![Vec2::new(100.0, 240.0)];
    for k in 0..=12 {
        let t = std::f32::consts::PI * k as f32 / 12.0;
        fringe.push(Vec2::new(256.0 - 160.0 * t.cos(), 226.0 - 180.0 * t.sin()));
    }
    fringe.extend([
        Vec2::new(412.0, 240.0),
        Vec2::new(380.0, 150.0),
        Vec2::new(320.0, 122.0),
        p(1),
        Vec2::new(192.0, 122.0),
        Vec2::new(132.0, 150.0),
    ]);
    fill_polygon(&mut img, &smooth_closed(&fringe, 6), HAIR);
    // Blush.
    fill_polygon(&mut img, &ellipse(p(49), 24.0, 13.0), BLUSH);
    fill_polygon(&mut img, &ellipse(p(50), 24.0, 13.0), BLUSH);
    // Brows.
    for ids in [[17u8, 18, 19, 20, 21], [22, 23, 24, 25, 26]] {
        fill_polygon(&mut img, &smooth_closed(&pts(&ids), 6), HAIR);
    }
    // Eyes: white, iris and pupil clipped to the eye, highlight, lid lines.
    for (ids, iris) in [([27u8, 28, 29, 30, 31, 32], 47u8), ([33, 34, 35, 36, 37, 38], 48)] {
        let eye = smooth_closed(&pts(&ids), 8);
        fill_polygon(&mut img, &eye, WHITE);
        fill_clipped(
            &mut img,
            &[
                (ellipse(p(iris), 14.0, 14.0), IRIS),
                (ellipse(p(iris), 6.5, 6.5), PUPIL),
                (ellipse(p(iris) + Vec2::new(-4.0, -5.0), 3.0, 3.0), WHITE),
            ],
            &eye,
        );
        let upper: Vec<u8> = ids[..4].to_vec();
        let lower: Vec<u8> = vec![ids[3], ids[4], ids[5], ids[0]];
        stroke(&mut img, &smooth_open(&pts(&upper), 8), false, 3.5, LINE);
        stroke(&mut img, &smooth_open(&pts(&lower), 8), false, 1.5, LINE);
    }
    // Nose: a soft bridge shadow and the nostril line.
    stroke(&mut img, &smooth_open(&pts(&[40, 41]), 4), false, 1.5, SKIN_SHADE);
    stroke(&mut img, &smooth_open(&pts(&[42, 43, 44, 45, 46]), 6), false, 2.0, LINE);
    // Lips.
    fill_polygon(
        &mut img,
        &smooth_closed(&pts(&[51, 52, 53, 54, 55, 56, 57, 58]), 6),
        LIP_UPPER,
    );
    fill_polygon(
        &mut img,
        &smooth_closed(&pts(&[59, 60, 61, 62, 63, 64, 65, 66]), 6),
        LIP_LOWER,
    );
    stroke(&mut img, &smooth_open(&pts(&[51, 58, 57, 56, 55]), 6), false, 2.0, LINE);
    img
}
