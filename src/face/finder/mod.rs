//! The landmark finder: the face's points from the picture alone.
//!
//! MediaPipe's short-range face detector and its 468-point face mesh
//! (Apache-2.0; `models/`, embedded in the binary and run by the pure-Rust
//! runtime rten) find each face:
//!
//! 1. **detect** on views of the picture: the whole of it (letterboxed to a
//!    square) and a 3×3 grid of overlapping half-size tiles, so a face a
//!    sixth of the picture wide is still found; each view also turned by
//!    90°, 180° and 270°, so a face lying on its side or upside down is
//!    seen upright once. Detections of one face in several views merge;
//! 2. **crop** a square 1.5 × the face box, turned so the detector's eye
//!    keypoints lie level (a tilted head is cropped upright);
//! 3. **mesh** the crop. The mesh must say "a face" and come out upright in
//!    the crop (mouth below the eyes, right eye on the left); if not, the
//!    crop is tried turned by 180°, 90° and −90°;
//! 4. **refine**: crop again around the mesh itself (level on its eye
//!    corners) and mesh once more;
//! 5. **map** the 468 points to mien's 66 or to iBUG's 68 (`mapping.rs`).
//!
//! Everything runs on one thread in a fixed order, so the same picture
//! gives the same points, to the bit, on every run and machine thread count.

mod crop;
mod detect;
pub mod mapping;
mod nets;

use glam::Vec2;
use image::RgbaImage;

pub use crop::Square;
use crop::{Border, Pyramid};
pub use nets::MESH_POINTS;

use crate::error::Result;

/// One face found: its 468 mesh points in picture pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub mesh: Vec<Vec2>,
    /// The mesh's confidence that this is a face, 0 to 1.
    pub score: f32,
    /// Where it was meshed (after refinement).
    pub crop: Square,
    /// How far the last refinement pass moved the points (mean, in eye
    /// spans): a mesh that fits its face barely moves when re-cropped
    /// around itself.
    pub drift: f32,
}

impl Found {
    /// How well the mesh fits: its face score, less for drift (a mesh the
    /// wrong way up scores about 0.6, one cropped at the wrong scale keeps
    /// drifting).
    pub fn fit(&self) -> f32 {
        self.score - 5.0 * self.drift
    }

    /// Whether `p` lies inside the mesh's bounding box.
    pub fn covers(&self, p: Vec2) -> bool {
        let (lo, hi) = self
            .mesh
            .iter()
            .fold((Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)), |(lo, hi), q| {
                (lo.min(*q), hi.max(*q))
            });
        p.cmpge(lo).all() && p.cmple(hi).all()
    }

    /// The midpoint of the outer eye corners.
    pub fn eyes(&self) -> Vec2 {
        (self.mesh[mapping::RIGHT_EYE_OUTER] + self.mesh[mapping::LEFT_EYE_OUTER]) / 2.0
    }

    /// The distance between the outer eye corners, in pixels: the face's
    /// size for ordering and for error figures.
    pub fn eye_span(&self) -> f32 {
        self.mesh[mapping::RIGHT_EYE_OUTER].distance(self.mesh[mapping::LEFT_EYE_OUTER])
    }
}

/// The mesh's face-presence score below which a crop holds no face.
const MIN_FACE: f32 = 0.5;
/// Refinement stops once a pass moves the points less than this (mean, in
/// eye spans), or after `MAX_REFINE` passes.
const SETTLED: f32 = 0.01;
const MAX_REFINE: usize = 4;
/// A mesh whose last refinement still moved it more than this did not fit a
/// face. Measured on the test pictures: real faces (photos, drawings, small,
/// tilted, upside down) settle to 0.001–0.0065 within three passes; the
/// shapes the mesh mistook for one (a space suit's folds, a cap badge) keep
/// moving by 0.04–0.11 a pass.
const MAX_DRIFT: f32 = 0.03;
/// A mesh this good (score less drift, [`Found::fit`]) is taken as the face
/// it covers: other detections inside it are not meshed.
const GOOD_FIT: f32 = 0.95;
/// Crop side over the face box (MediaPipe's own factor).
const CROP_SCALE: f32 = 1.5;
/// At most this many detections are meshed.
const MAX_FACES: usize = 16;

/// The squares the detector looks at: the whole picture and a 3×3 grid of
/// half-size tiles, each at four quarter turns.
fn views(size: Vec2) -> Vec<Square> {
    let long = size.x.max(size.y);
    let mut squares = vec![(size / 2.0, long)];
    let tile = long / 2.0;
    let spots = |extent: f32| -> Vec<f32> {
        if extent <= tile {
            vec![extent / 2.0]
        } else {
            (0..3).map(|i| tile / 2.0 + (extent - tile) * i as f32 / 2.0).collect()
        }
    };
    for &y in &spots(size.y) {
        for &x in &spots(size.x) {
            squares.push((Vec2::new(x, y), tile));
        }
    }
    let mut out = Vec::new();
    for quarter in 0..4 {
        let angle = quarter as f32 * std::f32::consts::FRAC_PI_2;
        out.extend(squares.iter().map(|&(centre, side)| Square { centre, side, angle }));
    }
    out
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x.clamp(-100.0, 100.0)).exp())
}

