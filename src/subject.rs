//! A face ready to animate ([`Subject`]: the picture, its validated face and
//! the mesh on it) and the loaders that make one from files: the picture
//! (bounded, checked from its header, turned upright by EXIF) and its
//! landmark file.

use std::path::{Path, PathBuf};

use glam::Vec2;
use image::RgbaImage;

use crate::error::{self, Error, Result};
use crate::face::{Face, Landmarks, N_POINTS};
use crate::input;
use crate::limits;
use crate::motion::fap::FapVector;
use crate::motion::rig::{self, RigParams};
use crate::picture::Bounds;
use crate::picture::mesh::{self, Limited, Mesh};
use crate::picture::{creases, eyes, mouth, rigid, warp};

/// A face ready to animate: the input picture, its validated neutral face and
/// the mesh built on it.
#[derive(Debug, Clone)]
pub struct Subject {
    /// The input picture, as loaded and as the warp samples it (its table
    /// is built from `mesh`, so the two are never replaced apart).
    source: warp::Source,
    face: Face,
    mesh: Mesh,
    /// The mouth interior's colours, taken from the picture.
    palette: mouth::Palette,
    /// The teeth the picture shows, if it does (mouth::Teeth).
    teeth: Option<mouth::Teeth>,
    /// Each eye's lash colour, taken from the picture.
    lashes: [[u8; 4]; 2],
    /// Each eye's lid skin and eye white (eyes::cover_colours).
    covers: [([u8; 4], [u8; 4]); 2],
    /// The regions that must not bend and the picture as loaded (`source`
    /// then samples the picture with those regions filled in: picture::rigid).
    rigid: Option<(rigid::Rigid, RgbaImage)>,
    image_file: PathBuf,
    landmarks_file: PathBuf,
}

/// A posed face: where the points went, and whether the fold guard had to
/// hold the pose back.
#[derive(Debug, Clone)]
pub struct Pose {
    points: [Vec2; N_POINTS],
    vertices: Vec<Vec2>,
    limited: Limited,
    /// Each crease's depth (picture::creases::depths).
    creases: [f32; creases::COUNT],
}

impl Pose {
    /// Where the 66 feature points went.
    pub fn points(&self) -> &[Vec2; N_POINTS] {
        &self.points
    }
    /// Where every mesh vertex went.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }
    /// Whether (and how far) the fold guard held the pose back.
    pub fn limited(&self) -> Limited {
        self.limited
    }
    /// How deep each crease is drawn (picture::creases::NAMES order).
    pub fn creases(&self) -> [f32; creases::COUNT] {
        self.creases
    }
}

/// Reads an image (PNG or JPEG) as RGBA, within the default [`limits::Limits`].
pub fn load_image(path: &Path) -> Result<RgbaImage> {
    load_image_within(path, &limits::Limits::default())
}

/// Reads an image (PNG or JPEG) as RGBA, turned upright by its EXIF
/// orientation (so pixels and points agree). Its size is read from the
/// header and checked against `limits` before anything is decoded.
pub fn load_image_within(path: &Path, limits: &limits::Limits) -> Result<RgbaImage> {
    use image::ImageDecoder;
    let file = input::open_media(path, "the face image", limits)?;
    let reader = image::ImageReader::new(file)
        .with_guessed_format()
        .map_err(|e| Error::io(path, "cannot read the face image", e))?;
    if !matches!(
        reader.format(),
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg)
    ) {
        return Err(Error::Unsupported {
            place: error::Place::new(path, ""),
            what: "not a PNG or JPEG image".into(),
            hint: "give the face as a .png or .jpg file".into(),
        });
    }
    let undecodable = |e: image::ImageError| match e {
        image::ImageError::Limits(_) => Error::limit(
            error::Place::new(path, ""),
            "the picture",
            format!("{} pixels", limits.image_pixels),
            "--max-image-pixels",
        ),
        e => Error::Image {
            file: path.to_path_buf(),
            action: "cannot decode the face image (is it cut short?)",
            source: e,
        },
    };
    let mut decoder = reader.into_decoder().map_err(undecodable)?;
    let (w, h) = decoder.dimensions();
    limits.check_image(path, w, h)?;
    let orientation = decoder
        .orientation()
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let mut caps = image::Limits::default();
    // The decoded picture (up to 8 bytes a pixel for 16-bit PNGs) and a
    // little for the decoder's own buffers.
    caps.max_alloc = Some(limits.image_pixels.saturating_mul(8).saturating_add(64 << 20));
    decoder.set_limits(caps).map_err(undecodable)?;
    let mut img = image::DynamicImage::from_decoder(decoder).map_err(undecodable)?;
    img.apply_orientation(orientation);
    Ok(img.into_rgba8())
}

