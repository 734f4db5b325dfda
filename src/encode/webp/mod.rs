//! Animated WebP (libwebp's still encoder and muxer, called in
//! `libwebp.rs`): lossless by default or lossy at a quality, with alpha, the
//! loop count, and each frame's display time in whole milliseconds so that
//! the running total stays exact (frame i starts at round(i × 1000 / fps)
//! ms). Each frame stores only the rectangle that changed since what is
//! shown, coded as a still WebP, several frames at once; a frame that did
//! not change is not stored: the one before is shown longer
//! (docs/timeline.md).

use std::path::Path;
use std::sync::{Arc, OnceLock};

use image::RgbaImage;
#[allow(unsafe_code)]
mod libwebp;

use rayon::prelude::*;

use self::libwebp::Coding;
use super::ClipInfo;
use super::part::{Clear, Part, part};
use super::threaded::{Encoded, ThreadedSink};
use crate::clip::{Fps, Repeat};
use crate::error::{Error, Place, Result};

fn webp_err(file: &Path, e: String) -> Error {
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

/// Frames coded at a time, side by side.
const BATCH: usize = 16;

/// The longest an animated WebP's frame can show (24 bits of ms).
const MAX_DURATION_MS: i64 = 0xFF_FFFF;

/// How far a colour may be from what is shown and still stand for it at a
/// lossy `quality`: three times libwebp's animation encoder's bound (which
/// is 1 at quality 100, 2 at 95, 6 at 70, 31 at 0), so 3 at quality 100,
/// 6 at 95, 18 at 70. Coding such a pixel again would cost bits and err
/// about as much. Measured on three 512² clips fitted to 500 000 bytes
/// (docs/benchmarks-history.md), mean PSNR rose with the factor from 0 to 4: from
/// 43.00 to 44.30 dB, 32.79 to 36.74 dB (where factor 0 dropped a frame
/// rate) and 40.12 to 42.93 dB.
fn tolerance(quality: f32) -> u8 {
    let v = (quality.clamp(0.0, 100.0) / 100.0).sqrt();
    (3.0 * (31.0 * (1.0 - v) + v)).round() as u8
}

/// Finds, frame by frame, the rectangle each frame stores ([`part`]): what
/// changed since what is shown. Lossy, a colour within [`tolerance`] of
/// what is shown is not coded again, and what is shown never drifts
/// further than that from the clip. A frame that did not change stores
/// nothing: the one before shows longer.
struct Finder {
    screen: Option<RgbaImage>,
    clear: Clear,
    tolerance: u8,
    pushed: usize,
}

impl Finder {
    fn new(coding: Coding) -> Finder {
        let (clear, tolerance) = match coding {
            Coding::Lossless { .. } => (Clear::Pixels, 0),
            Coding::Lossy { quality } => (Clear::Blocks, tolerance(quality)),
        };
        Finder {
            screen: None,
            clear,
            tolerance,
            pushed: 0,
        }
    }

    /// The next frame's part and the clip frame it starts on, if it stores one.
    fn next(&mut self, f: &RgbaImage) -> Option<(usize, Part)> {
        let at = self.pushed;
        self.pushed += 1;
        let p = part(self.screen.as_ref(), f, true, self.clear, self.tolerance)?;
        match &mut self.screen {
            Some(s) => p.draw(s),
            None => self.screen = Some(f.clone()),
        }
        Some((at, p))
    }
}

/// A stored frame, coded: the clip frame it starts on, its corner, drawn
/// over or not, its still WebP.
type Coded = (usize, (u32, u32), bool, Vec<u8>);

/// Codes parts side by side: a part never depends on how the one before
/// it was coded.
fn code<'p>(
    target: &Path,
    parts: impl IntoParallelIterator<Item = &'p (usize, Part)>,
    coding: Coding,
) -> Result<Vec<Coded>> {
    crate::cancel::check()?;
    parts
        .into_par_iter()
        .map(|(i, p)| {
            let webp = libwebp::encode_still(&p.data, (p.rect.2, p.rect.3), coding).map_err(|e| webp_err(target, e))?;
            Ok((*i, (p.rect.0, p.rect.1), p.over, webp))
        })
        .collect()
}

/// The animation of `coded` frames out of `pushed`: each shows until the
/// next one starts; a hold longer than a WebP frame can show goes on in
/// transparent one-pixel frames.
fn assemble(
    target: &Path,
    size: (u32, u32),
    options: &Options,
    fps: Fps,
    coded: Vec<Coded>,
    pushed: usize,
) -> Result<Encoded> {
    let mut out = Vec::with_capacity(coded.len());
    let stored = coded.len();
    let ends: Vec<usize> = coded.iter().skip(1).map(|c| c.0).chain([pushed]).collect();
    for ((i, at, over, webp), end) in coded.into_iter().zip(ends) {
        let mut left = start_ms(end, fps) - start_ms(i, fps);
        // A clip of one stored frame keeps its time as an animation: the
        // muxer would make one whole-canvas frame a still picture, so the
        // second half of its time is a transparent one-pixel frame.
        let first = if stored == 1 && left > 1 { left - left / 2 } else { left };
        let mut frame = Some(libwebp::Frame {
            webp,
            at,
            duration_ms: first.min(MAX_DURATION_MS) as i32,
            over,
        });
        while let Some(f) = frame.take() {
            left -= f.duration_ms as i64;
            out.push(f);
            if left > 0 {
                let clear = libwebp::encode_still(&[0; 4], (1, 1), options.coding).map_err(|e| webp_err(target, e))?;
                frame = Some(libwebp::Frame {
                    webp: clear,
                    at: (0, 0),
                    duration_ms: left.min(MAX_DURATION_MS) as i32,
                    over: true,
                });
            }
        }
    }
    let data = libwebp::assemble(size, options.loop_count, &out).map_err(|e| webp_err(target, e))?;
    Ok(Encoded { data, pushed, stored })
}

