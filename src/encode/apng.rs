//! APNG (png crate): lossless, each frame storing only the rectangle that
//! changed since the one before, with its delay as the exact fraction 1/fps
//! (or ms when fps is fractional) and the loop count. A sticker's APNG
//! ([`encode_fitted`]) may also be palette-mapped to fit a byte budget.

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::RgbaImage;

use super::part::{Clear, Part, Rect};
use super::{ClipInfo, Finished, FrameSink};
use crate::clip::{Fps, Repeat};
use crate::encode::write as output;
use crate::error::{Error, Result};

pub struct ApngSink {
    target: PathBuf,
    out: Option<output::Output>,
    writer: Option<png::Writer<BufWriter<output::Streaming>>>,
    delay: (u16, u16),
    /// The frame before the next one pushed (none before the first).
    last: Option<RgbaImage>,
    /// Frames written and no longer needed ([`FrameSink::spent`]).
    spent: super::Spent,
}

fn png_err(file: &Path, e: png::EncodingError) -> Error {
    match e {
        png::EncodingError::IoError(io) => Error::write(file, io),
        other => Error::Encode {
            file: file.to_path_buf(),
            what: "cannot encode the APNG",
            source: Box::new(other),
        },
    }
}

/// The frame delay as (numerator, denominator) seconds.
pub fn frame_delay(fps: Fps) -> (u16, u16) {
    let fps = fps.get();
    if fps.fract() == 0.0 && fps <= u16::MAX as f64 {
        (1, fps as u16)
    } else {
        (((1000.0 / fps).round().clamp(1.0, u16::MAX as f64)) as u16, 1000)
    }
}

impl ApngSink {
    pub fn create(target: &Path, clip: &ClipInfo) -> Result<ApngSink> {
        let out = output::Output::create(target)?;
        let mut enc = png::Encoder::new(BufWriter::new(out.streaming_writer()?), clip.width, clip.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // fdeflate: several times faster than zlib's default level; the
        // changed rectangles keep the files small (BENCHMARKS.md).
        enc.set_compression(png::Compression::Fast);
        let plays = match clip.repeat {
            Repeat::Forever => 0,
            Repeat::Once => 1,
            Repeat::Times(n) => n as u32 + 1,
        };
        let frames = u32::try_from(clip.frames).map_err(|_| {
            Error::limit(
                crate::error::Place::new(target, ""),
                format!("{} frames", clip.frames),
                "an APNG's 4294967295 frames",
                "",
            )
        })?;
        enc.set_animated(frames, plays).map_err(|e| png_err(target, e))?;
        let writer = enc.write_header().map_err(|e| png_err(target, e))?;
        Ok(ApngSink {
            target: target.into(),
            out: Some(out),
            writer: Some(writer),
            delay: frame_delay(clip.fps),
            last: None,
            spent: Default::default(),
        })
    }
}

impl FrameSink for ApngSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let whole = super::whole_boxes(&frames);
        self.push_changed(frames, whole)
    }

    /// Each frame stores only what changed since the one before
    /// (`lossless_part`), looked for only where the renderer says it
    /// changed; the parts of a window are made in parallel.
    fn push_changed(&mut self, frames: Vec<RgbaImage>, changed: Vec<Option<Rect>>) -> Result<()> {
        use rayon::prelude::*;
        assert_eq!(frames.len(), changed.len(), "a box a frame");
        let w = self.writer.as_mut().expect("push after finish");
        let last = self.last.take();
        let parts: Vec<Part> = (0..frames.len())
            .into_par_iter()
            .map(|i| {
                let prev = if i == 0 { last.as_ref() } else { Some(&frames[i - 1]) };
                super::part::part_within(prev, &frames[i], false, Clear::Pixels, 0, changed[i])
                    .unwrap_or_else(Part::nothing)
            })
            .collect();
        for p in &parts {
            write_part(w, p, 1, self.delay).map_err(|e| png_err(&self.target, e))?;
        }
        let mut frames = frames;
        // The newest frame stays for the next push; the one it replaces and
        // the rest are done with.
        let (newest, replaced) = match frames.pop() {
            Some(f) => (Some(f), last),
            None => (last, None),
        };
        self.last = newest;
        self.spent.set(replaced.into_iter().chain(frames));
        Ok(())
    }

    fn spent(&mut self) -> Vec<RgbaImage> {
        self.spent.take()
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        let w = self.writer.take().expect("finish once");
        w.finish().map_err(|e| png_err(&self.target, e))?;
        // Dropped unfinished (an error or a stop), `out` removes its temporary.
        Ok(self.out.take().expect("finish once").commit()?.into())
    }
}