/// Reads a face picture and its landmark file, checking that the points were
/// placed on a picture of this size (when the file says). A landmark file
/// named `auto` ([`crate::face::finder::AUTO`]) runs the landmark finder on
/// the picture instead.
pub fn load_face_files(
    image_file: &Path,
    landmarks_file: &Path,
    limits: &limits::Limits,
) -> Result<(RgbaImage, Landmarks)> {
    let image = load_image_within(image_file, limits)?;
    if crate::face::finder::is_auto(landmarks_file) {
        let landmarks = crate::face::finder::landmarks_of(&image, image_file)?;
        return Ok((image, landmarks));
    }
    let (landmarks, size) = crate::face::load_landmarks(landmarks_file, limits)?;
    if let Some((w, h)) = size
        && (w, h) != image.dimensions()
    {
        return Err(Error::bad(
            error::Place::new(landmarks_file, "key `image`"),
            format!(
                "the points were placed on a {w}×{h} image, but {} is {}×{}",
                image_file.display(),
                image.width(),
                image.height()
            ),
            "use the landmarks made for this image, or scale them",
        ));
    }
    Ok((image, landmarks))
}

impl Subject {
    /// Loads a face image and its landmark file and builds the mesh.
    pub fn load(image_file: &Path, landmarks_file: &Path) -> Result<Subject> {
        Self::load_within(image_file, landmarks_file, &limits::Limits::default())
    }

    /// [`Subject::load`] within `limits`.
    pub fn load_within(image_file: &Path, landmarks_file: &Path, limits: &limits::Limits) -> Result<Subject> {
        let (image, landmarks) = load_face_files(image_file, landmarks_file, limits)?;
        Self::new(image, landmarks, image_file, landmarks_file)
    }

    /// Builds a subject from an image in memory.
    /// The picture may be at most [`limits::MAX_IMAGE_SIDE`] a side (the
    /// warp's fixed-point sampler addresses no more).
    pub fn new(image: RgbaImage, landmarks: Landmarks, image_file: &Path, landmarks_file: &Path) -> Result<Subject> {
        let (w, h) = image.dimensions();
        if w.max(h) > limits::MAX_IMAGE_SIDE {
            return Err(Error::limit(
                error::Place::new(image_file, ""),
                format!("a {w}×{h} picture"),
                format!(
                    "{} pixels a side (the warp's fixed-point range)",
                    limits::MAX_IMAGE_SIDE
                ),
                "",
            ));
        }
        let face = Face::new(landmarks, image.width(), image.height(), landmarks_file)?;
        let mesh = Mesh::build(&face);
        let palette = mouth::Palette::of(&face, &mesh, &image);
        let teeth = palette.shows_teeth.then(|| mouth::Teeth::of(&face, &mesh));
        let rigid = rigid::Rigid::new(face.landmarks().rigid(), image.width(), image.height());
        let (image, rigid) = match rigid {
            Some(r) => (rigid::fill(&image, &r), Some((r, image))),
            None => (image, None),
        };
        let source = warp::Source::new(image, &mesh);
        let covers = eyes::cover_colours(&source, &mesh);
        let lashes = eyes::lash_colours(&source, &mesh, &covers);
        Ok(Subject {
            source,
            face,
            mesh,
            palette,
            teeth,
            lashes,
            covers,
            rigid,
            image_file: image_file.into(),
            landmarks_file: landmarks_file.into(),
        })
    }

    /// The input picture.
    pub fn image(&self) -> &RgbaImage {
        match &self.rigid {
            Some((_, picture)) => picture,
            None => &self.source.image,
        }
    }

    /// The pixels that must not bend, if any region was given.
    pub fn rigid(&self) -> Option<&rigid::Rigid> {
        self.rigid.as_ref().map(|(r, _)| r)
    }

    /// The picture as the warp samples it (for benchmarking the warp alone).
    pub fn source(&self) -> &warp::Source {
        &self.source
    }

    /// The validated neutral face.
    pub fn face(&self) -> &Face {
        &self.face
    }

    /// The mesh over it.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The mouth interior's colours, taken from the picture.
    pub fn palette(&self) -> &mouth::Palette {
        &self.palette
    }

    /// The teeth the picture shows, kept when the mouth opens.
    pub fn teeth(&self) -> Option<&mouth::Teeth> {
        self.teeth.as_ref()
    }