/// Meshes one crop: the points in picture pixels, the face score, and
/// whether the face came out upright in the crop.
fn mesh_at(pyr: &Pyramid, sq: &Square) -> Result<(Vec<Vec2>, f32, bool)> {
    let n = nets::MESH_SIDE;
    let (raw, flag) = nets::mesh(pyr.crop(sq, n, 0.0, 1.0, Border::Edge))?;
    let local: Vec<Vec2> = raw.chunks_exact(3).map(|p| Vec2::new(p[0], p[1]) / n as f32).collect();
    let eyes = (local[mapping::RIGHT_EYE_OUTER] + local[mapping::LEFT_EYE_OUTER]) / 2.0;
    let mouth = (local[mapping::UPPER_LIP_INNER_MIDDLE] + local[mapping::LOWER_LIP_INNER_MIDDLE]) / 2.0;
    let upright = mouth.y > eyes.y
        && local[mapping::RIGHT_EYE_OUTER].x < local[mapping::LEFT_EYE_OUTER].x
        && (mouth.x - eyes.x).abs() < (mouth.y - eyes.y);
    let points = local.iter().map(|p| sq.to_image(p.x, p.y)).collect();
    Ok((points, sigmoid(flag), upright))
}

/// The square around a mesh, level on its eye corners.
fn square_around(mesh: &[Vec2]) -> Square {
    let d = mesh[mapping::LEFT_EYE_OUTER] - mesh[mapping::RIGHT_EYE_OUTER];
    let angle = d.y.atan2(d.x);
    let (s, c) = angle.sin_cos();
    let (ex, ey) = (Vec2::new(c, s), Vec2::new(-s, c));
    let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
    for p in mesh {
        let q = Vec2::new(p.dot(ex), p.dot(ey));
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let mid = (lo + hi) / 2.0;
    Square {
        centre: ex * mid.x + ey * mid.y,
        side: (hi - lo).max_element() * CROP_SCALE,
        angle,
    }
}

/// Meshes a detection: turned crops until one is an upright face, then one
/// refinement. None if no turn gives a face.
fn mesh_detection(pyr: &Pyramid, d: &detect::Detection) -> Result<Option<Found>> {
    let eyes = d.keys[1] - d.keys[0];
    let base = Square {
        centre: d.centre,
        side: d.size * CROP_SCALE,
        angle: eyes.y.atan2(eyes.x),
    };
    use std::f32::consts::{FRAC_PI_2, PI};
    for turn in [0.0, PI, FRAC_PI_2, -FRAC_PI_2] {
        crate::cancel::check()?;
        let sq = Square {
            angle: base.angle + turn,
            ..base
        };
        let (mesh, score, upright) = mesh_at(pyr, &sq)?;
        if score < MIN_FACE || !upright {
            continue;
        }
        // Refine: re-crop around the mesh and mesh again, until it settles.
        let span = mesh[mapping::RIGHT_EYE_OUTER]
            .distance(mesh[mapping::LEFT_EYE_OUTER])
            .max(1e-3);
        let mut best = Found {
            mesh,
            score,
            crop: sq,
            drift: f32::MAX,
        };
        for _ in 0..MAX_REFINE {
            crate::cancel::check()?;
            let crop = square_around(&best.mesh);
            let (mesh, score, upright) = mesh_at(pyr, &crop)?;
            if score < MIN_FACE || !upright {
                break;
            }
            let drift =
                best.mesh.iter().zip(&mesh).map(|(a, b)| a.distance(*b)).sum::<f32>() / (mesh.len() as f32 * span);
            best = Found {
                mesh,
                score,
                crop,
                drift,
            };
            if drift < SETTLED {
                break;
            }
        }
        return Ok((best.drift <= MAX_DRIFT).then_some(best));
    }
    Ok(None)
}

/// Every face in the picture, largest (widest eye span) first.
pub fn find_faces(img: &RgbaImage) -> Result<Vec<Found>> {
    nets::load()?;
    let pyr = Pyramid::new(img);
    let views = views(pyr.size());
    let per_view = detect_views(&pyr, &views)?;
    faces_in(&pyr, per_view)
}

/// The largest face in the picture, found in as few views as it takes:
/// the whole picture upright, then the upright tiles as well, and only if
/// neither gives a face that fits well (`GOOD_FIT`), every view
/// ([`find_faces`]). A photo of one upright face needs one view of the 40.
/// The stages are fixed, so the same picture gives the same points.
pub fn find_largest_face(img: &RgbaImage) -> Result<Option<Found>> {
    nets::load()?;
    let pyr = Pyramid::new(img);
    let views = views(pyr.size());
    // The whole picture, then its upright tiles, then the turned views
    // ([`views`] lists the upright ones first, a quarter of them).
    let mut per_view = Vec::new();
    for end in [1, views.len() / 4, views.len()] {
        per_view.extend(detect_views(&pyr, &views[per_view.len()..end])?);
        let faces = faces_in(&pyr, per_view.clone())?;
        if end == views.len() || faces.first().is_some_and(|f| f.fit() >= GOOD_FIT) {
            return Ok(faces.into_iter().next());
        }
    }
    Ok(None) // not reached: the last stage takes every view
}

/// The detections in each of `views`, in parallel (each on one thread) and
/// collected in order, so the result does not depend on the thread count.
fn detect_views(pyr: &Pyramid, views: &[Square]) -> Result<Vec<Vec<detect::Detection>>> {
    use rayon::prelude::*;
    let n = nets::DETECTOR_SIDE;
    views
        .par_iter()
        .map(|view| {
            crate::cancel::check()?;
            let (boxes, logits) = nets::detect(pyr.crop(view, n, -1.0, 1.0, Border::Black))?;
            Ok(detect::decode(view, &boxes, &logits))
        })
        .collect()
}

/// The faces the detections of every view show, largest first.
fn faces_in(pyr: &Pyramid, per_view: Vec<Vec<detect::Detection>>) -> Result<Vec<Found>> {
    let merged = detect::merge(per_view.into_iter().flatten().collect());
    let mut found: Vec<Found> = Vec::new();
    for d in merged.iter().take(MAX_FACES) {
        // A detection inside a face already meshed well is that face again.
        if found.iter().any(|f| f.fit() >= GOOD_FIT && f.covers(d.centre)) {
            continue;
        }
        let Some(f) = mesh_detection(pyr, d)? else { continue };
        // Detections of one face (from views of other scales or turns) mesh
        // to overlapping meshes (faces in a picture do not overlap so far
        // that one's eyes are inside the other): keep the one that fits best.
        let same = found.iter().position(|g| g.covers(f.eyes()) || f.covers(g.eyes()));
        match same {
            Some(i) if found[i].fit() >= f.fit() => {}
            Some(i) => found[i] = f,
            None => found.push(f),
        }
    }
    found.sort_by(|a, b| b.eye_span().total_cmp(&a.eye_span()));
    Ok(found)
}

/// The `--landmarks` value (and a timeline's `landmarks = "auto"`) that asks
/// for the finder instead of a file; a file named `auto` is `./auto`.
pub const AUTO: &str = "auto";

/// Whether a landmarks argument asks for the finder.
pub fn is_auto(landmarks: &std::path::Path) -> bool {
    landmarks.as_os_str() == AUTO
}

/// What messages call a face's points: the landmark file, or for `auto`
/// the picture they were found in.
pub fn points_name(image_file: &std::path::Path, landmarks: &std::path::Path) -> std::path::PathBuf {
    if is_auto(landmarks) {
        format!("{} (points found by --landmarks auto)", image_file.display()).into()
    } else {
        landmarks.to_path_buf()
    }
}

/// The error for a picture the finder sees no face in.
pub fn no_face(image_file: &std::path::Path) -> crate::error::Error {
    crate::error::Error::bad(
        crate::error::Place::new(image_file, ""),
        "no face found in this picture",
        "the finder looks for a face seen from the front or partly turned, not in profile; for a drawing it misses, \
         place the points by hand: start from `mien sample-face DIR`'s sample.json, edit it, and check it \
         with `mien inspect --face PICTURE --landmarks FILE -o out/points.png`",
    )
}

/// mien's 66 points of the largest face in the picture.
///
/// The last few pictures' points are kept (by a digest of the pixels): a
/// pack renders many stickers of one face, and a fit renders a clip at
/// several frame rates, each loading the face again.
pub fn landmarks_of(img: &RgbaImage, image_file: &std::path::Path) -> Result<crate::face::Landmarks> {
    use std::hash::{Hash, Hasher};
    static SEEN: std::sync::Mutex<Vec<(u64, crate::face::Landmarks)>> = std::sync::Mutex::new(Vec::new());
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (img.dimensions(), img.as_raw()).hash(&mut h);
    let key = h.finish();
    let cached = SEEN
        .lock()
        .ok()
        .and_then(|seen| seen.iter().find(|e| e.0 == key).map(|e| e.1.clone()));
    if let Some(l) = cached {
        return Ok(l);
    }
    let Some(face) = find_largest_face(img)? else {
        return Err(no_face(image_file));
    };
    let l = mapping::to_fdp(&face.mesh);
    if let Ok(mut seen) = SEEN.lock() {
        if seen.len() >= 4 {
            seen.remove(0);
        }
        seen.push((key, l.clone()));
    }
    Ok(l)
}
