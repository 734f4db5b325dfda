//! The inspection overlay: the face with its mesh, feature points and their
//! IDs drawn over it (derived points in orange, anchors in blue, rigid
//! regions' outlines in green), for checking a landmark file by eye. The FAPU table is printed by `main.rs`.

use glam::Vec2;
use image::RgbaImage;
use image::imageops::{FilterType, resize};

use mien::Subject;
use mien::picture::draw::{blend, ellipse, fill_polygon, line, text};
use mien::picture::mesh::VertexKind;

const MESH: [u8; 4] = [40, 90, 220, 150];
const POINT: [u8; 4] = [220, 30, 30, 255];
const DERIVED: [u8; 4] = [240, 140, 0, 255];
const ANCHOR: [u8; 4] = [40, 90, 220, 255];
const ID: [u8; 4] = [0, 0, 0, 255];
/// Rigid regions' outlines and holes (docs/points.md, "Rigid regions").
const RIGID: [u8; 4] = [0, 160, 80, 255];

/// The overlay: the face framed and scaled to 1024 pixels, so IDs stay
/// legible on small faces.
pub fn overlay(subject: &Subject) -> RgbaImage {
    let (fx, fy, side) = subject.face().frame(mien::face::INSPECT_MARGIN);
    let s = 1024.0 / side as f32;
    let origin = Vec2::new(fx as f32, fy as f32);
    let (ow, oh) = (1024u32, 1024u32);
    let mut img = RgbaImage::from_pixel(ow, oh, image::Rgba([200, 200, 200, 255]));
    let framed = image::imageops::crop_imm(subject.image(), fx, fy, side, side).to_image();
    let scaled = resize(&framed, ow, oh, FilterType::Triangle);
    for (d, p) in img.pixels_mut().zip(scaled.pixels()) {
        blend(&mut d.0, p.0, 1.0);
        // Fade the picture so the drawing stands out.
        blend(&mut d.0, [255, 255, 255, 255], 0.35);
    }
    let m = &subject.mesh();
    for t in m.triangles() {
        for k in 0..3 {
            let (a, b) = (
                (m.vertices()[t[k] as usize] - origin) * s,
                (m.vertices()[t[(k + 1) % 3] as usize] - origin) * s,
            );
            line(&mut img, a, b, MESH);
        }
    }
    for (v, kind) in m.vertices().iter().zip(m.kinds()) {
        match kind {
            VertexKind::Anchor => fill_polygon(&mut img, &ellipse((*v - origin) * s, 3.0, 3.0), ANCHOR),
            VertexKind::Curve(..) | VertexKind::Follows { .. } => {
                fill_polygon(&mut img, &ellipse((*v - origin) * s, 1.5, 1.5), MESH)
            }
            VertexKind::Feature(_) => {}
        }
    }
    let l = &subject.face().landmarks();
    for r in l.rigid() {
        for poly in std::iter::once(&r.outline).chain(&r.holes) {
            for (k, &a) in poly.iter().enumerate() {
                let b = poly[(k + 1) % poly.len()];
                for d in [Vec2::ZERO, Vec2::X, Vec2::Y] {
                    line(&mut img, (a - origin) * s + d, (b - origin) * s + d, RIGID);
                }
            }
        }
    }
    for id in 1..=mien::face::N_POINTS as u8 {
        let p = (l.get(id) - origin) * s;
        let colour = if l.is_derived(id) { DERIVED } else { POINT };
        fill_polygon(&mut img, &ellipse(p, 3.0, 3.0), colour);
        let label = id.to_string();
        // IDs of the left half go right of the point, others left.
        let off = if p.x > ow as f32 / 2.0 {
            Vec2::new(4.0, -10.0)
        } else {
            Vec2::new(-4.0 - 8.0 * label.len() as f32, -10.0)
        };
        text(&mut img, (p.x + off.x) as i32, (p.y + off.y) as i32, 1, ID, &label);
    }
    img
}
