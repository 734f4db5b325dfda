//! A timeline → an animated file: the face loaded (and framed to `size`),
//! every frame's FAP vector sampled, frames rendered in parallel a window at
//! a time (each drawn from the window before's last frame, only where the
//! poses differ) and handed in order to the encoder, with the box where
//! each differs from the one before. Memory is bounded by the window, not
//! by the clip's length.

use std::time::Instant;

use image::RgbaImage;
use image::imageops::{FilterType, resize};
use rayon::prelude::*;

use crate::clip::{Format, Repeat};
use crate::encode::write as output;
use crate::encode::{ClipInfo, FrameSink, apng::ApngSink, gif, gif::GifSink, png_seq::PngSequenceSink};
use crate::error::{Error, Result};
use crate::face::Face;
use crate::motion::fap::FapVector;
use crate::motion::profile::Profiles;
use crate::motion::sequence::Sequence;
use crate::motion::timeline::Timeline;
use crate::picture::Bounds;
use crate::picture::mesh::Limited;
use crate::{Pose, Subject, load_face_files};

/// Told how far the render has come; returning false stops it (the output
/// is then not written).
pub trait Progress: Sync {
    fn advance(&self, frames: u64) -> bool;
}

/// No progress reporting.
pub struct Silent;

impl Progress for Silent {
    fn advance(&self, _: u64) -> bool {
        true
    }
}

/// What a finished render did.
#[derive(Debug, Clone)]
pub struct Summary {
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    pub bytes: u64,
    /// Seconds spent loading the face (picture, points, mesh).
    pub load_seconds: f64,
    /// Seconds spent on the GIF's clip palette (its sample frames and the
    /// palette), before any frame is encoded (0 for others).
    pub palette_seconds: f64,
    /// Seconds spent rendering frames (warp + mouth) and encoding them:
    /// each stage's wall time, summed over windows. The two run side by
    /// side (a window is drawn while the one before it is encoded), so
    /// together they may take more than the whole.
    pub render_seconds: f64,
    pub encode_seconds: f64,
    pub total_seconds: f64,
    /// The smallest share of a pose the fold guard let through (1 = never
    /// needed).
    pub held_back: f32,
    /// How many frames the fold guard held back, and the frame it held back
    /// the most with what it held.
    pub frames_held: usize,
    pub held_at: Option<(usize, Limited)>,
    /// What the encoder had to say (e.g. older frames removed).
    pub note: Option<String>,
    /// What the user should know about the clip (e.g. a loop that jumps).
    pub warnings: Vec<String>,
}

/// How a looping clip's seam moves: the largest distance a feature point
/// moves from the last frame back to the first, and the largest it moves
/// between any two consecutive frames, in pixels.
pub fn seam(subject: &Subject, profiles: &Profiles, faps: &[FapVector]) -> (f32, f32) {
    let poses: Vec<Pose> = faps.par_iter().map(|v| subject.pose(&profiles.rig, v)).collect();
    let moved = |a: &Pose, b: &Pose| {
        a.points()
            .iter()
            .zip(b.points())
            .map(|(p, q)| p.distance(*q))
            .fold(0.0f32, f32::max)
    };
    let step = poses.windows(2).map(|w| moved(&w[0], &w[1])).fold(0.0f32, f32::max);
    match (poses.first(), poses.last()) {
        (Some(a), Some(b)) => (moved(b, a), step),
        _ => (0.0, step),
    }
}

/// A seam jumps when it moves a point more than this many pixels and more
/// than twice the clip's largest step between frames.
const SEAM_PIXELS: f32 = 1.0;

/// The warning for a looping clip whose end does not flow into its start.
pub fn seam_warning(tl: &Timeline, subject: &Subject, profiles: &Profiles, faps: &[FapVector]) -> Option<String> {
    if tl.repeat == Repeat::Once {
        return None;
    }
    jump_warning(
        tl,
        subject,
        profiles,
        faps,
        "end on the expression the clip starts with, or set `loop = false`",
    )
}

