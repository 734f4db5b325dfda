//! Animated WebP (libwebp's animation encoder, called in `libwebp.rs`):
//! lossless by default or lossy at a quality, with alpha, the loop count,
//! and each frame's display time in whole milliseconds so that the running
//! total stays exact (frame i starts at round(i × 1000 / fps) ms). A frame
//! equal to the one before is not stored again: the earlier one is shown
//! for both (docs/timeline.md).

use image::RgbaImage;
#[allow(unsafe_code)]
mod libwebp;

use self::libwebp::{AnimEncoder, Coding};
use super::ClipInfo;
use super::threaded::{Encoded, ThreadedSink};
use crate::clip::{Fps, Repeat};
use crate::error::{Error, Place, Result};

fn webp_err(file: &std::path::Path, e: String) -> Error {
    Error::Encode {
        file: file.to_path_buf(),
        what: "cannot encode the WebP",
        source: e.into(),
    }
}

/// When frame `i` starts, in ms (the running total of whole-ms durations).
pub fn start_ms(i: usize, fps: Fps) -> i64 {
    (i as f64 * 1000.0 / fps.get()).round() as i64
}

/// Encodes the frames that arrive, storing a frame only when it differs
/// from the one before.
fn encode<F: std::borrow::Borrow<RgbaImage>>(
    target: &std::path::Path,
    size: (u32, u32),
    options: Options,
    fps: Fps,
    frames: impl IntoIterator<Item = F>,
) -> Result<Encoded> {
    let mut enc = AnimEncoder::new(size, options.loop_count, options.coding).map_err(|e| webp_err(target, e))?;
    let (mut pushed, mut stored, mut last) = (0, 0, None::<F>);
    for f in frames {
        if last.as_ref().map(|l| l.borrow()) != Some(f.borrow()) {
            // In range: check_clip() checked the clip's end against i32.
            let at = start_ms(pushed, fps) as i32;
            enc.add(f.borrow().as_raw(), at).map_err(|e| webp_err(target, e))?;
            stored += 1;
            last = Some(f);
        }
        pushed += 1;
    }
    let data = enc
        .finish(start_ms(pushed, fps) as i32)
        .map_err(|e| webp_err(target, e))?;
    Ok(Encoded { data, pushed, stored })
}

/// How the encoder is set up for a clip.
struct Options {
    loop_count: i32,
    coding: Coding,
}

/// Lossless as `cwebp -lossless` (method 4, effort 75).
const LOSSLESS: Coding = Coding::Lossless {
    method: 4,
    effort: 75.0,
};

/// Checks the clip against WebP's limits and makes the encoder's options.
fn options_for(target: &std::path::Path, clip: &ClipInfo, lossless: Coding) -> Result<Options> {
    // WebP's limits: 16383 px a side; timestamps in i32 milliseconds.
    if clip.width > 16383 || clip.height > 16383 {
        return Err(Error::limit(
            Place::new(target, ""),
            format!("a {}×{} clip", clip.width, clip.height),
            "WebP's 16383 pixels a side",
            "render it smaller (--size)",
        ));
    }
    if start_ms(clip.frames, clip.fps) > i32::MAX as i64 {
        return Err(Error::limit(
            Place::new(target, ""),
            format!("{} frames at {} fps", clip.frames, clip.fps),
            "WebP's 24 days of animation",
            "",
        ));
    }
    let loop_count = match clip.repeat {
        Repeat::Forever => 0,
        Repeat::Once => 1,
        Repeat::Times(n) => n as i32 + 1,
    };
    let coding = match clip.quality {
        None => lossless,
        Some(quality) => Coding::Lossy { quality },
    };
    Ok(Options { loop_count, coding })
}

/// The whole clip encoded in memory (for fitting a byte budget): the bytes
/// and how many frames were stored.
pub fn encode_frames(target: &std::path::Path, clip: &ClipInfo, frames: &[RgbaImage]) -> Result<(Vec<u8>, usize)> {
    let options = options_for(target, clip, LOSSLESS)?;
    let e = encode(target, (clip.width, clip.height), options, clip.fps, frames)?;
    Ok((e.data, e.stored))
}

/// A WebP file, encoded on a thread of its own as the frames arrive.
pub fn sink(target: &std::path::Path, clip: &ClipInfo) -> Result<ThreadedSink> {
    let options = options_for(target, clip, LOSSLESS)?;
    let (t, size, fps) = (target.to_path_buf(), (clip.width, clip.height), clip.fps);
    ThreadedSink::create(target, "WebP", move |rx| encode(&t, size, options, fps, rx))
}
