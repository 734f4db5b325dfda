//! Two more cartoon faces in styles unlike the sample, drawn by this code
//! from their own exact points (as the sample is): black line art on white,
//! and flat colours with no outlines and big eyes. Tests use them to check
//! the landmark finder and the expressions on drawings whose points are
//! known exactly; `mien` does not ship them as files.

use glam::Vec2;
use image::{Rgba, RgbaImage};

use crate::face::{Landmarks, N_POINTS};
use crate::picture::draw::{ellipse, fill_clipped, fill_polygon, smooth_closed, smooth_open, stroke};
use crate::sample::SIZE;

/// A drawing style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Black ink lines on white: outlines only, no fills but the pupils.
    LineArt,
    /// Flat colours, no outlines, big round eyes, a wider face.
    Flat,
}

impl Style {
    pub const ALL: [Style; 2] = [Style::LineArt, Style::Flat];

    pub fn name(self) -> &'static str {
        match self {
            Style::LineArt => "line-art",
            Style::Flat => "flat",
        }
    }
}

/// The style's exact 66 points: the sample's, reshaped.
pub fn landmarks(style: Style) -> Landmarks {
    let base = crate::sample::landmarks();
    let mut p = *base.positions();
    match style {
        Style::LineArt => {
            // A little narrower.
            for q in &mut p {
                q.x = 256.0 + (q.x - 256.0) * LINE_ART_WIDTH;
            }
        }
        Style::Flat => {
            // A wider face; eyes 1.3 × about their centres.
            for q in &mut p {
                q.x = 256.0 + (q.x - 256.0) * 1.08;
            }
            for (ids, centre) in [(27..=32, 47), (33..=38, 48)] {
                let c = p[centre - 1];
                for id in ids {
                    p[id - 1] = c + (p[id - 1] - c) * 1.3;
                }
            }
        }
    }
    Landmarks::new(p, [false; N_POINTS])
}

const INK: [u8; 4] = [24, 24, 24, 255];

/// The line-art face's width against the sample's. (Narrower still, 0.9
/// wide and 1.06 long, the finder's error on it rises to 7.4 % of the eye
/// span: docs/benchmarks-history.md.)
pub const LINE_ART_WIDTH: f32 = 0.95;

/// The points of `l` as a head turned `deg` degrees about its vertical
/// axis (positive: toward the image's right) would show them: each point
/// gets a depth from an ellipsoid head, more for the nose and lips, and is
/// rotated with it. A test face for the fold guard and the importer.
pub fn turned(l: &Landmarks, deg: f32) -> Landmarks {
    let (left, right) = (l.get(2), l.get(16));
    let (cx, rx) = ((left.x + right.x) * 0.5, (right.x - left.x).abs() * 0.5);
    let (sin, cos) = deg.to_radians().sin_cos();
    let mut p = *l.positions();
    for (i, q) in p.iter_mut().enumerate() {
        let t = ((q.x - cx) / rx).clamp(-1.0, 1.0);
        let bump = match i + 1 {
            41 => 0.35,
            40 | 43..=45 => 0.22,
            42 | 46 | 39 => 0.12,
            51..=66 => 0.08,
            _ => 0.0,
        };
        if (2..=16).contains(&(i + 1)) {
            // The contour is the silhouette: the outline of the turned head's
            // cross-section at that height (an ellipse 1.2 × as deep as it
            // is half wide), and toward the chin the jaw's front, which
            // moves as the features do.
            let front = (1.0 - t.abs()).powi(2);
            let half = q.x - cx;
            q.x = cx + half * (cos * cos + 1.44 * sin * sin).sqrt() + sin * 0.6 * rx * front;
            continue;
        }
        // The features lie on a flatter front (0.6 × the half-width deep),
        // the nose and lips standing out of it.
        let z = rx * (0.6 * (1.0 - t * t).sqrt() + bump);
        q.x = cx + (q.x - cx) * cos + z * sin;
    }
    Landmarks::new(p, [false; N_POINTS])
}

/// The points of `l` with the chin shortened: everything of the contour
/// below the lower lip's bottom (61) brought `keep` of the way there.
pub fn short_chin(l: &Landmarks, keep: f32) -> Landmarks {
    let floor = l.get(61).y;
    let mut p = *l.positions();
    for q in &mut p[1..16] {
        if q.y > floor {
            q.y = floor + (q.y - floor) * keep;
        }
    }
    Landmarks::new(p, [false; N_POINTS])
}

/// Draws the style's face (opaque).
pub fn draw(style: Style) -> RgbaImage {
    draw_points(style, &landmarks(style))
}