/// The warning for a clip that loops (whatever its timeline says, for a
/// sticker) and whose end does not flow into its start; `what_to_do`
/// ends it.
pub fn jump_warning(
    tl: &Timeline,
    subject: &Subject,
    profiles: &Profiles,
    faps: &[FapVector],
    what_to_do: &str,
) -> Option<String> {
    if faps.len() < 2 {
        return None;
    }
    let (seam, step) = seam(subject, profiles, faps);
    (seam > SEAM_PIXELS && seam > 2.0 * step).then(|| {
        format!(
            "{}: the loop jumps: from the last frame back to the first a point moves {seam:.1} px \
             (the largest step inside the clip is {step:.1} px); {what_to_do}",
            tl.file().display()
        )
    })
}

/// Bytes of frames in flight at once, at most (the window is smaller for
/// big frames; at least one frame).
pub const WINDOW_BYTES: usize = 128 << 20;

/// Frames per window: enough to keep every core busy, and two windows (one
/// drawn while the other is encoded) at most [`WINDOW_BYTES`] of frames.
/// The output does not depend on it.
fn window(width: u32, height: u32) -> usize {
    let frame = (width as usize * height as usize * 4).max(1);
    (rayon::current_num_threads() * 2)
        .max(4)
        .min(WINDOW_BYTES / 2 / frame)
        .max(1)
}

/// Loads the timeline's face; with `size`, a square around the face scaled
/// to `size` × `size` (the points scaled with it).
pub fn load_subject(tl: &Timeline) -> Result<Subject> {
    let (image, mut landmarks) = load_face_files(&tl.face, &tl.landmarks, &tl.limits)?;
    let points = crate::face::finder::points_name(&tl.face, &tl.landmarks);
    if tl.mirrored {
        landmarks.set_mirrored(true);
    }
    if let Some(file) = &tl.rigid {
        crate::face::add_rigid_file(&mut landmarks, file, image.dimensions(), &tl.limits)?;
    }
    let Some(size) = tl.size else {
        // The clip is the picture's size: within the output limit too.
        let side = image.width().max(image.height());
        if side > tl.limits.output_side {
            return Err(Error::Limit {
                place: crate::error::Place::new(&tl.face, ""),
                what: format!("a {}×{} clip (the picture's size)", image.width(), image.height()),
                limit: format!("{} pixels a side", tl.limits.output_side),
                hint: "scale it with `size = 512` in the timeline or --size 512, or raise --max-size".into(),
            });
        }
        return Subject::new(image, landmarks, &tl.face, &points);
    };
    let probe = Face::new(landmarks.clone(), image.width(), image.height(), &tl.landmarks)?;
    let (x, y, side) = probe.frame(crate::face::CLIP_MARGIN);
    let crop = image::imageops::crop_imm(&image, x, y, side, side).to_image();
    let scaled = resize(&crop, size, size, FilterType::CatmullRom);
    let k = size as f32 / side as f32;
    let origin = glam::Vec2::new(x as f32, y as f32);
    let moved = landmarks.map(|p| ((p - origin) * k).clamp(glam::Vec2::ZERO, glam::Vec2::splat(size as f32)));
    Subject::new(scaled, moved, &tl.face, &points)
}

/// Every frame's FAP vector, in order.
pub fn frame_faps(tl: &Timeline) -> Vec<FapVector> {
    let seq = Sequence::new(tl);
    (0..tl.frame_count()).map(|i| seq.at(tl.frame_time(i))).collect()
}

