//! The contact sheet: every expression profile and every viseme rendered on
//! one face, labelled, on one grid — the picture to look at before calling a
//! profile done.

use image::RgbaImage;
use image::imageops::{FilterType, resize};
use rayon::prelude::*;

use mien::Subject;
use mien::motion::profile::Profiles;
use mien::picture::draw::{blend, text, text_width};

const BACKGROUND: [u8; 4] = [236, 236, 232, 255];
const LABEL: [u8; 4] = [30, 30, 30, 255];
const LABEL_H: u32 = 28;
const COLUMNS: u32 = 6;

/// One square tile per expression and viseme, `tile` pixels wide, framing the
/// face. Tiles whose pose
/// the fold guard had to hold back are marked with a `*` and listed in the
/// returned names. Stops with [`mien::Error::Cancelled`] between tiles when
/// a signal asks it to.
pub fn contact_sheet(
    subject: &Subject,
    profiles: &Profiles,
    amount: f32,
    tile: u32,
) -> mien::Result<(RgbaImage, Vec<String>)> {
    let entries: Vec<(String, &mien::motion::fap::FapVector)> = profiles
        .expressions
        .iter()
        .map(|p| (p.name.clone(), &p.faps))
        .chain(profiles.visemes.iter().map(|p| (format!("viseme {}", p.name), &p.faps)))
        .collect();
    // Tiles show the face, not the whole picture (a portrait photo's face
    // may be a small part of it).
    let (fx, fy, side) = subject.face().frame(mien::face::SHEET_MARGIN);
    // Whole frames in flight at once: all of them for a sticker-sized face,
    // one at a time for a big photo (memory does not grow with the cores).
    let frame_bytes = subject.image().as_raw().len().max(1);
    let at_once = (mien::render::WINDOW_BYTES / frame_bytes).max(1);
    let mut tiles: Vec<(RgbaImage, bool)> = Vec::with_capacity(entries.len());
    for chunk in entries.chunks(at_once) {
        tiles.extend(render_tiles(subject, profiles, chunk, amount, tile, (fx, fy, side))?);
    }
    let tile_h = tile;
    let rows = (tiles.len() as u32).div_ceil(COLUMNS);
    let mut sheet = RgbaImage::from_pixel(
        COLUMNS * tile,
        rows * (tile_h + LABEL_H),
        image::Rgba([255, 255, 255, 255]),
    );
    let mut held = Vec::new();
    // One label size for the whole sheet: large only if every label fits.
    let label_of = |limited: bool, name: &str| if limited { format!("{name} *") } else { name.to_string() };
    let scale = if tiles
        .iter()
        .zip(&entries)
        .all(|((_, limited), (name, _))| text_width(&label_of(*limited, name), 2) + 8 <= tile)
    {
        2
    } else {
        1
    };
    for (k, ((img, limited), (name, _))) in tiles.iter().zip(&entries).enumerate() {
        let (cx, cy) = ((k as u32 % COLUMNS) * tile, (k as u32 / COLUMNS) * (tile_h + LABEL_H));
        image::imageops::overlay(&mut sheet, img, cx as i64, cy as i64);
        if *limited {
            held.push(name.clone());
        }
        let mut label = label_of(*limited, name);
        // A label wider than its tile loses letters from the end of the name.
        while text_width(&label, scale) > tile && label.len() > 1 {
            let keep = if *limited { " *" } else { "" };
            let base = label.trim_end_matches(keep);
            label = format!("{}{keep}", &base[..base.len() - 1]);
        }
        let x = cx + (tile.saturating_sub(text_width(&label, scale))) / 2;
        text(
            &mut sheet,
            x as i32,
            (cy + tile_h + (LABEL_H - 8 * scale) / 2) as i32,
            scale,
            LABEL,
            &label,
        );
    }
    Ok((sheet, held))
}

/// Renders, frames and scales one tile per entry, in parallel.
fn render_tiles(
    subject: &Subject,
    profiles: &Profiles,
    entries: &[(String, &mien::motion::fap::FapVector)],
    amount: f32,
    tile: u32,
    (fx, fy, side): (u32, u32, u32),
) -> mien::Result<Vec<(RgbaImage, bool)>> {
    entries
        .par_iter()
        .map(|(_, faps)| {
            mien::cancel::check()?;
            let (frame, limited) = subject.render(&profiles.rig, &faps.scaled(amount));
            // Only the framed square is flattened (a big photo's whole frame
            // is not copied again).
            let mut face = image::imageops::crop_imm(&frame, fx, fy, side, side).to_image();
            drop(frame);
            for p in face.pixels_mut() {
                let mut d = BACKGROUND;
                blend(&mut d, p.0, 1.0);
                p.0 = d;
            }
            Ok((resize(&face, tile, tile, FilterType::Triangle), limited.scale < 1.0))
        })
        .collect()
}
