//! Encoders behind one [`FrameSink`] trait: animated GIF, APNG and a folder of
//! PNG frames, chosen by the output's name (SPEC §7). Each writes to a
//! temporary name beside the target (`output::temp_for`) and renames into
//! place only when the whole clip is written, so a failed run leaves what
//! was there.

pub mod apng;
pub mod gif;
pub mod png_seq;

use image::RgbaImage;

use crate::error::Result;
use crate::timeline::Repeat;

/// Receives the frames of a clip in order, a window at a time.
pub trait FrameSink: Send {
    /// Takes the next frames (in order; never empty).
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()>;
    /// Writes out the rest and moves the file into place; returns its size
    /// in bytes.
    fn finish(self: Box<Self>) -> Result<u64>;
}

/// What every encoder needs to know about the clip.
#[derive(Debug, Clone)]
pub struct ClipInfo {
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub fps: f64,
    pub repeat: Repeat,
}

/// GIF delays in 1/100 s, rounded so the running total stays exact: frame
/// i ends at round((i + 1) × 100 / fps) cs (SPEC §7; 25 fps → 4 each, 24 fps
/// → 4, 4, 5, 4, 4, 4, … six frames in 25 cs).
pub fn gif_delays(frames: usize, fps: f64) -> Vec<u16> {
    let end = |i: usize| (i as f64 * 100.0 / fps).round() as i64;
    (0..frames)
        .map(|i| (end(i + 1) - end(i)).clamp(1, u16::MAX as i64) as u16)
        .collect()
}