/// What draws a clip's frames: a frame whole, or only where it differs
/// from a frame already drawn ([`Subject`]'s poses; a stand-in in tests).
trait Painter: Sync {
    type Pose: Clone + Send + Sync;
    fn pose(&self, v: &FapVector) -> Self::Pose;
    fn limited(&self, pose: &Self::Pose) -> Limited;
    /// Every pixel where the frames of `a` and `b` may differ.
    fn changed(&self, a: &Self::Pose, b: &Self::Pose) -> Bounds;
    /// Draws `pose` into `out` in `clip`, every pixel of it (each as a
    /// whole frame's drawing draws it), leaving the pixels outside as they
    /// were.
    fn paint(&self, pose: &Self::Pose, out: &mut RgbaImage, clip: Bounds);
}

/// A subject posed by a rig.
struct Posing<'a> {
    subject: &'a Subject,
    rig: &'a crate::motion::rig::RigParams,
}

impl Painter for Posing<'_> {
    type Pose = Pose;
    fn pose(&self, v: &FapVector) -> Pose {
        self.subject.pose(self.rig, v)
    }
    fn limited(&self, pose: &Pose) -> Limited {
        pose.limited()
    }
    fn changed(&self, a: &Pose, b: &Pose) -> Bounds {
        self.subject.changed(a, b)
    }
    fn paint(&self, pose: &Pose, out: &mut RgbaImage, clip: Bounds) {
        self.subject.render_pose_within(pose, out, clip);
    }
}

/// The last frame drawn and its pose: the next window's frames are drawn
/// from it, each only where it differs.
struct Reference<P> {
    frame: RgbaImage,
    pose: P,
}

/// The frames of `chunk` (a window), drawn in parallel into `buffers`
/// (one per frame, with the pose whose frame it holds, if known). A frame
/// is the reference's (the last frame of the window before) redrawn only
/// where its pose differs from the reference's ([`Painter::changed`]):
/// while an expression holds and the mouth talks, only the mouth is drawn.
/// The reference is copied into the buffer only where the frame the
/// buffer holds differs from it (all of it, if unknown). The first window,
/// with no reference, is drawn whole. A frame whose vector is the one
/// before's (a held pose) is a copy of it, again only where the buffer
/// differs. Every frame is the same, pixel for pixel, as drawn whole.
/// `reference` becomes the window's last frame (copied where it changed).
fn draw_window<P: Painter>(
    chunk: &[FapVector],
    buffers: Vec<Spare<P::Pose>>,
    painter: &P,
    reference: &mut Option<Reference<P::Pose>>,
) -> Vec<Drawn<P::Pose>> {
    assert_eq!(chunk.len(), buffers.len(), "one buffer a frame");
    let repeat = |k: usize| k > 0 && chunk[k] == chunk[k - 1];
    let poses: Vec<P::Pose> = chunk.par_iter().map(|v| painter.pose(v)).collect();
    let from = reference.as_ref();
    // Where a buffer holding the frame of pose `holds` (None: unknown) may
    // differ from the frame of pose `of`.
    let stale = |holds: &Option<P::Pose>, of: &P::Pose, f: &RgbaImage| {
        holds
            .as_ref()
            .map_or(Bounds::whole(f.width(), f.height()), |q| painter.changed(q, of))
    };
    // A repeat keeps its buffer (and what it holds) until the frame before
    // it is drawn, then is copied from it.
    let mut frames: Vec<Spare<P::Pose>> = buffers
        .into_par_iter()
        .enumerate()
        .map(|(k, (mut f, holds))| {
            if repeat(k) {
                return (f, holds);
            }
            let whole = Bounds::whole(f.width(), f.height());
            match from.filter(|r| r.frame.dimensions() == f.dimensions()) {
                Some(r) => {
                    let clip = painter.changed(&r.pose, &poses[k]);
                    // Outside `clip` the frame is the reference's, which a
                    // buffer holding an earlier frame already is outside
                    // where the two differ: only that is copied.
                    let stale = stale(&holds, &r.pose, &f);
                    copy_outside_within(&r.frame, &mut f, stale, clip);
                    painter.paint(&poses[k], &mut f, clip);
                }
                None => painter.paint(&poses[k], &mut f, whole),
            }
            (f, None)
        })
        .collect();
    for k in (1..frames.len()).filter(|&k| repeat(k)) {
        let (done, rest) = frames.split_at_mut(k);
        let (to, holds) = &mut rest[0];
        let stale = stale(holds, &poses[k - 1], to);
        copy_outside_within(&done[k - 1].0, to, stale, Bounds::EMPTY);
    }
    // Where each frame differs from the one before it, for the encoder.
    let (w, h) = frames.first().map_or((0, 0), |f| f.0.dimensions());
    let from = from.filter(|r| r.frame.dimensions() == (w, h));
    let before = |k: usize| {
        if k == 0 {
            from.map(|r| &r.pose)
        } else {
            poses.get(k - 1)
        }
    };
    let since: Vec<Bounds> = (0..frames.len())
        .into_par_iter()
        .map(|k| before(k).map_or(Bounds::whole(w, h), |b| painter.changed(b, &poses[k])))
        .collect();
    if let (Some((last, _)), Some(pose)) = (frames.last(), poses.last()) {
        match reference {
            Some(r) if r.frame.dimensions() == last.dimensions() => {
                // Only where the old reference differs from the new.
                let stale = painter.changed(&r.pose, pose);
                copy_outside_within(last, &mut r.frame, stale, Bounds::EMPTY);
                r.pose = pose.clone();
            }
            _ => {
                *reference = Some(Reference {
                    frame: last.clone(),
                    pose: pose.clone(),
                })
            }
        }
    }
    frames
        .into_iter()
        .zip(poses)
        .zip(since)
        .map(|(((f, _), pose), since)| Drawn {
            frame: f,
            limited: painter.limited(&pose),
            since,
            pose,
        })
        .collect()
}

