//! The neutral face: its 66 2D feature points (docs/points.md), the face's own axes, and
//! the FAPU units measured on it (docs/fapu.md).
//!
//! Loads mien's FDP JSON and imports the iBUG 300-W 68-point `.pts` layout,
//! validates the points (count, IDs, inside the image, no duplicates, units not
//! degenerate) and returns a [`Face`] that later stages trust.

use std::path::Path;

use glam::Vec2;

use crate::error::{Error, Place, Result};

mod fdp;
pub mod finder;
mod ibug;

pub use fdp::{FdpFile, FdpPoint, FdpRigid, ImageSize, add_rigid_file, load_rigid, parse_fdp_json, rigid_regions};
pub use ibug::{BROW_THICKNESS, from_ibug, parse_pts, to_pts};

// Curves through feature points: the mesh densifies lines with them
// (picture::mesh) and the rig follows the lips along them.
/// Catmull-Rom point at `t` between p1 and p2.
pub fn catmull_rom(p0: Vec2, p1: Vec2, p2: Vec2, p3: Vec2, t: f32) -> Vec2 {
    let (t2, t3) = (t * t, t * t * t);
    0.5 * ((2.0 * p1)
        + (p2 - p0) * t
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3)
}

/// The curve point of `ids` at `t` over `points` (indexed by ID − 1). An end
/// span repeats its end point as the outer control (p0 = p1 or p3 = p2),
/// which keeps the curve inside the polyline's hull there.
pub fn curve_point(points: &[Vec2; N_POINTS], ids: [u8; 4], t: f32) -> Vec2 {
    let p = |id: u8| points[id as usize - 1];
    catmull_rom(p(ids[0]), p(ids[1]), p(ids[2]), p(ids[3]), t)
}

/// Number of 2D-FDP points (IDs 1..=66).
pub const N_POINTS: usize = 66;

/// Subject's left or right (docs/points.md: MPEG-4's convention, the subject's own side).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// A region of the picture that must not bend (picture::rigid,
/// docs/points.md "Rigid regions"): an outline and the holes cut out of it (a pair of glasses is
/// the frames' outline with the two lenses as holes).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RigidRegion {
    /// What it is ("glasses"), for people reading the file.
    pub name: Option<String>,
    pub outline: Vec<Vec2>,
    pub holes: Vec<Vec<Vec2>>,
}

impl RigidRegion {
    /// The outline's bounding box: its least and greatest corner.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let lo = self.outline.iter().fold(Vec2::splat(f32::MAX), |m, &p| m.min(p));
        let hi = self.outline.iter().fold(Vec2::splat(f32::MIN), |m, &p| m.max(p));
        (lo, hi)
    }

    /// The same region moved by `f`.
    pub fn map(&self, f: &impl Fn(Vec2) -> Vec2) -> RigidRegion {
        RigidRegion {
            name: self.name.clone(),
            outline: self.outline.iter().map(|&p| f(p)).collect(),
            holes: self.holes.iter().map(|h| h.iter().map(|&p| f(p)).collect()).collect(),
        }
    }
}

/// The 66 feature points, indexed by ID (1-based, as in docs/points.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Landmarks {
    /// Pixel coordinates; pixel (i, j) covers [i, i+1) × [j, j+1).
    pos: [Vec2; N_POINTS],
    /// Points that were estimated rather than given (e.g. by iBUG import).
    derived: [bool; N_POINTS],
    /// The picture is a mirror image: the subject's right side is on the
    /// image's right (see [`Face::new`]).
    mirrored: bool,
    /// Regions of the picture that must not bend (picture::rigid).
    rigid: Vec<RigidRegion>,
}