/// How [`encode_fitted`] stores frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// 8-bit RGBA, exact.
    Lossless,
    /// 8-bit indexed: a clip palette of this many colours (at most 255;
    /// index 255 is transparent), dithered as the GIF encoder does.
    Palette(u16),
}

/// One stored frame and how many clip frames it shows for (identical
/// successors merged).
struct Stored {
    part: Part,
    span: u16,
}

/// Lossless parts: each stores the rectangle that changed (RGBA).
fn lossless_parts(frames: &[RgbaImage], kept: &[(usize, u16)]) -> Vec<Stored> {
    use rayon::prelude::*;
    kept.par_iter()
        .enumerate()
        .map(|(n, &(i, span))| Stored {
            part: lossless_part((n > 0).then(|| &frames[kept[n - 1].0]), &frames[i]),
            span,
        })
        .collect()
}

/// The part that turns `prev` (none: the first frame) into `cur`.
fn lossless_part(prev: Option<&RgbaImage>, cur: &RgbaImage) -> Part {
    super::part::part(prev, cur, false, Clear::Pixels, 0).unwrap_or_else(Part::nothing)
}

/// Writes `p` as the next frame of `wr`, shown for `span` frames of
/// `delay` (numerator, denominator seconds).
fn write_part<W: std::io::Write>(
    wr: &mut png::Writer<W>,
    p: &Part,
    span: u16,
    (num, den): (u16, u16),
) -> std::result::Result<(), png::EncodingError> {
    let (x0, y0, rw, rh) = p.rect;
    // Position first at the origin: a new size must fit where it is set.
    wr.set_frame_position(0, 0)?;
    wr.set_frame_dimension(rw, rh)?;
    wr.set_frame_position(x0, y0)?;
    wr.set_blend_op(if p.over {
        png::BlendOp::Over
    } else {
        png::BlendOp::Source
    })?;
    wr.set_dispose_op(png::DisposeOp::None)?;
    let total = num as u32 * span as u32;
    let (n, d) = if total <= u16::MAX as u32 {
        (total as u16, den)
    } else {
        // A very long hold: in milliseconds, capped.
        (((total as f64 / den as f64) * 1000.0).min(u16::MAX as f64) as u16, 1000)
    };
    wr.set_frame_delay(n, d)?;
    wr.write_image_data(&p.data)
}

