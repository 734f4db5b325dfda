//! Animated GIF (gif crate) with one palette for the whole clip.
//!
//! - Palette: k-means in Oklab (quantette) over sample frames of the clip,
//!   255 colours; index 255 is transparent. Each frame is mapped to it with
//!   Floyd–Steinberg dithering.
//! - Only the changed rectangle of a frame is stored; inside it, pixels that
//!   did not change are transparent ("keep what is there"), which both stops
//!   dither flicker and compresses well. A frame identical to the one before
//!   is not stored: its delay is added to that one's.
//! - Transparency from the image's alpha (alpha < 128 is transparent). When a
//!   pixel turns transparent, the frame before is disposed to background and
//!   both are stored whole — rare, since the background does not move.
//! - Delays rounded so the running total stays exact ([`super::gif_delays`]);
//!   LZW compression runs in parallel (`make_lzw_pre_encoded`), frames are
//!   written in order.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use gif::{DisposalMethod, Frame};
use image::RgbaImage;
use quantette::deps::palette::Srgb;
use quantette::{ImageBuf, PaletteBuf, PaletteSize, Pipeline, QuantizeMethod};
use rayon::prelude::*;

use super::{ClipInfo, FrameSink, gif_delays, make_parent, temp_beside};
use crate::error::{Error, Result};
use crate::timeline::Repeat;

/// The transparent index.
pub const TRANSPARENT: u8 = 255;
const ALPHA_CUT: u8 = 128;

fn gif_err(file: &Path, e: gif::EncodingError) -> Error {
    Error::io(file, "cannot write the GIF", std::io::Error::other(e))
}

/// A clip palette of up to 255 colours from the opaque pixels of `samples`.
pub fn clip_palette(samples: &[&RgbaImage]) -> Vec<[u8; 3]> {
    let mut colours: Vec<Srgb<u8>> = Vec::new();
    for img in samples {
        colours.extend(
            img.pixels()
                .filter(|p| p.0[3] >= ALPHA_CUT)
                .map(|p| Srgb::new(p.0[0], p.0[1], p.0[2])),
        );
    }
    if colours.is_empty() {
        return vec![[0, 0, 0]];
    }
    let size = PaletteSize::try_from(255u16).expect("255 is a palette size");
    Pipeline::new()
        .palette_size(size)
        .quantize_method(QuantizeMethod::kmeans())
        // Single-threaded: quantette's parallel k-means depends on the
        // thread count, and a render must not.
        .parallel(false)
        .input_slice(&colours)
        .map(|p| p.output_srgb8_palette().into_vec())
        .unwrap_or_default()
        .into_iter()
        .map(|c| [c.red, c.green, c.blue])
        .collect()
}