impl Landmarks {
    pub fn new(pos: [Vec2; N_POINTS], derived: [bool; N_POINTS]) -> Self {
        Landmarks {
            pos,
            derived,
            mirrored: false,
            rigid: Vec::new(),
        }
    }
    /// The regions that must not bend.
    pub fn rigid(&self) -> &[RigidRegion] {
        &self.rigid
    }
    /// Sets the regions that must not bend.
    pub fn set_rigid(&mut self, rigid: Vec<RigidRegion>) {
        self.rigid = rigid;
    }
    /// Whether the points are declared to be of a mirrored picture.
    pub fn mirrored(&self) -> bool {
        self.mirrored
    }
    /// Declares the picture mirrored (or not).
    pub fn set_mirrored(&mut self, mirrored: bool) {
        self.mirrored = mirrored;
    }
    /// The point with ID `id` (1..=66, docs/points.md).
    pub fn get(&self, id: u8) -> Vec2 {
        self.pos[id as usize - 1]
    }
    pub fn set(&mut self, id: u8, p: Vec2) {
        self.pos[id as usize - 1] = p;
    }
    pub fn is_derived(&self, id: u8) -> bool {
        self.derived[id as usize - 1]
    }
    pub fn positions(&self) -> &[Vec2; N_POINTS] {
        &self.pos
    }
    pub fn mean(&self, ids: impl IntoIterator<Item = u8>) -> Vec2 {
        let mut sum = Vec2::ZERO;
        let mut n = 0.0;
        for id in ids {
            sum += self.get(id);
            n += 1.0;
        }
        sum / n
    }
    /// The same face moved by `f` (used to test tilted heads).
    pub fn map(&self, f: impl Fn(Vec2) -> Vec2) -> Self {
        Landmarks {
            pos: self.pos.map(&f),
            derived: self.derived,
            mirrored: self.mirrored,
            rigid: self.rigid.iter().map(|r| r.map(&f)).collect(),
        }
    }
}

/// The face's own frame (docs/points.md, "Left and right, up").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Unit vector from the right-eye centre to the left-eye centre.
    pub horizontal: Vec2,
    /// Unit vector perpendicular to `horizontal`, pointing away from the chin.
    pub up: Vec2,
    /// A point on the face midline (between the eye centres).
    pub mid: Vec2,
}

impl Axes {
    pub fn from_landmarks(l: &Landmarks) -> Self {
        let right_eye = l.mean(27..=32);
        let left_eye = l.mean(33..=38);
        let horizontal = (left_eye - right_eye).normalize_or(Vec2::X);
        let mid = (left_eye + right_eye) * 0.5;
        let perp = horizontal.perp();
        let to_chin = l.get(9) - mid;
        let up = if perp.dot(to_chin) > 0.0 { -perp } else { perp };
        Axes { horizontal, up, mid }
    }
    /// Signed offset of `p` from the midline, positive toward the subject's left.
    pub fn across(&self, p: Vec2) -> f32 {
        (p - self.mid).dot(self.horizontal)
    }
}

/// FAPU, measured on the neutral face (docs/fapu.md). Per-side arrays are
/// `[left, right]` (the subject's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fapu {
    pub irisd: [f32; 2],
    pub brw: [f32; 2],
    pub brh: [f32; 2],
    pub brs: f32,
    pub mns: f32,
    pub mw: f32,
    pub mh: f32,
    pub lips: f32,
    /// Sneer unit of points 52, 54, 60, 62 in that order.
    pub sns: [f32; 4],
}

/// Index into per-side arrays.
pub fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The IDs of a lip's polygon (docs/points.md).
pub const UPPER_LIP: [u8; 8] = [51, 52, 53, 54, 55, 56, 57, 58];
pub const LOWER_LIP: [u8; 8] = [59, 60, 61, 62, 63, 64, 65, 66];
/// The mouth cavity polygon (docs/points.md).
pub const CAVITY: [u8; 10] = [51, 58, 57, 56, 55, 63, 64, 65, 66, 59];

impl Fapu {
    fn measure(l: &Landmarks) -> Self {
        let d = |a: u8, b: u8| l.get(a).distance(l.get(b));
        let mid = |a: u8, b: u8| (l.get(a) + l.get(b)) * 0.5;
        let irisd = [mid(34, 35).distance(mid(37, 38)), mid(28, 29).distance(mid(31, 32))];
        let brw = [d(22, 24), d(17, 19)];
        let brh = [
            l.mean(22..=26).distance(mid(34, 35)),
            l.mean(17..=21).distance(mid(28, 29)),
        ];
        let mouth_centre = mid(57, 65);
        let mh = d(53, 61);
        let upper_c = l.mean(UPPER_LIP);
        let lower_c = l.mean(LOWER_LIP);
        Fapu {
            irisd,
            brw,
            brh,
            brs: d(19, 24),
            mns: l.get(44).distance(mouth_centre),
            mw: d(51, 55),
            mh,
            lips: (mh - d(57, 65)) / 2.0,
            sns: [
                l.get(52).distance(upper_c),
                l.get(54).distance(upper_c),
                l.get(60).distance(lower_c),
                l.get(62).distance(lower_c),
            ],
        }
    }

