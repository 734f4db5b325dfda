//! mien's own landmark file, FDP JSON (docs/points.md, "mien's landmark
//! file"): read into [`Landmarks`], written from them.

use std::path::Path;

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::{Landmarks, N_POINTS, estimate_forehead};
use crate::error::{Error, Place, Result};

/// mien's own landmark file (docs/points.md, "FDP JSON").
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FdpFile {
    /// Always "mien-fdp".
    pub format: String,
    /// Size of the image the points were placed on, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<ImageSize>,
    /// The picture is a mirror image (the subject's right on the image's
    /// right).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mirrored: bool,
    pub points: Vec<FdpPoint>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSize {
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FdpPoint {
    pub id: u8,
    pub x: f32,
    pub y: f32,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub derived: bool,
}

impl FdpFile {
    pub fn from_landmarks(l: &Landmarks, width: u32, height: u32) -> Self {
        FdpFile {
            format: "mien-fdp".into(),
            image: Some(ImageSize { width, height }),
            mirrored: l.mirrored,
            points: (1..=N_POINTS as u8)
                .map(|id| FdpPoint {
                    id,
                    x: l.get(id).x,
                    y: l.get(id).y,
                    derived: l.is_derived(id),
                })
                .collect(),
        }
    }
}

/// Parses mien's FDP JSON. Point 1 (forehead) may be left out: it is estimated.
pub fn parse_fdp_json(text: &str, file: &Path) -> Result<(Landmarks, Option<(u32, u32)>)> {
    let text = crate::input::strip_bom(text);
    let raw: FdpFile = serde_json::from_str(text).map_err(|e| {
        Error::bad(
            Place::new(file, format!("line {}, column {}", e.line(), e.column())),
            format!("not a valid mien FDP file: {e}"),
            "see the FDP JSON format in docs/points.md",
        )
    })?;
    if raw.format != "mien-fdp" {
        return Err(Error::bad(
            Place::new(file, "key `format`"),
            format!("format is {}, expected \"mien-fdp\"", crate::error::quote(&raw.format)),
            "",
        ));
    }
    let mut pos = [Vec2::ZERO; N_POINTS];
    let mut seen = [false; N_POINTS];
    let mut derived = [false; N_POINTS];
    for (i, p) in raw.points.iter().enumerate() {
        let at = Place::new(file, format!("points[{i}] (id {})", p.id));
        if p.id == 0 || p.id as usize > N_POINTS {
            return Err(Error::bad(
                at,
                format!("ID {} is not a 2D-FDP point", p.id),
                "IDs run from 1 to 66",
            ));
        }
        let k = p.id as usize - 1;
        if seen[k] {
            return Err(Error::bad(
                at,
                format!("point {} is given twice", p.id),
                "each ID appears once",
            ));
        }
        seen[k] = true;
        pos[k] = Vec2::new(p.x, p.y);
        derived[k] = p.derived;
    }
    let missing: Vec<String> = (1..=N_POINTS)
        .filter(|&id| !seen[id - 1] && id != 1)
        .map(|id| id.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::bad(
            Place::new(file, "points"),
            format!("{} of 66 points are missing: {}", missing.len(), missing.join(", ")),
            "a mien FDP file lists points 1..66 (1, the forehead, may be left out)",
        ));
    }
    let mut l = Landmarks::new(pos, derived);
    l.mirrored = raw.mirrored;
    if !seen[0] {
        estimate_forehead(&mut l);
    }
    Ok((l, raw.image.map(|s| (s.width, s.height))))
}
