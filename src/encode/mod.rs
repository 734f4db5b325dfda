//! Encoders behind one [`FrameSink`] trait: animated GIF, APNG and a folder of
//! PNG frames, chosen by the output's name (SPEC §7). Each writes to a
//! temporary name beside the target and renames into place only when the
//! whole clip is written, so a failed run leaves what was there.

pub mod apng;
pub mod gif;
pub mod png_seq;

use std::path::{Path, PathBuf};

use image::RgbaImage;

use crate::error::{Error, Result};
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

/// A temporary path beside `target`, hidden, named for this process.
pub fn temp_beside(target: &Path) -> PathBuf {
    let dir = target
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    dir.join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Creates the folder that will hold `target`.
pub fn make_parent(target: &Path) -> Result<()> {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, "cannot create the output folder", e))
        }
        _ => Ok(()),
    }
}
