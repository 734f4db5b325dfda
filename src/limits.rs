//! Resource limits in one place: how big an input picture, how many frames and
//! how big an output mien accepts. The defaults are far beyond any sticker;
//! each can be raised with a command-line flag, and exceeding one is an error
//! that names the limit and the flag.

use std::path::Path;

use crate::error::{Error, Place, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Pixels in an input picture (`--max-image-pixels`).
    pub image_pixels: u64,
    /// Frames in a clip (`--max-frames`).
    pub frames: u64,
    /// Width and height of a rendered clip (`--max-size`).
    pub output_side: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            // 8192 × 8192: a 256 MB RGBA picture.
            image_pixels: 8192 * 8192,
            // 20 minutes at 25 fps.
            frames: 30_000,
            output_side: 4096,
        }
    }
}

fn over(file: &Path, at: &str, what: String, limit: String, flag: &str) -> Error {
    Error::Limit {
        place: Place::new(file, at),
        what,
        limit,
        hint: format!("raise it with {flag} if you mean it"),
    }
}

impl Limits {
    pub fn check_image(&self, file: &Path, width: u32, height: u32) -> Result<()> {
        let px = width as u64 * height as u64;
        if px > self.image_pixels {
            return Err(over(
                file,
                "",
                format!("a {width}×{height} picture"),
                format!("{} pixels", self.image_pixels),
                "--max-image-pixels",
            ));
        }
        Ok(())
    }
    pub fn check_frames(&self, file: &Path, frames: u64) -> Result<()> {
        if frames > self.frames {
            return Err(over(
                file,
                "key `duration`",
                format!("{frames} frames"),
                format!("{} frames", self.frames),
                "--max-frames",
            ));
        }
        Ok(())
    }
    pub fn check_side(&self, file: &Path, at: &str, side: u32) -> Result<()> {
        if side > self.output_side {
            return Err(over(
                file,
                at,
                format!("an output {side} pixels wide"),
                format!("{} pixels", self.output_side),
                "--max-size",
            ));
        }
        Ok(())
    }
}
