//! Encoders behind one [`FrameSink`] trait: animated GIF, APNG, animated
//! WebP, WebM VP9 and a folder of PNG frames, chosen by the output's name (docs/timeline.md). Each writes to a
//! temporary beside the target ([`crate::encode::write::Output`]) and moves it into
//! place only when the whole clip is written, so a failed or stopped run
//! leaves what was there.

pub mod apng;
pub mod gif;
pub mod lzw;
pub mod part;
pub mod png_seq;
pub mod threaded;
pub mod webm;
pub mod webp;
pub mod write;

use image::RgbaImage;

use crate::clip::{Fps, Repeat};
use crate::error::Result;

/// Receives the frames of a clip in order, a window at a time.
pub trait FrameSink: Send {
    /// Takes the next frames (in order; never empty).
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()>;
    /// [`Self::push`], told for each frame a box holding every pixel where
    /// it differs from the frame before it (None: it is the same; for the
    /// clip's first frame, anything), as the renderer knows from the poses:
    /// a sink may look for changes only there.
    fn push_changed(&mut self, frames: Vec<RgbaImage>, changed: Vec<Option<part::Rect>>) -> Result<()> {
        let _ = changed;
        self.push(frames)
    }
    /// Writes out the rest and moves the output into place.
    fn finish(self: Box<Self>) -> Result<Finished>;
    /// Frames pushed earlier that the sink no longer needs, handed back so
    /// that the render draws the next frames into them instead of
    /// allocating (none, for sinks that keep or send away what they take).
    /// They must be the frames pushed, pixel for pixel: the render copies
    /// into them only where they differ from the frame they become.
    fn spent(&mut self) -> Vec<RgbaImage> {
        Vec::new()
    }
    /// Whether a push may wait on a thread of the sink's own (through a
    /// bounded channel): such a sink is pushed to from outside rayon's
    /// pool, since a worker it held up might be one that thread waits for.
    /// A sink that only computes (in parallel with rayon, if at all) is
    /// pushed to from a worker, beside the next window's drawing.
    fn waits_on_a_thread(&self) -> bool {
        false
    }
}

/// Every frame's box its whole (nothing known of where frames changed):
/// what a sink that looks only where [`FrameSink::push_changed`] says
/// takes from a plain push.
pub(crate) fn whole_boxes(frames: &[RgbaImage]) -> Vec<Option<part::Rect>> {
    frames.iter().map(|f| Some((0, 0, f.width(), f.height()))).collect()
}

/// The frames a sink was done with in its last push, kept for
/// [`FrameSink::spent`]. Each push replaces them, so a caller that never
/// asks for them holds at most one push's, not the clip's.
#[derive(Default)]
pub(crate) struct Spent(Vec<RgbaImage>);

impl Spent {
    /// The frames done with in this push (earlier ones not asked for are
    /// dropped).
    pub(crate) fn set(&mut self, frames: impl IntoIterator<Item = RgbaImage>) {
        self.0.clear();
        self.0.extend(frames);
    }

    pub(crate) fn take(&mut self) -> Vec<RgbaImage> {
        std::mem::take(&mut self.0)
    }
}

/// What an encoder wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Finished {
    /// Bytes written.
    pub bytes: u64,
    /// Something the summary line should say (e.g. older frames removed).
    pub note: Option<String>,
}

impl From<u64> for Finished {
    fn from(bytes: u64) -> Self {
        Finished { bytes, note: None }
    }
}

/// What every encoder needs to know about the clip.
#[derive(Debug, Clone)]
pub struct ClipInfo {
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub fps: Fps,
    pub repeat: Repeat,
    /// Lossy quality 0–100 for the formats that have one (WebP, WebM);
    /// None is lossless (WebP) or the default (WebM).
    pub quality: Option<f32>,
}

/// GIF delays in 1/100 s, rounded so the running total stays exact: frame
/// i ends at round((i + 1) × 100 / fps) cs (docs/timeline.md; 25 fps → 4 each, 24 fps
/// → 4, 4, 5, 4, 4, 4, … six frames in 25 cs).
pub fn gif_delays(frames: usize, fps: Fps) -> Vec<u16> {
    // i × 100 / fps, in this order (the delays are part of the output bytes).
    let end = |i: usize| (i as f64 * 100.0 / fps.get()).round() as i64;
    (0..frames)
        .map(|i| (end(i + 1) - end(i)).clamp(1, u16::MAX as i64) as u16)
        .collect()
}