/// Draws a face in `style` from any points `l` (the style's own, or
/// reshaped: [`turned`], [`short_chin`]).
pub fn draw_points(style: Style, l: &Landmarks) -> RgbaImage {
    let p = |id: u8| l.get(id);
    let pts = |ids: &[u8]| ids.iter().map(|&id| p(id)).collect::<Vec<_>>();
    let contour: Vec<Vec2> = (2..=16).map(p).collect();
    // The head: the contour closed over the top, through the forehead's
    // height above point 1.
    let top = p(1).y - 40.0;
    let (left, right) = (p(2), p(16));
    let mut head = contour.clone();
    for k in 1..12 {
        let t = std::f32::consts::PI * k as f32 / 12.0;
        let c = (left + right) / 2.0;
        let r = (right.x - left.x) / 2.0;
        head.push(Vec2::new(c.x + r * t.cos(), c.y - (c.y - top) * t.sin()));
    }
    let head = smooth_closed(&head, 6);
    let eye_ids = [[27u8, 28, 29, 30, 31, 32], [33, 34, 35, 36, 37, 38]];
    match style {
        Style::LineArt => {
            let mut img = RgbaImage::from_pixel(SIZE, SIZE, Rgba([255, 255, 255, 255]));
            stroke(&mut img, &head, true, 3.0, INK);
            // Hair: a few strands from the crown down to the hairline.
            for dx in [-90.0, -45.0, 0.0, 45.0, 90.0] {
                let a = Vec2::new(p(1).x + dx * 1.4, top + 6.0);
                let b = Vec2::new(p(1).x + dx * 0.8, p(1).y - 4.0);
                stroke(
                    &mut img,
                    &smooth_open(&[a, (a + b) / 2.0 + Vec2::new(8.0, 0.0), b], 6),
                    false,
                    2.0,
                    INK,
                );
            }
            for (ear, side) in [(p(3), -1.0), (p(15), 1.0)] {
                stroke(
                    &mut img,
                    &ellipse(ear + Vec2::new(side * 12.0, -18.0), 12.0, 24.0),
                    true,
                    2.5,
                    INK,
                );
            }
            for ids in [[17u8, 18, 19, 20, 21], [22, 23, 24, 25, 26]] {
                stroke(&mut img, &smooth_closed(&pts(&ids), 6), true, 2.5, INK);
            }
            for (ids, iris) in eye_ids.iter().zip([47u8, 48]) {
                stroke(&mut img, &smooth_closed(&pts(ids), 8), true, 3.0, INK);
                stroke(&mut img, &ellipse(p(iris), 12.0, 12.0), true, 2.0, INK);
                fill_polygon(&mut img, &ellipse(p(iris), 5.5, 5.5), INK);
            }
            stroke(&mut img, &smooth_open(&pts(&[40, 41]), 6), false, 2.0, INK);
            stroke(&mut img, &smooth_open(&pts(&[42, 43, 44, 45, 46]), 6), false, 2.0, INK);
            stroke(
                &mut img,
                &smooth_closed(&pts(&[51, 52, 53, 54, 55, 62, 61, 60]), 6),
                true,
                2.5,
                INK,
            );
            stroke(&mut img, &smooth_open(&pts(&[51, 58, 57, 56, 55]), 6), false, 2.0, INK);
            img
        }
        Style::Flat => {
            let mut img = RgbaImage::from_pixel(SIZE, SIZE, Rgba([250, 222, 130, 255]));
            let skin = [186, 122, 84, 255];
            let hair = [38, 36, 58, 255];
            // A bob behind and around the head.
            let c = (left + right) / 2.0;
            fill_polygon(
                &mut img,
                &ellipse(Vec2::new(c.x, c.y - 20.0), (right.x - left.x) / 2.0 + 34.0, 190.0),
                hair,
            );
            fill_polygon(
                &mut img,
                &ellipse(Vec2::new(256.0, 540.0), 210.0, 100.0),
                [200, 70, 90, 255],
            );
            fill_polygon(&mut img, &head, skin);
            // Fringe: straight across above the brows.
            let fringe_y = p(1).y + 8.0;
            let fringe = vec![
                Vec2::new(left.x - 10.0, fringe_y + 30.0),
                Vec2::new(left.x + 10.0, top - 10.0),
                Vec2::new(right.x - 10.0, top - 10.0),
                Vec2::new(right.x + 10.0, fringe_y + 30.0),
                Vec2::new(right.x - 40.0, fringe_y),
                Vec2::new(left.x + 40.0, fringe_y),
            ];
            fill_polygon(&mut img, &smooth_closed(&fringe, 6), hair);
            for ids in [[17u8, 18, 19, 20, 21], [22, 23, 24, 25, 26]] {
                fill_polygon(&mut img, &smooth_closed(&pts(&ids), 6), hair);
            }
            for (ids, iris) in eye_ids.iter().zip([47u8, 48]) {
                let eye = smooth_closed(&pts(ids), 8);
                fill_polygon(&mut img, &eye, [250, 250, 250, 255]);
                fill_clipped(
                    &mut img,
                    &[
                        (ellipse(p(iris), 17.0, 17.0), [60, 36, 24, 255]),
                        (ellipse(p(iris) + Vec2::new(-5.0, -6.0), 4.5, 4.5), [250, 250, 250, 255]),
                    ],
                    &eye,
                );
            }
            // Nose: a shade under the tip; no line.
            fill_polygon(
                &mut img,
                &ellipse((p(41) + p(44)) / 2.0, 12.0, 7.0),
                [160, 100, 68, 255],
            );
            fill_polygon(
                &mut img,
                &smooth_closed(&pts(&[51, 52, 53, 54, 55, 56, 57, 58]), 6),
                [150, 60, 62, 255],
            );
            fill_polygon(
                &mut img,
                &smooth_closed(&pts(&[59, 60, 61, 62, 63, 64, 65, 66]), 6),
                [170, 74, 74, 255],
            );
            img
        }
    }
}
