//! WebM VP9 (`.webm`): libvpx's VP9 at a constant quality, with alpha as
//! a second VP9 stream in each block's BlockAdditional (AlphaMode 1), as
//! libvpx and ffmpeg write it and Telegram shows it; no audio track.
//! Frames start at round(i × 1000 / fps) ms, like WebP's; a frame equal to
//! the one before is not coded again (the earlier one shows longer).
//! WebM has no loop count: players of stickers loop them.
//!
//! libvpx is the system's shared library, opened at run time by the first
//! `.webm` (vpx.rs): building needs nothing of it, and without it every
//! other format works while `.webm` is refused with what to install. A build
//! without the default `webm` feature refuses `.webm` too.

pub mod ebml;
// The crate's only unsafe code: calls into libvpx.
#[cfg(feature = "webm")]
#[allow(unsafe_code)]
pub mod vpx;
#[cfg(feature = "webm")]
pub mod vpx_abi;
pub mod yuv;

use std::path::Path;

use image::RgbaImage;

use super::ClipInfo;
use super::threaded::{Encoded, ThreadedSink};
use crate::clip::Fps;
#[cfg(feature = "webm")]
use crate::encode::webp::start_ms;
use crate::error::{Error, Place, Result};

/// Whether this build can write WebM (when libvpx is installed: see
/// [`available`]).
pub const SUPPORTED: bool = cfg!(feature = "webm");

/// Whether `.webm` can be written here: this build has WebM and the
/// machine's libvpx opened (once per process). The error says what to
/// install; `place` is what asked for WebM (the output, a preset).
pub fn available(place: Place) -> Result<()> {
    #[cfg(feature = "webm")]
    {
        vpx::lib().map(|_| ()).map_err(|e| {
            let (what, hint) = e.what_and_hint();
            Error::Unsupported { place, what, hint }
        })
    }
    #[cfg(not(feature = "webm"))]
    Err(unsupported(place))
}

/// Quality when none is given (VP9 crf 16: visually lossless on faces).
pub const DEFAULT_QUALITY: f32 = 75.0;

/// The error for `.webm` in a build without the `webm` feature.
pub fn unsupported(place: Place) -> Error {
    Error::Unsupported {
        place,
        what: "this mien was built without WebM support (--no-default-features)".into(),
        hint: "rebuild with default features (cargo install --path .) and install libvpx; \
               or render .webp, .png or .gif"
            .into(),
    }
}

/// VP9's constant-quality level for a quality 0–100 (100 → crf 0, best;
/// 0 → crf 63); each crf has one quality that maps to it (quality_of).
pub fn crf_of(quality: f32) -> u8 {
    (63.0 - quality.clamp(0.0, 100.0) * 0.63).round() as u8
}

/// The quality a fit names for `crf` (crf_of(quality_of(c)) == c).
pub fn quality_of(crf: u8) -> u8 {
    ((63 - crf.min(63) as u32) * 100 + 31).div_euclid(63) as u8
}

#[cfg(feature = "webm")]
fn webm_err(file: &Path, what: &'static str, e: String) -> Error {
    Error::Encode {
        file: file.to_path_buf(),
        what,
        source: e.into(),
    }
}

/// Checks the clip against VP9's limits (16384 px a side; even is not
/// needed).
fn check_clip(target: &Path, clip: &ClipInfo) -> Result<()> {
    available(Place::new(target, ""))?;
    if clip.width > 16384 || clip.height > 16384 {
        return Err(Error::limit(
            Place::new(target, ""),
            format!("a {}×{} clip", clip.width, clip.height),
            "VP9's 16384 pixels a side",
            "render it smaller (--size)",
        ));
    }
    Ok(())
}