/// Copies `from` into `to` (the same size) outside `clip`, which is drawn
/// anew.
pub(crate) fn copy_outside(from: &RgbaImage, to: &mut RgbaImage, clip: Bounds) {
    copy_outside_within(from, to, Bounds::whole(from.width(), from.height()), clip);
}

/// [`copy_outside`] but only inside `within` (where `to` may differ from
/// `from`).
fn copy_outside_within(from: &RgbaImage, to: &mut RgbaImage, within: Bounds, clip: Bounds) {
    let within = within.meet(Bounds::whole(from.width(), from.height()));
    if within.is_empty() {
        return;
    }
    let stride = from.width() as usize * 4;
    let (w0, w1) = (within.x0 as usize * 4, within.x1 as usize * 4);
    let (c0, c1) = (clip.x0 as usize * 4, clip.x1 as usize * 4);
    let rows = within.y0 as usize..within.y1 as usize;
    let bytes = rows.start * stride..rows.end * stride;
    let to: &mut [u8] = to;
    let (a, b) = (&from.as_raw()[bytes.clone()], &mut to[bytes]);
    for (y, (a, b)) in rows.zip(a.chunks_exact(stride).zip(b.chunks_exact_mut(stride))) {
        if clip.is_empty() || !(clip.y0..clip.y1).contains(&(y as u32)) {
            b[w0..w1].copy_from_slice(&a[w0..w1]);
        } else {
            // Left of the clip, and right of it.
            let (l0, l1) = (w0, w1.min(c0));
            if l0 < l1 {
                b[l0..l1].copy_from_slice(&a[l0..l1]);
            }
            let (r0, r1) = (w0.max(c1), w1);
            if r0 < r1 {
                b[r0..r1].copy_from_slice(&a[r0..r1]);
            }
        }
    }
}

/// A frame buffer to draw into, and the pose whose frame it holds, pixel
/// for pixel (None: unknown).
type Spare<Pose> = (RgbaImage, Option<Pose>);

/// A frame drawn, what the fold guard did to its pose, and the box where
/// it differs from the frame before it.
struct Drawn<Pose> {
    frame: RgbaImage,
    limited: Limited,
    since: Bounds,
    /// The pose drawn.
    pose: Pose,
}

