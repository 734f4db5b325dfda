//! mien's own landmark file, FDP JSON (docs/points.md, "mien's landmark
//! file"): read into [`Landmarks`], written from them.

use std::path::Path;

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::{Landmarks, N_POINTS, RigidRegion, estimate_forehead};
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
    /// Regions that must not bend (glasses…), drawn over the moving face.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rigid: Vec<FdpRigid>,
}

/// A rigid region in FDP JSON: an outline (at least three `[x, y]`
/// corners) and holes cut out of it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FdpRigid {
    /// What it is, for people reading the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub outline: Vec<[f32; 2]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub holes: Vec<Vec<[f32; 2]>>,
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
            rigid: l
                .rigid()
                .iter()
                .map(|r| FdpRigid {
                    name: r.name.clone(),
                    outline: r.outline.iter().map(|p| [p.x, p.y]).collect(),
                    holes: r.holes.iter().map(|h| h.iter().map(|p| [p.x, p.y]).collect()).collect(),
                })
                .collect(),
        }
    }
}

/// The rigid regions of an FDP file, checked: every polygon has three or
/// more corners, all finite. `key` names the list in errors (`rigid`).
pub fn rigid_regions(raw: &[FdpRigid], file: &Path, key: &str) -> Result<Vec<RigidRegion>> {
    let polygon = |corners: &[[f32; 2]], at: String| -> Result<Vec<Vec2>> {
        if corners.len() < 3 {
            return Err(Error::bad(
                Place::new(file, format!("key `{at}`")),
                format!("a polygon of {} corners", corners.len()),
                "give at least three [x, y] corners, in order around the region",
            ));
        }
        if let Some(i) = corners.iter().position(|c| !c[0].is_finite() || !c[1].is_finite()) {
            return Err(Error::bad(
                Place::new(file, format!("key `{at}[{i}]`")),
                "the corner's coordinates are not finite numbers".to_string(),
                "",
            ));
        }
        Ok(corners.iter().map(|c| Vec2::new(c[0], c[1])).collect())
    };
    raw.iter()
        .enumerate()
        .map(|(i, r)| {
            Ok(RigidRegion {
                name: r.name.clone(),
                outline: polygon(&r.outline, format!("{key}[{i}].outline"))?,
                holes: r
                    .holes
                    .iter()
                    .enumerate()
                    .map(|(j, h)| polygon(h, format!("{key}[{i}].holes[{j}]")))
                    .collect::<Result<_>>()?,
            })
        })
        .collect()
}

/// A file of rigid regions alone (`--rigid FILE`, a timeline's `rigid`):
/// `{"rigid": [...]}`, as in an FDP file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RigidFile {
    rigid: Vec<FdpRigid>,
}

/// Reads a file of rigid regions (docs/points.md, "Rigid regions") for a
/// picture of `size`.
pub fn load_rigid(path: &Path, size: (u32, u32), limits: &crate::limits::Limits) -> Result<Vec<RigidRegion>> {
    let text = crate::input::read_text(path, "the rigid regions file", limits)?;
    let raw: RigidFile = serde_json::from_str(crate::input::strip_bom(&text)).map_err(|e| {
        Error::bad(
            Place::new(path, format!("line {}, column {}", e.line(), e.column())),
            format!("not a rigid regions file: {}", crate::input::json_message(&e)),
            "write {\"rigid\": [{\"outline\": [[x, y], …], \"holes\": [[[x, y], …]]}]} (docs/points.md, \"Rigid regions\")",
        )
    })?;
    let regions = rigid_regions(&raw.rigid, path, "rigid")?;
    super::rigid_inside(&regions, size.0, size.1)
        .map_err(|(at, what, hint)| Error::bad(Place::new(path, at), what, hint))?;
    Ok(regions)
}

/// Adds the regions of the rigid regions file `path` to `landmarks` (after
/// those its own file gave), for a picture of `size`.
pub fn add_rigid_file(
    landmarks: &mut Landmarks,
    path: &Path,
    size: (u32, u32),
    limits: &crate::limits::Limits,
) -> Result<()> {
    let more = load_rigid(path, size, limits)?;
    landmarks.rigid.extend(more);
    Ok(())
}

/// Parses mien's FDP JSON. Point 1 (forehead) may be left out: it is estimated.
pub fn parse_fdp_json(text: &str, file: &Path) -> Result<(Landmarks, Option<(u32, u32)>)> {
    let text = crate::input::strip_bom(text);
    let raw: FdpFile = serde_json::from_str(text).map_err(|e| {
        Error::bad(
            Place::new(file, format!("line {}, column {}", e.line(), e.column())),
            format!("not a valid mien FDP file: {}", crate::input::json_message(&e)),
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
    l.rigid = rigid_regions(&raw.rigid, file, "rigid")?;
    if !seen[0] {
        estimate_forehead(&mut l);
    }
    Ok((l, raw.image.map(|s| (s.width, s.height))))
}
