//! Resource limits in one place: how big an input file and picture, how many
//! frames and events, and how big an output mien accepts. The defaults are
//! far beyond any sticker and keep the peak memory of the worst input they
//! allow under 1 GiB (measured in TESTING.md); each can be raised with a
//! command-line flag, up to the hard bounds the code can represent, and
//! exceeding one is an error that names the limit and the flag.

use std::path::Path;

use crate::error::{Error, Place, Result};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Pixels in an input picture (`--max-image-pixels`).
    pub image_pixels: u64,
    /// Width and height of an input picture (`--max-image-side`), at most
    /// [`MAX_IMAGE_SIDE`].
    pub image_side: u32,
    /// Frames in a clip (`--max-frames`).
    pub frames: u64,
    /// Width and height of a rendered clip (`--max-size`).
    pub output_side: u32,
    /// Bytes in a text input: timeline, landmarks, lip-sync cues, profile
    /// files (`--max-input-bytes`).
    pub text_bytes: u64,
    /// Bytes in a picture or a recording (`--max-media-bytes`).
    pub media_bytes: u64,
    /// Expression keys, visemes and lip-sync cues in one timeline
    /// (`--max-events`).
    pub events: u64,
}

/// The widest or tallest picture the warp can address: its sampler keeps
/// coordinates in 16.16 fixed point in an `i32`.
pub const MAX_IMAGE_SIDE: u32 = 32_767;
/// The widest tile of a contact sheet (six tiles a row).
pub const MAX_TILE: u32 = 1024;

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

impl Limits {
    /// The defaults (also [`Limits::default`]).
    pub const DEFAULT: Limits = Limits {
        // 48 megapixels (an 8000 × 6000 phone photo): with its RGBA copy,
        // the warp's table and a frame, under 1 GiB.
        image_pixels: 48_000_000,
        image_side: 16_384,
        // 20 minutes at 25 fps.
        frames: 30_000,
        // A clip up to 2048 × 2048 (stickers are 512).
        output_side: 2048,
        // Real timelines and cue files are kilobytes.
        text_bytes: 8 << 20,
        media_bytes: 256 << 20,
        events: 100_000,
    };
}

fn over(file: &Path, at: &str, what: String, limit: String, flag: &str) -> Error {
    Error::limit(Place::new(file, at), what, limit, flag)
}

impl Limits {
    /// A picture's size, read from its header before it is decoded.
    pub fn check_image(&self, file: &Path, width: u32, height: u32) -> Result<()> {
        let side = self.image_side.min(MAX_IMAGE_SIDE);
        if width > side || height > side {
            let flag = if side == MAX_IMAGE_SIDE { "" } else { "--max-image-side" };
            return Err(over(
                file,
                "",
                format!("a {width}×{height} picture"),
                format!("{side} pixels a side"),
                flag,
            ));
        }
        let px = u64::from(width) * u64::from(height);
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
    /// A time written at `at` that the clip must reach, at `fps` frames a
    /// second: refused, naming `at`, when the clip would pass the frame limit.
    pub fn check_time(&self, file: &Path, at: &str, seconds: f64, fps: f64) -> Result<()> {
        let frames = (seconds * fps).round();
        if frames.is_nan() || frames > self.frames as f64 {
            let num = crate::error::num;
            return Err(over(
                file,
                at,
                format!("{} s at {} fps ({} frames)", num(seconds), num(fps), num(frames)),
                format!("{} frames", self.frames),
                "--max-frames",
            ));
        }
        Ok(())
    }
    pub fn check_side(&self, file: &Path, at: &str, side: u32) -> Result<()> {
        let max = self.output_side.min(MAX_IMAGE_SIDE);
        if side > max {
            return Err(over(
                file,
                at,
                format!("an output {side} pixels wide"),
                format!("{max} pixels"),
                if max == MAX_IMAGE_SIDE { "" } else { "--max-size" },
            ));
        }
        Ok(())
    }
    /// The number of events (keys, visemes, cues) read so far in `file`.
    pub fn check_events(&self, file: &Path, at: &str, events: usize) -> Result<()> {
        if events as u64 > self.events {
            return Err(over(
                file,
                at,
                format!("{events} keys, visemes and cues"),
                format!("{}", self.events),
                "--max-events",
            ));
        }
        Ok(())
    }
}