    /// Each unit with its name and the points it is measured between, for
    /// `inspect` and for error messages.
    pub fn table(&self) -> Vec<(&'static str, f32, &'static str)> {
        vec![
            ("IRISD left", self.irisd[0], "mid(34,35)-mid(37,38)"),
            ("IRISD right", self.irisd[1], "mid(28,29)-mid(31,32)"),
            ("BRW left", self.brw[0], "22-24"),
            ("BRW right", self.brw[1], "17-19"),
            ("BRH left", self.brh[0], "centroid(22..26)-mid(34,35)"),
            ("BRH right", self.brh[1], "centroid(17..21)-mid(28,29)"),
            ("BRS", self.brs, "19-24"),
            ("MNS", self.mns, "44-mid(57,65)"),
            ("MW", self.mw, "51-55"),
            ("MH", self.mh, "53-61"),
            ("LIPS", self.lips, "(MH-|57-65|)/2"),
            ("SNS 52", self.sns[0], "52-centroid(51..58)"),
            ("SNS 54", self.sns[1], "54-centroid(51..58)"),
            ("SNS 60", self.sns[2], "60-centroid(59..66)"),
            ("SNS 62", self.sns[3], "62-centroid(59..66)"),
        ]
    }
}

/// A validated neutral face: points, axes and units. Made only by
/// [`Face::new`], so its units are positive and its points in order.
#[derive(Debug, Clone)]
pub struct Face {
    pub(crate) landmarks: Landmarks,
    pub(crate) axes: Axes,
    pub(crate) fapu: Fapu,
    /// Image size in pixels the points refer to.
    pub(crate) width: u32,
    pub(crate) height: u32,
}

/// Separation (px) the mesh gives lip points that coincide: half a pixel,
/// or a twentieth of the lip unit on a small face ([`Face::lip_seam`]).
pub const SEAM: f32 = 0.5;

/// A drawn gap between the inner lips up to this share of the mouth's
/// width (MW) is the line where they touch, not an opening: the sample's
/// and the cartoons' 2 px stroke at a 92 px mouth (2.2 %), a photo's closed
/// lips (1.5 %). A photo showing its teeth has 13 %.
pub const LIP_CONTACT: f32 = 0.025;

impl Face {
    /// How far apart the mesh keeps the two inner lip lines where they
    /// touch ([`SEAM`], at most a twentieth of LIPS).
    pub fn lip_seam(&self) -> f32 {
        SEAM.min(0.05 * self.fapu.lips)
    }
    /// The gap the picture draws between inner lip points `upper` and
    /// `lower` (their height apart along the face's up axis), where it is
    /// wider than the line where lips touch ([`LIP_CONTACT`] × MW): a
    /// mouth parted or showing its teeth there. `None` where the lips are
    /// drawn together.
    pub fn parted_gap(&self, upper: u8, lower: u8) -> Option<f32> {
        let gap = (self.landmarks.get(upper) - self.landmarks.get(lower)).dot(self.axes.up);
        (gap > LIP_CONTACT * self.fapu.mw).then_some(gap)
    }
    /// The validated points.
    pub fn landmarks(&self) -> &Landmarks {
        &self.landmarks
    }
    /// The face's own axes.
    pub fn axes(&self) -> &Axes {
        &self.axes
    }
    /// The units measured on it.
    pub fn fapu(&self) -> &Fapu {
        &self.fapu
    }
    /// The size of the picture the points refer to.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
}

/// Smallest FAPU accepted (pixels).
pub const MIN_UNIT: f32 = 0.1;

/// Pairs of points that docs/points.md allows to coincide on a closed mouth.
const MAY_COINCIDE: [(u8, u8); 5] = [(51, 59), (55, 63), (56, 64), (57, 65), (58, 66)];

impl Face {
    /// Validates `landmarks` against an image of `width` × `height`; `file` names
    /// the landmark file in errors.
    pub fn new(mut landmarks: Landmarks, width: u32, height: u32, file: &Path) -> Result<Face> {
        let bad = |at: String, what: String, hint: &str| Error::bad(Place::new(file, at), what, hint);
        check_placed(&landmarks, width, height).map_err(|(at, what, hint)| bad(at, what, hint))?;
        let axes = Axes::from_landmarks(&landmarks);
        close_crossed_seams(&mut landmarks, &axes);
        let fapu = Fapu::measure(&landmarks);
        check_units(&fapu).map_err(|(at, what, hint)| bad(at, what, hint))?;
        check_order(&landmarks, &axes).map_err(|(at, what, hint)| bad(at, what, hint))?;
        check_handedness(&landmarks, &axes).map_err(|(at, what, hint)| bad(at, what, hint))?;
        Ok(Face {
            landmarks,
            axes,
            fapu,
            width,
            height,
        })
    }
}