    /// The files it was loaded from (or the names it was given).
    pub fn files(&self) -> (&Path, &Path) {
        (&self.image_file, &self.landmarks_file)
    }

    /// Poses the face for `faps`, held back by the fold guard if needed.
    pub fn pose(&self, rig: &RigParams, faps: &FapVector) -> Pose {
        let mut points = rig::pose(&self.face, rig, faps);
        let limited = mesh::limit_folds(&self.mesh, self.face.landmarks.positions(), &mut points);
        let vertices = self.mesh.posed_vertices(&points);
        let creases = creases::depths(&self.face, rig.creases(), &points);
        Pose {
            points,
            vertices,
            limited,
            creases,
        }
    }

    /// Draws `pose` into `out` (same size as the input image).
    pub fn render_pose(&self, pose: &Pose, out: &mut RgbaImage) {
        let (w, h) = out.dimensions();
        self.render_pose_within(pose, out, Bounds::whole(w, h));
    }

    /// [`Self::render_pose`] for the pixels in `clip` only: each is drawn
    /// as the whole frame's drawing draws it, and every pixel outside is
    /// left as it was. With `out` holding the frame of a pose `before` and
    /// `clip` holding [`Self::changed`]`(before, pose)`, `out` becomes the
    /// frame of `pose`, drawn only where it differs.
    pub fn render_pose_within(&self, pose: &Pose, out: &mut RgbaImage, clip: Bounds) {
        warp::warp_within(
            warp::Kernel::best(),
            &self.source,
            &self.mesh,
            &pose.vertices,
            out,
            clip,
        );
        if clip.is_empty() {
            return;
        }
        eyes::paint(
            &self.source,
            &self.mesh,
            &self.lashes,
            &self.covers,
            &pose.vertices,
            out,
            clip,
        );
        mouth::paint(
            &self.face,
            &self.mesh,
            &self.source,
            &self.palette,
            self.teeth.as_ref(),
            &pose.points,
            &pose.vertices,
            out,
            clip,
        );
        creases::paint(&self.face, &pose.points, pose.creases, out, clip);
        if let Some((r, picture)) = &self.rigid {
            // A copy of the picture's own pixels: the same whatever was
            // under them, so copied whole.
            r.paint(picture, out);
        }
    }

    /// Every pixel whose colour may differ between the frames of poses
    /// `a` and `b` (outside it the two frames are the same): the moved
    /// triangles whose corners differ, as placed in either pose, and the
    /// eyes, the mouth's interior and the creases where what they are
    /// drawn from differs. Empty for equal poses.
    pub fn changed(&self, a: &Pose, b: &Pose) -> Bounds {
        let (w, h) = self.source.image.dimensions();
        let mut d = Bounds::EMPTY;
        for t in &self.mesh.triangles {
            let (ta, tb) = (t.map(|i| a.vertices[i as usize]), t.map(|i| b.vertices[i as usize]));
            if ta != tb {
                d = d
                    .union(Bounds::of_points(&ta, 1.0, w, h))
                    .union(Bounds::of_points(&tb, 1.0, w, h));
            }
        }
        if eyes::inputs(&self.mesh, &a.vertices) != eyes::inputs(&self.mesh, &b.vertices) {
            let reach = |p: &Pose| eyes::reach(&self.mesh, &self.covers, &p.vertices, w, h);
            d = d.union(reach(a)).union(reach(b));
        }
        let mouth = |p: &Pose| mouth::inputs(&self.mesh, &p.points, &p.vertices);
        if mouth(a) != mouth(b) {
            let reach = |p: &Pose| mouth::reach(&self.face, &self.mesh, &p.points, &p.vertices, w, h);
            d = d.union(reach(a)).union(reach(b));
        }
        d = d.union(creases::changed(
            &self.face,
            (&a.points, a.creases),
            (&b.points, b.creases),
            w,
            h,
        ));
        d.meet(Bounds::whole(w, h))
    }

    /// Renders `faps` as a new frame.
    pub fn render(&self, rig: &RigParams, faps: &FapVector) -> (RgbaImage, Limited) {
        let mut out = RgbaImage::new(self.image().width(), self.image().height());
        let limited = self.render_into(rig, faps, &mut out);
        (out, limited)
    }

    /// Renders `faps` into `out` (the input image's size), whatever it
    /// held: every pixel is written (the warp starts from a copy of the
    /// picture), so a frame buffer can be reused.
    pub fn render_into(&self, rig: &RigParams, faps: &FapVector, out: &mut RgbaImage) -> Limited {
        let pose = self.pose(rig, faps);
        self.render_pose(&pose, out);
        pose.limited
    }
}