/// Frame buffers handed back by the encoder ([`FrameSink::spent`]), drawn
/// into again: a render allocates about a window's frames once instead of
/// every window's anew (each allocation zeroed, then overwritten; and
/// frames drawn on one thread and freed on another left the allocator's
/// per-thread arenas holding several frames more).
///
/// A buffer handed back remembers the pose whose frame it holds (the
/// encoder hands frames back as they were pushed), so that drawing into it
/// copies only where that frame differs from the one it is drawn from.
struct Buffers<Pose> {
    spare: Vec<Spare<Pose>>,
    width: u32,
    height: u32,
    /// The frames pushed to the encoder and not yet handed back: where
    /// each one's pixels are, and its pose.
    pushed: std::collections::VecDeque<(usize, Pose)>,
}

impl<Pose> Buffers<Pose> {
    fn new(width: u32, height: u32) -> Self {
        Buffers {
            spare: Vec::new(),
            width,
            height,
            pushed: Default::default(),
        }
    }

    fn take(&mut self, n: usize) -> Vec<Spare<Pose>> {
        (0..n)
            .map(|_| {
                self.spare
                    .pop()
                    .unwrap_or_else(|| (RgbaImage::new(self.width, self.height), None))
            })
            .collect()
    }

    /// Keeps the frames of this size, at most `keep` of them.
    fn give(&mut self, frames: Vec<Spare<Pose>>, keep: usize) {
        let fits = frames
            .into_iter()
            .filter(|f| f.0.dimensions() == (self.width, self.height));
        self.spare.extend(fits);
        self.spare.truncate(keep);
    }

    /// Notes a frame of `pose` going to the encoder; at most `keep` are
    /// remembered (the oldest are forgotten: their buffers then count as
    /// unknown).
    fn pushing(&mut self, frame: &RgbaImage, pose: Pose, keep: usize) {
        self.pushed.push_back((frame.as_raw().as_ptr() as usize, pose));
        while self.pushed.len() > keep {
            self.pushed.pop_front();
        }
    }

    /// Frames the encoder handed back ([`FrameSink::spent`]), with the
    /// poses they were pushed with, kept as [`Self::give`] keeps them.
    fn give_back(&mut self, frames: Vec<RgbaImage>, keep: usize) {
        let spares = frames
            .into_iter()
            .map(|f| {
                let at = f.as_raw().as_ptr() as usize;
                let pose = self
                    .pushed
                    .iter()
                    .position(|(p, _)| *p == at)
                    .and_then(|k| self.pushed.remove(k))
                    .map(|(_, pose)| pose);
                (f, pose)
            })
            .collect();
        self.give(spares, keep);
    }
}

