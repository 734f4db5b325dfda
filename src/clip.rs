//! What a clip is, before any stage makes it: its unit of time, how often it
//! plays, and what kind of file it becomes. Timelines decide these and
//! encoders obey them; both import them from here, so neither imports the
//! other.

use std::path::Path;

/// Time in seconds.
pub type Seconds = f64;

/// A frame rate: frames per second, finite and positive. Every conversion
/// between seconds and frames goes through it, so a frame count is never
/// taken for a time or the other way round.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Fps(f64);

impl Fps {
    /// `fps` if it is a frame rate (finite and positive).
    pub fn new(fps: f64) -> Option<Fps> {
        (fps.is_finite() && fps > 0.0).then_some(Fps(fps))
    }
    /// Frames per second.
    pub fn get(self) -> f64 {
        self.0
    }
    /// The time frame `i` shows.
    pub fn time_of(self, i: usize) -> Seconds {
        i as f64 / self.0
    }
    /// How many frames `duration` spans: round(duration × fps), as a float
    /// (checked against the limits before it becomes a count).
    pub fn frames_in(self, duration: Seconds) -> f64 {
        (duration * self.0).round()
    }
}

impl std::fmt::Display for Fps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&crate::error::num(self.0))
    }
}

/// How often the animation plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeat {
    Forever,
    /// Plays once, then this many more times.
    Times(u16),
    Once,
}

/// What the output is, by its name (docs/timeline.md, "Output formats").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Gif,
    Apng,
    /// Animated WebP, lossless or lossy.
    Webp,
    /// WebM VP9, with alpha as a second stream.
    Webm,
    /// A folder of `frame_0001.png` …
    PngSequence,
}

impl Format {
    /// The format `path` names; `written` is the name as the user wrote it
    /// (a trailing `/` means a folder).
    pub fn of(path: &Path, written: &str) -> Option<Format> {
        if written.ends_with('/') || written.ends_with(std::path::MAIN_SEPARATOR) {
            return Some(Format::PngSequence);
        }
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "gif" => Some(Format::Gif),
            "png" | "apng" => Some(Format::Apng),
            "webp" => Some(Format::Webp),
            "webm" => Some(Format::Webm),
            _ => None,
        }
    }
}

/// Highest frame rate a GIF can show (delays are whole 1/100 s; 2 cs = 50 fps).
pub const GIF_MAX_FPS: f64 = 50.0;