/// A problem with the points: where (point IDs), what, and what to do.
type Problem = (String, String, &'static str);

/// Every rigid region at least partly on the picture.
pub(crate) fn rigid_inside(regions: &[RigidRegion], width: u32, height: u32) -> std::result::Result<(), Problem> {
    for (i, r) in regions.iter().enumerate() {
        let (lo, hi) = r.bounds();
        if hi.x <= 0.0 || hi.y <= 0.0 || lo.x >= width as f32 || lo.y >= height as f32 {
            return Err((
                format!("key `rigid[{i}].outline`"),
                format!(
                    "the region ({:.0}, {:.0})–({:.0}, {:.0}) lies outside the {width}×{height} image",
                    lo.x, lo.y, hi.x, hi.y
                ),
                "give the region's corners in the picture's pixels",
            ));
        }
    }
    Ok(())
}

/// Every point finite, inside the picture, and on its own spot (but the
/// pairs a closed mouth may share).
fn check_placed(landmarks: &Landmarks, width: u32, height: u32) -> std::result::Result<(), Problem> {
    for id in 1..=N_POINTS as u8 {
        let p = landmarks.get(id);
        if !p.is_finite() {
            return Err((format!("point {id}"), "coordinates are not finite numbers".into(), ""));
        }
        if p.x < 0.0 || p.y < 0.0 || p.x > width as f32 || p.y > height as f32 {
            return Err((
                format!("point {id}"),
                format!("({:.1}, {:.1}) lies outside the {width}×{height} image", p.x, p.y),
                "check that the landmarks belong to this image (and its size/scale)",
            ));
        }
    }
    rigid_inside(&landmarks.rigid, width, height)?;
    for a in 1..=N_POINTS as u8 {
        for b in a + 1..=N_POINTS as u8 {
            if MAY_COINCIDE.contains(&(a, b)) {
                continue;
            }
            if landmarks.get(a).distance(landmarks.get(b)) < 0.05 {
                return Err((
                    format!("points {a} and {b}"),
                    format!("both lie at ({:.1}, {:.1})", landmarks.get(a).x, landmarks.get(a).y),
                    "each feature point needs its own position; only the lip corners (51/59, 55/63) and the inner lip lines may coincide",
                ));
            }
        }
    }
    Ok(())
}

/// Landmark tools often draw a closed mouth's inner lines crossed by a
/// pixel (the lower above the upper). Such a pair is the same closed seam:
/// both go on their midpoint, so opening the mouth opens it.
fn close_crossed_seams(landmarks: &mut Landmarks, axes: &Axes) {
    for (a, b) in [(56, 64), (57, 65), (58, 66)] {
        let (pa, pb) = (landmarks.get(a), landmarks.get(b));
        if (pa - pb).dot(axes.up) < 0.0 {
            landmarks.set(a, (pa + pb) * 0.5);
            landmarks.set(b, (pa + pb) * 0.5);
        }
    }
}

fn check_units(fapu: &Fapu) -> std::result::Result<(), Problem> {
    // Units must be positive (docs/fapu.md). A unit under a tenth of a pixel
    // cannot drive a visible motion even on a 16-pixel sticker and means
    // points were swapped or collapsed.
    for (name, value, points) in fapu.table() {
        if value.is_nan() || value < MIN_UNIT {
            return Err((
                format!("points {points}"),
                format!("the unit {name} is {value:.2} px, too small to animate"),
                "the points that measure it coincide or are out of order; check the layout in docs/points.md",
            ));
        }
    }
    Ok(())
}

/// The features in order along the face's own axes.
fn check_order(l: &Landmarks, axes: &Axes) -> std::result::Result<(), Problem> {
    // Order checks, along the face's own axes.
    let up = |a: u8, b: u8| (l.get(a) - l.get(b)).dot(axes.up);
    let across = |a: u8, b: u8| (l.get(a) - l.get(b)).dot(axes.horizontal);
    let checks: [(bool, &str, &str); 8] = [
        (
            up(28, 32) > 0.0 && up(29, 31) > 0.0,
            "points 28,29 / 31,32",
            "the right upper lid is not above the lower lid",
        ),
        (
            up(34, 38) > 0.0 && up(35, 37) > 0.0,
            "points 34,35 / 37,38",
            "the left upper lid is not above the lower lid",
        ),
        (
            up(18, 28) > 0.0 && up(23, 35) > 0.0,
            "points 18 / 28, 23 / 35",
            "a brow is not above its eye",
        ),
        (
            up(44, 57) > 0.0,
            "points 44 / 57",
            "the nose base is not above the mouth",
        ),
        (
            up(53, 61) > 0.0,
            "points 53 / 61",
            "the upper lip is not above the lower lip",
        ),
        (up(61, 9) > 0.0, "points 61 / 9", "the chin is not below the mouth"),
        (
            across(55, 51) > 0.0,
            "points 51 / 55",
            "the mouth corners are swapped (51 is the subject's right corner, on the image's left)",
        ),
        (
            across(24, 19) > 0.0 && across(36, 27) > 0.0,
            "points 19 / 24, 27 / 36",
            "left and right features are swapped",
        ),
    ];
    for (ok, at, what) in checks {
        if !ok {
            return Err((at.into(), what.into(), "see the point layout in docs/points.md"));
        }
    }
    Ok(())
}

/// Handedness: the checks above hold for a mirrored set of points too (the
/// face's own axes mirror with it). Walking from the subject's right eye to
/// its left eye, the chin lies clockwise in an upright or rotated picture
/// (image y points down) and anticlockwise in a mirror image: a rotation
/// never changes that sign, a mirror always does.
fn check_handedness(l: &Landmarks, axes: &Axes) -> std::result::Result<(), Problem> {
    let to_chin = l.get(9) - axes.mid;
    let clockwise = axes.horizontal.perp_dot(to_chin) > 0.0;
    match (clockwise, l.mirrored) {
        (true, true) => Err((
            "key `mirrored`".into(),
            "the points are declared mirrored, but the subject's right eye (27–32) is on the image's left as in an unmirrored picture".into(),
            "remove `mirrored` (or --mirrored)",
        )),
        (false, false) => Err((
            "points 27–32 / 33–38".into(),
            "left and right are mirrored: the subject's right eye (27–32) must be on the image's left".into(),
            "swap left and right points (or, if the picture itself is a mirror image, say so with `\"mirrored\": true` in the FDP file, `mirrored = true` in the timeline or --mirrored)",
        )),
        _ => Ok(()),
    }
}

/// How far [`Face::frame`] reaches past the points, as a share of their
/// extent on each side, for each picture that frames a face. They differ
/// on purpose:
/// - a contact-sheet tile is small: the face and a little hair and chin;
pub const SHEET_MARGIN: f32 = 0.25;
/// - the inspection overlay also shows the ring of mesh anchors around the
///   face;
pub const INSPECT_MARGIN: f32 = 0.3;
/// - a clip rendered at `size` is a sticker: hair, ears and some shoulder.
pub const CLIP_MARGIN: f32 = 0.35;

impl Face {
    /// A square around the face (its points grown by `margin` × their extent
    /// on each side), kept inside the image: `(x, y, side)` in pixels. Used to
    /// frame contact-sheet tiles and the inspection overlay on big pictures.
    pub fn frame(&self, margin: f32) -> (u32, u32, u32) {
        let pts = self.landmarks.positions();
        let lo = pts.iter().fold(Vec2::splat(f32::INFINITY), |a, p| a.min(*p));
        let hi = pts.iter().fold(Vec2::splat(f32::NEG_INFINITY), |a, p| a.max(*p));
        let centre = (lo + hi) * 0.5;
        let side = ((hi - lo).max_element() * (1.0 + 2.0 * margin))
            .min(self.width.min(self.height) as f32)
            .max(1.0);
        let x = (centre.x - side / 2.0).clamp(0.0, self.width as f32 - side);
        let y = (centre.y - side / 2.0).clamp(0.0, self.height as f32 - side);
        (x as u32, y as u32, side as u32)
    }
}

/// Forehead: the chin mirrored over the brow line at 0.6 × the chin–brow distance.
pub(crate) fn estimate_forehead(l: &mut Landmarks) {
    let axes = Axes::from_landmarks(l);
    let brow = (l.mean(17..=21) + l.mean(22..=26)) * 0.5;
    let chin = l.get(9);
    let foot = brow + axes.horizontal * (chin - brow).dot(axes.horizontal);
    let f = foot + (foot - chin) * 0.6;
    l.set(1, f.max(Vec2::ZERO));
    l.derived[0] = true;
}

/// Reads a landmark file: `.pts` (iBUG 68) or `.json` (mien FDP), by extension.
pub fn load_landmarks(path: &Path, limits: &crate::limits::Limits) -> Result<(Landmarks, Option<(u32, u32)>)> {
    let text = crate::input::read_text(path, "the landmark file", limits)?;
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("pts") => Ok((from_ibug(&parse_pts(&text, path)?), None)),
        Some("json") => parse_fdp_json(&text, path),
        _ => Err(Error::Unsupported {
            place: Place::new(path, ""),
            what: "unknown landmark file type".into(),
            hint: "use an iBUG 68-point `.pts` file or a mien FDP `.json` file".into(),
        }),
    }
}