/// Encodes the frames as they arrive: parts found in order ([`Finder`]),
/// coded in batches side by side.
fn encode<F: std::borrow::Borrow<RgbaImage>>(
    target: &Path,
    size: (u32, u32),
    options: Options,
    fps: Fps,
    frames: impl IntoIterator<Item = F>,
) -> Result<Encoded> {
    let mut finder = Finder::new(options.coding);
    let (mut coded, mut batch) = (Vec::new(), Vec::new());
    for f in frames {
        batch.extend(finder.next(f.borrow()));
        if batch.len() == BATCH {
            coded.extend(code(target, &batch, options.coding)?);
            batch.clear();
        }
    }
    coded.extend(code(target, &batch, options.coding)?);
    assemble(target, size, &options, fps, coded, finder.pushed)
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
fn options_for(target: &Path, clip: &ClipInfo, lossless: Coding) -> Result<Options> {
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

/// A clip's stored frames: each one's first clip frame and its part.
type Parts = Arc<Vec<(usize, Part)>>;

/// Parts being found, or found (once, whoever asks first).
type Found = Arc<OnceLock<Parts>>;

/// A clip held in memory to be coded at several settings (fitting a byte
/// budget): the parts for each tolerance are found once.
pub struct Fitting<'a> {
    target: &'a Path,
    clip: &'a ClipInfo,
    loop_count: i32,
    frames: &'a [RgbaImage],
    /// The parts by (lossless, tolerance), each found once.
    found: std::sync::Mutex<std::collections::HashMap<(bool, u8), Found>>,
}

/// The options for lossy `quality`, or lossless.
fn coding_of(quality: Option<f32>) -> Coding {
    quality.map_or(LOSSLESS, |quality| Coding::Lossy { quality })
}

impl<'a> Fitting<'a> {
    pub fn new(target: &'a Path, clip: &'a ClipInfo, frames: &'a [RgbaImage]) -> Result<Fitting<'a>> {
        let loop_count = options_for(target, clip, LOSSLESS)?.loop_count;
        Ok(Fitting {
            target,
            clip,
            loop_count,
            frames,
            found: Default::default(),
        })
    }

    fn parts(&self, coding: Coding) -> Parts {
        let mut finder = Finder::new(coding);
        let key = (finder.clear == Clear::Pixels, finder.tolerance);
        let once = self.found.lock().expect("not poisoned").entry(key).or_default().clone();
        once.get_or_init(|| Arc::new(self.frames.iter().filter_map(|f| finder.next(f)).collect()))
            .clone()
    }

    /// The file at lossy `quality`, or lossless.
    pub fn encode(&self, quality: Option<f32>) -> Result<Vec<u8>> {
        let coding = coding_of(quality);
        let options = Options {
            loop_count: self.loop_count,
            coding,
        };
        let coded = code(self.target, &*self.parts(coding), coding)?;
        let size = (self.clip.width, self.clip.height);
        Ok(assemble(self.target, size, &options, self.clip.fps, coded, self.frames.len())?.data)
    }

    /// The file's size at lossy `quality`, estimated by coding the first
    /// stored frame and every `every`th one after it: the frames' sizes add
    /// up, and the others are counted by their pixels.
    pub fn estimate(&self, quality: f32, every: usize) -> Result<usize> {
        let coding = coding_of(Some(quality));
        let parts = self.parts(coding);
        let sample: Vec<&(usize, Part)> = parts
            .iter()
            .enumerate()
            .filter(|(n, _)| *n == 0 || n % every == every / 2)
            .map(|(_, p)| p)
            .collect();
        let coded = code(self.target, sample.par_iter().copied(), coding)?;
        let area = |p: &Part| (p.rect.2 * p.rect.3) as f64;
        let all: f64 = parts.iter().skip(1).map(|(_, p)| area(p)).sum();
        let sampled: f64 = sample.iter().skip(1).map(|(_, p)| area(p)).sum();
        let first = coded.first().map_or(0, |c| c.3.len()) as f64;
        let rest: f64 = coded.iter().skip(1).map(|c| c.3.len() as f64).sum();
        // A frame's chunk headers: about 24 bytes.
        let headers = 24.0 * parts.len() as f64;
        Ok((first + if sampled > 0.0 { rest * all / sampled } else { 0.0 } + headers) as usize)
    }
}

/// A WebP file, encoded on a thread of its own as the frames arrive.
pub fn sink(target: &Path, clip: &ClipInfo) -> Result<ThreadedSink> {
    let options = options_for(target, clip, LOSSLESS)?;
    let (t, size, fps) = (target.to_path_buf(), (clip.width, clip.height), clip.fps);
    ThreadedSink::create(target, "WebP", move |rx| encode(&t, size, options, fps, rx))
}