/// Encodes the frames that arrive: colour on this thread, alpha on a
/// second; a frame is submitted once the next different one (or the end)
/// gives its duration. `maybe_alpha`: false when every frame is known to
/// be opaque (no alpha stream is coded); otherwise alpha is coded and
/// kept only if some frame has a pixel under 255.
#[cfg(feature = "webm")]
fn encode<F: std::borrow::Borrow<RgbaImage>>(
    target: &Path,
    size: (u32, u32),
    fps: Fps,
    quality: f32,
    maybe_alpha: bool,
    frames: impl IntoIterator<Item = F>,
) -> Result<Encoded> {
    use std::collections::BTreeMap;

    let (w, h) = size;
    let crf = crf_of(quality);
    let every = (fps.get() * 10.0).round() as u32;
    let fail = |e: String| webm_err(target, "cannot encode the WebM", e);
    let mut colour = vpx::Encoder::new(w, h, crf, every).map_err(fail)?;
    std::thread::scope(|scope| -> Result<Encoded> {
        let (alpha_tx, alpha_thread) = if maybe_alpha {
            let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<u8>, i64, u64)>(4);
            let thread = std::thread::Builder::new()
                .name("mien-webm-alpha".into())
                .spawn_scoped(scope, move || -> std::result::Result<Vec<vpx::Packet>, String> {
                    let mut enc = vpx::Encoder::new(w, h, crf, every)?;
                    let mut out = Vec::new();
                    for (plane, pts, duration) in rx {
                        out.extend(enc.encode(&plane, pts, duration)?);
                    }
                    out.extend(enc.finish()?);
                    Ok(out)
                })
                .map_err(|e| Error::io(target, "cannot start the WebM alpha encoder", e))?;
            (Some(tx), Some(thread))
        } else {
            (None, None)
        };
        let (mut packets, mut yuv) = (Vec::new(), Vec::new());
        let (mut pushed, mut stored, mut transparent) = (0usize, 0usize, false);
        let mut held: Option<(F, i64)> = None;
        let mut submit = |f: &RgbaImage, start: i64, end: i64, packets: &mut Vec<vpx::Packet>| -> Result<()> {
            crate::cancel::check()?;
            if let Some(tx) = &alpha_tx {
                let mut plane = Vec::new();
                yuv::alpha_i420(f, &mut plane);
                // A closed channel: the alpha thread failed; its error is
                // reported when it is joined.
                let _ = tx.send((plane, start, (end - start) as u64));
            }
            yuv::colour_i420(f, &mut yuv);
            packets.extend(colour.encode(&yuv, start, (end - start) as u64).map_err(fail)?);
            Ok(())
        };
        for f in frames {
            let start = start_ms(pushed, fps);
            if held.as_ref().map(|(h, _)| h.borrow()) != Some(f.borrow()) {
                if let Some((h, s)) = held.take() {
                    submit(h.borrow(), s, start, &mut packets)?;
                }
                // Scanned only until one transparent pixel is seen.
                transparent = transparent || (maybe_alpha && f.borrow().pixels().any(|p| p[3] < 255));
                held = Some((f, start));
                stored += 1;
            }
            pushed += 1;
        }
        let end = start_ms(pushed, fps);
        if let Some((h, s)) = held.take() {
            submit(h.borrow(), s, end, &mut packets)?;
        }
        packets.extend(colour.finish().map_err(fail)?);
        drop(alpha_tx);
        let alpha: Option<BTreeMap<i64, Vec<u8>>> = match alpha_thread {
            None => None,
            Some(t) => {
                let got = t
                    .join()
                    .map_err(|_| Error::Internal("the WebM alpha encoder thread panicked".into()))?
                    .map_err(fail)?;
                transparent.then(|| got.into_iter().map(|p| (p.pts, p.data)).collect())
            }
        };
        packets.sort_by_key(|p| p.pts);
        let mut blocks = Vec::with_capacity(packets.len());
        // Each block lasts until the next (a held frame is one longer
        // block), the last until the clip's end.
        let ends: Vec<i64> = packets.iter().skip(1).map(|p| p.pts).chain([end]).collect();
        for (p, until) in packets.into_iter().zip(ends) {
            let extra = match &alpha {
                None => None,
                Some(a) => Some(
                    a.get(&p.pts)
                        .cloned()
                        .ok_or_else(|| Error::Internal(format!("no alpha frame for the frame at {} ms", p.pts)))?,
                ),
            };
            blocks.push(ebml::Block {
                start_ms: p.pts as u64,
                duration_ms: Some((until - p.pts) as u64),
                keyframe: p.keyframe,
                data: p.data,
                alpha: extra,
            });
        }
        if blocks.len() != stored {
            return Err(Error::Internal(format!(
                "libvpx returned {} frames for {stored}",
                blocks.len()
            )));
        }
        let movie = ebml::Movie {
            width: w,
            height: h,
            codec: "V_VP9".into(),
            alpha: alpha.is_some(),
            duration_ms: end as f64,
            tracks: 1,
            audio: false,
            blocks,
        };
        Ok(Encoded {
            data: ebml::write(&movie, concat!("mien ", env!("CARGO_PKG_VERSION"))),
            pushed,
            stored,
        })
    })
}

