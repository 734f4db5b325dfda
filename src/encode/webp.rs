//! Animated WebP (libwebp's animation encoder, through `webp-animation`):
//! lossless by default or lossy at a quality, with alpha, the loop count,
//! and each frame's display time in whole milliseconds so that the running
//! total stays exact (frame i starts at round(i × 1000 / fps) ms). A frame
//! equal to the one before is not stored again: the earlier one is shown
//! for both (docs/timeline.md).

use image::RgbaImage;
use webp_animation::{AnimParams, Encoder, EncoderOptions, EncodingConfig, EncodingType};

use super::ClipInfo;
use super::threaded::{Encoded, ThreadedSink};
use crate::clip::{Fps, Repeat};
use crate::error::{Error, Place, Result};

fn webp_err(file: &std::path::Path, e: webp_animation::Error) -> Error {
    Error::Encode {
        file: file.to_path_buf(),
        what: "cannot encode the WebP",
        source: format!("{e:?}").into(),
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
    options: EncoderOptions,
    fps: Fps,
    frames: impl IntoIterator<Item = F>,
) -> Result<Encoded> {
    let mut enc = Encoder::new_with_options(size, options).map_err(|e| webp_err(target, e))?;
    let (mut pushed, mut stored, mut last) = (0, 0, None::<F>);
    for f in frames {
        if last.as_ref().map(|l| l.borrow()) != Some(f.borrow()) {
            // In range: check_clip() checked the clip's end against i32.
            let at = start_ms(pushed, fps) as i32;
            enc.add_frame(f.borrow().as_raw(), at)
                .map_err(|e| webp_err(target, e))?;
            stored += 1;
            last = Some(f);
        }
        pushed += 1;
    }
    let data = enc
        .finalize(start_ms(pushed, fps) as i32)
        .map_err(|e| webp_err(target, e))?;
    Ok(Encoded {
        data: data.to_vec(),
        pushed,
        stored,
    })
}

/// libwebp's effort (0 fastest – 6 smallest), as `cwebp -m`.
const METHOD: usize = 4;

/// Checks the clip against WebP's limits and makes the encoder's options.
fn options_for(target: &std::path::Path, clip: &ClipInfo) -> Result<EncoderOptions> {
    options_with(target, clip, METHOD)
}

fn options_with(target: &std::path::Path, clip: &ClipInfo, method: usize) -> Result<EncoderOptions> {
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
    // Lossless: libwebp's `quality` is its effort; the fastest method
    // (a probe) gets the least effort too.
    let effort = if method == 0 { 0.0 } else { 75.0 };
    let (encoding_type, quality) = match clip.quality {
        None => (EncodingType::Lossless, effort),
        Some(q) => (EncodingType::new_lossy(), q),
    };
    Ok(EncoderOptions {
        anim_params: AnimParams { loop_count },
        encoding_config: Some(EncodingConfig {
            encoding_type,
            quality,
            method,
        }),
        ..Default::default()
    })
}

/// The whole clip encoded in memory (for fitting a byte budget): the bytes
/// and how many frames were stored.
pub fn encode_frames(target: &std::path::Path, clip: &ClipInfo, frames: &[RgbaImage]) -> Result<(Vec<u8>, usize)> {
    encode_frames_method(target, clip, frames, METHOD)
}

/// As [`encode_frames`], at libwebp's `method` (0–6).
pub fn encode_frames_method(
    target: &std::path::Path,
    clip: &ClipInfo,
    frames: &[RgbaImage],
    method: usize,
) -> Result<(Vec<u8>, usize)> {
    let options = options_with(target, clip, method)?;
    let e = encode(target, (clip.width, clip.height), options, clip.fps, frames)?;
    Ok((e.data, e.stored))
}

/// A WebP file, encoded on a thread of its own as the frames arrive.
pub fn sink(target: &std::path::Path, clip: &ClipInfo) -> Result<ThreadedSink> {
    let options = options_for(target, clip)?;
    let (t, size, fps) = (target.to_path_buf(), (clip.width, clip.height), clip.fps);
    ThreadedSink::create(target, "WebP", move |rx| encode(&t, size, options, fps, rx))
}