/// Palette parts: every frame mapped to the palette (without dithering,
/// whose noise would change pixels that did not move), then compared with
/// what is on screen *as indices*: a pixel whose colour moved but maps to
/// the same entry is not stored again. Identical frames merge.
fn palette_parts(m: &super::gif::Mapper, frames: &[RgbaImage], kept: &[(usize, u16)]) -> Vec<Stored> {
    use rayon::prelude::*;
    let (w, h) = frames[0].dimensions();
    let clear = super::gif::TRANSPARENT;
    let indexed: Vec<Vec<u8>> = kept
        .par_iter()
        .map(|&(i, _)| m.dither_by(&frames[i], (0, 0, w, h), 0.0))
        .collect();
    let mut parts: Vec<Stored> = Vec::new();
    let mut screen: Vec<u8> = Vec::new();
    for (idx, &(_, span)) in indexed.iter().zip(kept) {
        if screen.is_empty() {
            parts.push(Stored {
                part: Part {
                    rect: (0, 0, w, h),
                    data: idx.clone(),
                    over: false,
                },
                span,
            });
            screen = idx.clone();
            continue;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for y in 0..h {
            let row = (y * w) as usize..((y + 1) * w) as usize;
            let (a, b) = (&screen[row.clone()], &idx[row]);
            if a == b {
                continue;
            }
            let first = a.iter().zip(b).position(|(p, q)| p != q).expect("rows differ") as u32;
            let last = a.iter().zip(b).rposition(|(p, q)| p != q).expect("rows differ") as u32;
            x0 = x0.min(first);
            x1 = x1.max(last + 1);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
        if x1 <= x0 {
            // Nothing changed on screen: the last part shows longer.
            let last = parts.last_mut().expect("a first part");
            last.span = last.span.saturating_add(span);
            continue;
        }
        let (rw, rh) = (x1 - x0, y1 - y0);
        let cells = || (y0..y0 + rh).flat_map(move |y| (x0..x0 + rw).map(move |x| (y * w + x) as usize));
        // A pixel turning transparent cannot be drawn over: replace then.
        let over = cells().all(|k| idx[k] == screen[k] || idx[k] != clear);
        let data: Vec<u8> = cells()
            .map(|k| if over && idx[k] == screen[k] { clear } else { idx[k] })
            .collect();
        for k in cells() {
            screen[k] = idx[k];
        }
        parts.push(Stored {
            part: Part {
                rect: (x0, y0, rw, rh),
                data,
                over,
            },
            span,
        });
    }
    parts
}

/// A sticker's APNG in memory, as small as `level` allows: each frame
/// stores only the rectangle that changed since the one before (drawn over
/// it, unchanged pixels transparent, when every changed pixel is opaque;
/// replacing the rectangle otherwise), frames equal to the one before are
/// merged into its delay, and deflate runs at its highest level. `target`
/// names the file in errors.
pub fn encode_fitted(target: &Path, clip: &ClipInfo, frames: &[RgbaImage], level: Level) -> Result<Vec<u8>> {
    let (w, h) = (clip.width, clip.height);
    let mapper = match level {
        Level::Lossless => None,
        Level::Palette(n) => {
            let samples: Vec<&RgbaImage> = super::gif::palette_frames(frames.len())
                .into_iter()
                .map(|i| &frames[i])
                .collect();
            Some(super::gif::Mapper::new(super::gif::clip_palette_of(&samples, n)))
        }
    };
    // Which frames are stored, and for how many clip frames each shows.
    let mut kept: Vec<(usize, u16)> = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        match kept.last_mut() {
            Some((k, span)) if frames[*k] == *f && *span < u16::MAX => *span += 1,
            _ => kept.push((i, 1)),
        }
    }
    let parts = match &mapper {
        None => lossless_parts(frames, &kept),
        Some(m) => palette_parts(m, frames, &kept),
    };
    let err = |e| png_err(target, e);
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::High);
        match &mapper {
            None => enc.set_color(png::ColorType::Rgba),
            Some(m) => {
                enc.set_color(png::ColorType::Indexed);
                // Filters predict smooth colour; palette indices are labels
                // (measured: 20 % smaller unfiltered).
                enc.set_filter(png::Filter::NoFilter);
                let mut plte: Vec<u8> = m.palette().iter().flatten().copied().collect();
                plte.resize(256 * 3, 0);
                enc.set_palette(plte);
                let mut trns = vec![255u8; 256];
                trns[super::gif::TRANSPARENT as usize] = 0;
                enc.set_trns(trns);
            }
        }
        let plays = match clip.repeat {
            Repeat::Forever => 0,
            Repeat::Once => 1,
            Repeat::Times(n) => n as u32 + 1,
        };
        enc.set_animated(parts.len() as u32, plays).map_err(err)?;
        let mut wr = enc.write_header().map_err(err)?;
        let delay = frame_delay(clip.fps);
        for p in &parts {
            write_part(&mut wr, &p.part, p.span, delay).map_err(err)?;
        }
        wr.finish().map_err(err)?;
    }
    Ok(bytes)
}