/// Renders `tl` to its output.
pub fn render(tl: &Timeline, profiles: &Profiles, progress: &dyn Progress) -> Result<Summary> {
    let start = Instant::now();
    let subject = load_subject(tl)?;
    let load_s = start.elapsed().as_secs_f64();
    if tl.format != Format::PngSequence {
        // Early, before any work (checked again before the output moves
        // into place; a folder's frames are checked by its sink).
        output::refuse_input(&tl.output)?;
    }
    let faps = frame_faps(tl);
    let warnings: Vec<String> = seam_warning(tl, &subject, profiles, &faps).into_iter().collect();
    let (w, h) = subject.image().dimensions();
    let clip = ClipInfo {
        width: w,
        height: h,
        frames: faps.len(),
        fps: tl.fps,
        repeat: tl.repeat,
        quality: tl.quality,
    };
    let draw = |v: &FapVector, out: &mut RgbaImage| -> Limited { subject.render_into(&profiles.rig, v, out) };
    let painter = Posing {
        subject: &subject,
        rig: &profiles.rig,
    };
    let mut reference = None;
    let window = window(w, h);
    let chunks: Vec<&[FapVector]> = faps.chunks(window).collect();
    let mut buffers = Buffers::new(w, h);
    let (mut render_s, mut encode_s, mut palette_s) = (0.0, 0.0, 0.0);
    let mut sink: Box<dyn FrameSink> = match tl.format {
        Format::Gif => {
            // The GIF encoder chooses which frames its palette is built
            // from. Each sample frame becomes its colours as soon as it is
            // drawn (a few frames at a time), so the frames are never all
            // held beside the colours; and the first window is rendered
            // after the palette, not beside it (its frames took a window's
            // memory at the render's peak to save the few milliseconds
            // they take to draw).
            let t = Instant::now();
            let picks = gif::palette_frames(faps.len());
            let mut colours = Vec::with_capacity(picks.len() * w as usize * h as usize);
            for batch in picks.chunks(rayon::current_num_threads().max(1)) {
                let mut frames = buffers.take(batch.len());
                frames.par_iter_mut().zip(batch).for_each(|((f, holds), &i)| {
                    draw(&faps[i], f);
                    *holds = None;
                });
                frames.iter().for_each(|f| colours.extend(gif::opaque_colours(&f.0)));
                buffers.give(frames, window);
            }
            // The palette is the render's peak of memory: its sample frames'
            // buffers are not kept through it.
            buffers.spare.clear();
            let sink = GifSink::for_colours(&tl.output, &clip, &colours, subject.image())?;
            palette_s = t.elapsed().as_secs_f64();
            Box::new(sink)
        }
        Format::Apng => Box::new(ApngSink::create(&tl.output, &clip)?),
        Format::Webp => Box::new(crate::encode::webp::sink(&tl.output, &clip)?),
        Format::Webm => Box::new(crate::encode::webm::sink(&tl.output, &clip)?),
        Format::PngSequence => Box::new(PngSequenceSink::create(&tl.output)?),
    };
    let mut held = 1.0f32;
    let (mut frames_held, mut held_at, mut done) = (0, None::<(usize, Limited)>, 0);
    // One window is drawn while the one before it is encoded (the two
    // share the threads): the encoder's serial parts and the tail of each
    // stage no longer leave a core idle.
    let mut chunks = chunks.into_iter();
    let mut drawn: Option<(Vec<RgbaImage>, Vec<Option<crate::encode::part::Rect>>)> = None;
    loop {
        crate::cancel::check()?;
        let chunk = chunks.next();
        let encode = drawn.take();
        if chunk.is_none() && encode.is_none() {
            break;
        }
        let spares = chunk.map(|c| buffers.take(c.len()));
        let mut frames = None;
        let mut drawing = 0.0;
        let off_pool = sink.waits_on_a_thread();
        let pushed = {
            let (frames, drawing, reference, painter, sink) =
                (&mut frames, &mut drawing, &mut reference, &painter, &mut sink);
            let draw = move || {
                let t = Instant::now();
                *frames = chunk.zip(spares).map(|(c, b)| draw_window(c, b, painter, reference));
                *drawing = t.elapsed().as_secs_f64();
            };
            let push = move || {
                encode.map(|(f, changed)| {
                    let (t, n) = (Instant::now(), f.len());
                    (sink.push_changed(f, changed), n, t.elapsed().as_secs_f64())
                })
            };
            if off_pool {
                // On this thread, not on one of rayon's: a sink with a
                // thread of its own (WebP, WebM) may block on its channel,
                // which must never hold up a rayon worker that thread
                // waits for.
                rayon::in_place_scope(|scope| {
                    scope.spawn(move |_| draw());
                    push()
                })
            } else {
                // Both on rayon's workers, so that the encoder's parallel
                // work and the drawing share their queues. Pushed from this
                // thread, the encoder's work waited in rayon's queue for
                // jobs from outside the pool, which a worker takes only
                // when it has nothing else: until the window was drawn.
                rayon::join(draw, push).1
            }
        };
        render_s += drawing;
        if let Some((pushed, n, encoding)) = pushed {
            pushed?;
            encode_s += encoding;
            buffers.give_back(sink.spent(), 2 * window);
            if !progress.advance(n as u64) {
                crate::cancel::check()?;
                return Err(Error::Cancelled { signal: 0 });
            }
        }
        if let Some(frames) = frames {
            for (k, f) in frames.iter().enumerate() {
                if f.limited.scale < 1.0 {
                    frames_held += 1;
                    if f.limited.scale < held {
                        held = f.limited.scale;
                        held_at = Some((done + k, f.limited));
                    }
                }
            }
            done += frames.len();
            drawn = Some(
                frames
                    .into_iter()
                    .map(|f| {
                        buffers.pushing(&f.frame, f.pose, 4 * window);
                        (f.frame, f.since.rect())
                    })
                    .unzip(),
            );
        }
    }
    let t = Instant::now();
    let finished = sink.finish()?;
    encode_s += t.elapsed().as_secs_f64();
    Ok(Summary {
        frames: faps.len(),
        width: w,
        height: h,
        bytes: finished.bytes,
        note: finished.note,
        warnings,
        load_seconds: load_s,
        palette_seconds: palette_s,
        render_seconds: render_s,
        encode_seconds: encode_s,
        total_seconds: start.elapsed().as_secs_f64(),
        held_back: held,
        frames_held,
        held_at,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A stand-in: the frame of pose p has its first p columns lit (by
    /// p), the rest dark; it counts the pixels it paints.
    struct Columns {
        painted: AtomicUsize,
        whole: AtomicUsize,
    }

    impl Painter for Columns {
        type Pose = u32;
        fn pose(&self, v: &FapVector) -> u32 {
            v.0[3] as u32
        }
        fn limited(&self, p: &u32) -> Limited {
            Limited {
                scale: 1.0 - *p as f32 / 10.0,
                points: u128::from(*p),
            }
        }
        fn changed(&self, a: &u32, b: &u32) -> Bounds {
            if a == b {
                return Bounds::EMPTY;
            }
            Bounds {
                x0: 0,
                y0: 0,
                x1: *a.max(b),
                y1: 2,
            }
        }
        fn paint(&self, p: &u32, out: &mut RgbaImage, clip: Bounds) {
            if clip == Bounds::whole(out.width(), out.height()) {
                self.whole.fetch_add(1, Ordering::Relaxed);
            }
            for (x, y, px) in out.enumerate_pixels_mut() {
                if clip.contains(x, y) {
                    self.painted.fetch_add(1, Ordering::Relaxed);
                    *px = if x < *p {
                        image::Rgba([40 * *p as u8, 1, 2, 255])
                    } else {
                        image::Rgba([0, 0, 0, 255])
                    };
                }
            }
        }
    }

    #[test]
    fn buffers_handed_back_are_drawn_into_knowing_what_they_hold_and_give_the_frames_drawn_whole() {
        let v = |x: u32| {
            let mut f = FapVector([0.0; crate::motion::fap::N_FAPS]);
            f.0[3] = x as f32;
            f
        };
        // Rises, holds, falls back, repeats: buffers holding wider or
        // narrower frames than the reference, or the same. (Any of the
        // three partial copies, made too small, fails this.)
        let poses = [5, 5, 6, 6, 6, 2, 0, 0, 4, 3, 3, 6, 1, 1, 1, 0, 0, 0, 2, 2, 5, 0, 1, 0];
        let faps: Vec<FapVector> = poses.map(v).to_vec();
        let painter = Columns {
            painted: AtomicUsize::new(0),
            whole: AtomicUsize::new(0),
        };
        let mut buffers: Buffers<u32> = Buffers::new(7, 2);
        let mut reference = None;
        let mut held = 0;
        let mut at = 0;
        // Windows of 3; the encoder hands back the window before last, in
        // reverse order, and one frame it has never seen (unknown).
        let mut encoder: std::collections::VecDeque<Vec<RgbaImage>> = Default::default();
        for chunk in faps.chunks(3) {
            let spares = buffers.take(chunk.len());
            held += spares.iter().filter(|s| s.1.is_some()).count();
            for (f, p) in draw_window(chunk, spares, &painter, &mut reference)
                .into_iter()
                .zip(&poses[at..])
            {
                let mut want = RgbaImage::new(7, 2);
                painter.paint(p, &mut want, Bounds::whole(7, 2));
                assert_eq!(f.frame, want, "frame {at}, pose {p}");
                assert_eq!(f.pose, *p);
                buffers.pushing(&f.frame, f.pose, 12);
                encoder.push_back(vec![f.frame]);
                at += 1;
            }
            while encoder.len() > 4 {
                let mut back: Vec<RgbaImage> = encoder.drain(..2).flatten().rev().collect();
                back.push(RgbaImage::from_pixel(7, 2, image::Rgba([9, 9, 9, 9])));
                buffers.give_back(back, 6);
            }
        }
        assert_eq!(at, poses.len());
        assert!(held >= 6, "only {held} buffers came back known");
    }

    #[test]
    fn frames_drawn_from_the_window_before_only_where_they_change_are_the_frames_drawn_whole() {
        let v = |x: u32| {
            let mut f = FapVector([0.0; crate::motion::fap::N_FAPS]);
            f.0[3] = x as f32;
            f
        };
        // Holds inside windows and across them.
        let poses = [0, 0, 1, 2, 2, 2, 2, 3, 3, 0, 1];
        let faps: Vec<FapVector> = poses.map(v).to_vec();
        let painter = Columns {
            painted: AtomicUsize::new(0),
            whole: AtomicUsize::new(0),
        };
        let mut reference = None;
        let mut frames = Vec::new();
        for chunk in faps.chunks(3) {
            // Buffers holding something else: every pixel is written.
            let buffers = vec![(RgbaImage::from_pixel(6, 2, image::Rgba([9, 9, 9, 9])), None); chunk.len()];
            frames.extend(draw_window(chunk, buffers, &painter, &mut reference));
        }
        assert_eq!(frames.len(), faps.len());
        // Each frame's box holds every pixel where it differs from the
        // frame before: the whole first frame, nothing for a repeat.
        assert_eq!(frames[0].since, Bounds::whole(6, 2));
        for k in 1..frames.len() {
            let (a, b) = (&frames[k - 1].frame, &frames[k].frame);
            let outside = b
                .enumerate_pixels()
                .all(|(x, y, p)| frames[k].since.contains(x, y) || p == a.get_pixel(x, y));
            assert!(outside, "frame {k} differs outside {:?}", frames[k].since);
            assert_eq!(frames[k].since.is_empty(), poses[k] == poses[k - 1], "frame {k}");
        }
        for (f, &p) in frames.iter().zip(&poses) {
            let mut want = RgbaImage::new(6, 2);
            painter.paint(&p, &mut want, Bounds::whole(6, 2));
            assert_eq!(f.frame, want, "pose {p}");
            assert_eq!(f.limited, painter.limited(&p));
        }
        // Windows 0 0 1 | 2 2 2 | 2 3 3 | 0 1 (and the 11 checks above,
        // 12 pixels each): the first window drawn whole, its repeat copied;
        // then each frame that is no repeat drawn from the window before's
        // last frame, only in the columns up to the larger pose.
        let checks = poses.len();
        assert_eq!(painter.whole.load(Ordering::Relaxed), 2 + checks);
        // Poses 2 (from 1), 2 (from 2: nothing), 3 (from 2), 0 and 1 (from 3).
        let from_reference = [2, 0, 3, 3, 3];
        let drawn: usize = from_reference.iter().map(|c| c * 2).sum::<usize>() + 2 * 12;
        assert_eq!(painter.painted.load(Ordering::Relaxed), drawn + checks * 12);
    }
}