/// An encoded frame, or a note that it repeats the one before.
enum Encoded {
    Same,
    Frame(Box<Frame<'static>>),
}

pub struct GifSink {
    target: PathBuf,
    tmp: PathBuf,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    palette: PaletteBuf<Srgb<u8>>,
    delays: Vec<u16>,
    /// Index of the next frame to encode.
    next: usize,
    /// The last frame pushed, not yet encoded (it needs its successor).
    carry: Option<RgbaImage>,
    /// The frame before `carry`, already encoded.
    before: Option<RgbaImage>,
    /// Encoded and waiting: an identical successor adds to its delay.
    pending: Option<Box<Frame<'static>>>,
    /// The clip loops and has transparent pixels: the last frame is stored
    /// whole and cleared, so the first draws onto an empty canvas.
    clear_at_end: bool,
    total: usize,
}

impl GifSink {
    /// `palette` from [`clip_palette`]; `has_alpha` whether the clip has
    /// transparent pixels.
    pub fn create(target: &Path, clip: &ClipInfo, palette: Vec<[u8; 3]>, has_alpha: bool) -> Result<GifSink> {
        make_parent(target)?;
        let tmp = temp_beside(target);
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, "cannot create the output", e))?;
        let mut flat: Vec<u8> = palette.iter().flatten().copied().collect();
        flat.resize(256 * 3, 0);
        let (w, h) = (clip.width as u16, clip.height as u16);
        let mut encoder = gif::Encoder::new(BufWriter::new(file), w, h, &flat).map_err(|e| gif_err(target, e))?;
        match clip.repeat {
            Repeat::Forever => encoder.set_repeat(gif::Repeat::Infinite),
            Repeat::Times(n) => encoder.set_repeat(gif::Repeat::Finite(n)),
            Repeat::Once => Ok(()),
        }
        .map_err(|e| gif_err(target, e))?;
        let palette = PaletteBuf::try_from(palette.iter().map(|c| Srgb::new(c[0], c[1], c[2])).collect::<Vec<_>>())
            .unwrap_or_else(|_| PaletteBuf::try_from(vec![Srgb::new(0, 0, 0)]).expect("one colour"));
        Ok(GifSink {
            target: target.into(),
            tmp,
            encoder: Some(encoder),
            palette,
            delays: gif_delays(clip.frames, clip.fps),
            next: 0,
            carry: None,
            before: None,
            pending: None,
            clear_at_end: has_alpha && clip.repeat != Repeat::Once,
            total: clip.frames,
        })
    }

    fn write(&mut self, e: Encoded, index: usize) -> Result<()> {
        let delay = self.delays.get(index).copied().unwrap_or(4);
        match e {
            Encoded::Same => {
                if let Some(p) = self.pending.as_mut() {
                    p.delay = p.delay.saturating_add(delay);
                }
            }
            Encoded::Frame(mut f) => {
                f.delay = delay;
                if let Some(p) = self.pending.replace(f) {
                    let enc = self.encoder.as_mut().expect("write before finish");
                    enc.write_lzw_pre_encoded_frame(&p)
                        .map_err(|e| gif_err(&self.target, e))?;
                }
            }
        }
        Ok(())
    }

    fn encode(&self, prev: Option<&RgbaImage>, cur: &RgbaImage, next: Option<&RgbaImage>, is_last: bool) -> Encoded {
        let turns_clear = |a: &RgbaImage, b: &RgbaImage| {
            a.pixels()
                .zip(b.pixels())
                .any(|(p, q)| p.0[3] >= ALPHA_CUT && q.0[3] < ALPHA_CUT)
        };
        let cleared_before = prev.is_some_and(|p| turns_clear(p, cur));
        let clear_after = match next {
            Some(n) => turns_clear(cur, n),
            None => is_last && self.clear_at_end,
        };
        let (w, h) = cur.dimensions();
        let whole = prev.is_none() || cleared_before || clear_after;
        let changed = |x: u32, y: u32| match prev {
            Some(p) if !whole => {
                let (a, b) = (p.get_pixel(x, y).0, cur.get_pixel(x, y).0);
                a != b && !(a[3] < ALPHA_CUT && b[3] < ALPHA_CUT)
            }
            _ => true,
        };
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        if whole {
            (x0, y0, x1, y1) = (0, 0, w, h);
        } else {
            for y in 0..h {
                for x in 0..w {
                    if changed(x, y) {
                        x0 = x0.min(x);
                        x1 = x1.max(x + 1);
                        y0 = y0.min(y);
                        y1 = y1.max(y + 1);
                    }
                }
            }
            if x1 <= x0 {
                return Encoded::Same;
            }
        }
        let (rw, rh) = (x1 - x0, y1 - y0);
        let mut rgb = Vec::with_capacity((rw * rh) as usize);
        for y in y0..y1 {
            for x in x0..x1 {
                let p = cur.get_pixel(x, y).0;
                rgb.push(Srgb::new(p[0], p[1], p[2]));
            }
        }
        let crop = ImageBuf::new(rw, rh, rgb).expect("crop size matches");
        let indexed = Pipeline::new()
            .quantize_method(self.palette.clone())
            .parallel(false)
            .input_image(crop.as_ref())
            .output_srgb8_indexed_image();
        let mut indices = indexed.into_parts().1;
        for (k, idx) in indices.iter_mut().enumerate() {
            let (x, y) = (x0 + k as u32 % rw, y0 + k as u32 / rw);
            if cur.get_pixel(x, y).0[3] < ALPHA_CUT || !changed(x, y) {
                *idx = TRANSPARENT;
            }
        }
        let mut f = Frame::from_indexed_pixels(rw as u16, rh as u16, indices, Some(TRANSPARENT));
        f.left = x0 as u16;
        f.top = y0 as u16;
        f.dispose = if clear_after {
            DisposalMethod::Background
        } else {
            DisposalMethod::Keep
        };
        f.make_lzw_pre_encoded();
        Encoded::Frame(Box::new(f))
    }
}

impl FrameSink for GifSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let mut all: Vec<RgbaImage> = self.carry.take().into_iter().chain(frames).collect();
        let carry = all.pop();
        // Encode every frame but the last (it waits for its successor).
        let n = all.len();
        let encoded: Vec<Encoded> = {
            let before = self.before.as_ref();
            (0..n)
                .into_par_iter()
                .map(|k| {
                    let prev = if k == 0 { before } else { Some(&all[k - 1]) };
                    let next = all.get(k + 1).or(carry.as_ref());
                    self.encode(prev, &all[k], next, false)
                })
                .collect()
        };
        for e in encoded {
            let i = self.next;
            self.next += 1;
            self.write(e, i)?;
        }
        if let Some(last) = all.pop() {
            self.before = Some(last);
        }
        self.carry = carry;
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<u64> {
        if let Some(last) = self.carry.take() {
            let e = self.encode(self.before.as_ref(), &last, None, self.next + 1 == self.total);
            let i = self.next;
            self.next += 1;
            self.write(e, i)?;
        }
        let mut enc = self.encoder.take().expect("finish once");
        if let Some(p) = self.pending.take() {
            enc.write_lzw_pre_encoded_frame(&p)
                .map_err(|e| gif_err(&self.target, e))?;
        }
        let file = enc.into_inner().map_err(|e| gif_err(&self.target, e))?;
        file.into_inner()
            .map_err(|e| Error::io(&self.target, "cannot write the GIF", e.into_error()))?
            .sync_all()
            .map_err(|e| Error::io(&self.target, "cannot write the GIF", e))?;
        std::fs::rename(&self.tmp, &self.target)
            .map_err(|e| Error::io(&self.target, "cannot move the output into place", e))?;
        Ok(std::fs::metadata(&self.target).map(|m| m.len()).unwrap_or(0))
    }
}

impl Drop for GifSink {
    fn drop(&mut self) {
        if self.encoder.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