#[cfg(not(feature = "webm"))]
fn encode<F: std::borrow::Borrow<RgbaImage>>(
    target: &Path,
    _size: (u32, u32),
    _fps: Fps,
    _quality: f32,
    _maybe_alpha: bool,
    _frames: impl IntoIterator<Item = F>,
) -> Result<Encoded> {
    Err(unsupported(Place::new(target, "")))
}

/// The whole clip encoded in memory (for fitting a byte budget) at
/// `clip.quality` (default DEFAULT_QUALITY).
pub fn encode_frames(target: &Path, clip: &ClipInfo, frames: &[RgbaImage]) -> Result<Vec<u8>> {
    check_clip(target, clip)?;
    let alpha = frames.iter().any(|f| f.pixels().any(|p| p[3] < 255));
    let q = clip.quality.unwrap_or(DEFAULT_QUALITY);
    Ok(encode(target, (clip.width, clip.height), clip.fps, q, alpha, frames)?.data)
}

/// A WebM file, encoded on a thread of its own as the frames arrive.
pub fn sink(target: &Path, clip: &ClipInfo) -> Result<ThreadedSink> {
    check_clip(target, clip)?;
    let (t, size, fps) = (target.to_path_buf(), (clip.width, clip.height), clip.fps);
    let q = clip.quality.unwrap_or(DEFAULT_QUALITY);
    ThreadedSink::create(target, "WebM", move |rx| encode(&t, size, fps, q, true, rx))
}

/// One decoded frame and when it shows.
pub struct Shown {
    pub image: RgbaImage,
    pub start_ms: u64,
    pub end_ms: u64,
}

/// Decodes a WebM's video track (mien's or another muxer's) into RGBA
/// frames, with alpha if the file has it.
#[cfg(feature = "webm")]
pub fn decode(bytes: &[u8]) -> std::result::Result<Vec<Shown>, String> {
    let movie = ebml::read(bytes)?;
    if movie.codec != "V_VP9" {
        return Err(format!("codec {}, not V_VP9", movie.codec));
    }
    let (mut colour, mut alpha) = (vpx::Decoder::new()?, vpx::Decoder::new()?);
    let mut out: Vec<Shown> = Vec::with_capacity(movie.blocks.len());
    for (i, b) in movie.blocks.iter().enumerate() {
        let c = colour.decode(&b.data)?;
        let a = match (&b.alpha, movie.alpha) {
            (Some(data), true) => Some(alpha.decode(data)?),
            (None, true) => return Err(format!("block {i} has no alpha frame")),
            _ => None,
        };
        let image = yuv::to_rgba(c.width, c.height, &c.y, &c.u, &c.v, a.as_ref().map(|a| a.y.as_slice()));
        let end_ms = match b.duration_ms {
            Some(d) => b.start_ms + d,
            None => movie
                .blocks
                .get(i + 1)
                .map_or(movie.duration_ms.round() as u64, |n| n.start_ms),
        };
        out.push(Shown {
            image,
            start_ms: b.start_ms,
            end_ms,
        });
    }
    Ok(out)
}

/// Without the `webm` feature: the error that says so.
#[cfg(not(feature = "webm"))]
pub fn decode(_bytes: &[u8]) -> std::result::Result<Vec<Shown>, String> {
    Err(unsupported(Place::new("", "")).to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_libvpx_the_error_says_what_to_install() {
        let e = unsupported(Place::new("out/a.webm", "")).to_string();
        assert!(
            e.contains("out/a.webm") && e.contains("built without WebM support"),
            "{e}"
        );
        assert!(e.contains("install libvpx") && e.contains(".webp"), "{e}");
    }

    #[test]
    fn every_crf_has_a_quality() {
        for c in 0..=63u8 {
            assert_eq!(crf_of(quality_of(c) as f32), c, "crf {c}");
        }
        assert_eq!((crf_of(100.0), crf_of(0.0)), (0, 63));
    }
}
