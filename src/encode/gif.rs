//! Animated GIF (gif crate) with one palette for the whole clip.
//!
//! - Palette: k-means in Oklab (quantette) over sample frames of the clip,
//!   255 colours; index 255 is transparent. Each frame is mapped to it
//!   through a memoised nearest-colour table with Floyd–Steinberg dithering
//!   at a quarter strength (`DIFFUSION`).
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
use quantette::{PaletteSize, Pipeline, QuantizeMethod};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, Ordering};

use super::{ClipInfo, Finished, FrameSink, gif_delays};
use crate::clip::Repeat;
use crate::encode::write as output;
use crate::error::{Error, Result};

/// Floyd–Steinberg error diffusion. Full diffusion costs a photo 0.3 dB and
/// a flat cartoon 8 dB PSNR (noise where the palette has the colour almost
/// exactly); a quarter keeps gradients from banding at nearly no cost
/// (measured on the sample face and scikit-image's astronaut, 255 colours).
const DIFFUSION: f32 = 0.25;

/// Maps colours to the clip palette: the exact nearest entry, memoised per
/// colour in a table of all 2^24 colours that fills as colours turn up
/// (shared by all frames and threads; an entry is a pure function of its
/// colour, so the order of filling changes nothing). Then Floyd–Steinberg
/// dithering through it. (quantette's own dithered mapping searched the
/// palette per pixel and took three quarters of a render; a 6-bit table
/// missed exact colours of flat cartoons.)
pub(crate) struct Mapper {
    palette: Vec<[u8; 3]>,
    /// The palette sorted by green, with each entry's index ([`nearest`]).
    by_green: Vec<([i32; 3], u8)>,
    memo: Box<[AtomicU8]>,
}

/// Each 8-bit value's bits spread three apart: the memo is indexed by
/// colour in Morton order (the bits of red, green and blue interleaved), so
/// that colours near each other in every channel share cache lines, as the
/// colours of neighbouring pixels do. Indexed by red × 2¹⁶ + green × 2⁸ +
/// blue instead, neighbouring pixels' colours fell on lines 256 or 65 536
/// entries apart, and waiting for them was most of the dithering's time.
const SPREAD: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut v = 0;
    while v < 256 {
        let mut bit = 0;
        while bit < 8 {
            t[v] |= ((v as u32 >> bit) & 1) << (3 * bit);
            bit += 1;
        }
        v += 1;
    }
    t
};

/// Marks an empty memo entry; an entry holds its palette index + 1 (255,
/// the transparent index, is never a colour's). Zero, so that the memo is
/// allocated zeroed: the system maps its pages only as colours turn up
/// instead of mien writing all 16 MiB (a flat drawing touches few of
/// them; a dithered photo, most).
const UNSET: u8 = 0;

impl Mapper {
    pub(crate) fn new(palette: Vec<[u8; 3]>) -> Mapper {
        let memo = bytemuck::zeroed_slice_box::<AtomicU8>(1 << 24);
        let mut by_green: Vec<([i32; 3], u8)> = palette
            .iter()
            .enumerate()
            .map(|(i, p)| (p.map(i32::from), i as u8))
            .collect();
        by_green.sort_by_key(|&(p, i)| (p[1], i));
        Mapper {
            palette,
            by_green,
            memo,
        }
    }

    fn lookup(&self, c: [i32; 3]) -> u8 {
        let c = c.map(|v| v.clamp(0, 255));
        let spread = |v: i32| SPREAD[v as usize] as usize;
        let slot = &self.memo[spread(c[0]) << 2 | spread(c[1]) << 1 | spread(c[2])];
        match slot.load(Ordering::Relaxed) {
            UNSET => {
                let i = nearest(&self.by_green, c);
                slot.store(i + 1, Ordering::Relaxed);
                i
            }
            i => i - 1,
        }
    }

    /// Palette indices for the rectangle (x, y, w, h) of `img`, dithered.
    /// Transparent pixels neither take nor pass on error.
    pub(crate) fn palette(&self) -> &[[u8; 3]] {
        &self.palette
    }

    pub(crate) fn dither(&self, img: &RgbaImage, rect: (u32, u32, u32, u32), changed: &[bool]) -> Vec<u8> {
        self.dither_masked(img, rect, DIFFUSION, Some(changed))
    }

    /// [`Self::dither`] with error diffusion `diffusion` (0: none), every
    /// pixel mapped.
    pub(crate) fn dither_by(&self, img: &RgbaImage, rect: (u32, u32, u32, u32), diffusion: f32) -> Vec<u8> {
        self.dither_masked(img, rect, diffusion, None)
    }

    /// Palette indices for the rectangle, dithered; where `changed` (one
    /// flag a pixel of the rectangle, row by row) is false the pixel is left transparent (what
    /// is on screen shows) and, like a transparent pixel, neither takes nor
    /// passes on error.
    fn dither_masked(
        &self,
        img: &RgbaImage,
        (x0, y0, w, h): (u32, u32, u32, u32),
        diffusion: f32,
        changed: Option<&[bool]>,
    ) -> Vec<u8> {
        let w_us = w as usize;
        let mut out = Vec::with_capacity(w_us * h as usize);
        let mut err = vec![[0.0f32; 3]; w_us + 2];
        let mut next = vec![[0.0f32; 3]; w_us + 2];
        let stride = img.width() as usize * 4;
        for y in 0..h as usize {
            let at = (y0 as usize + y) * stride + x0 as usize * 4;
            let row = &img.as_raw()[at..at + w_us * 4];
            let flags = changed.map(|c| &c[y * w_us..(y + 1) * w_us]);
            for (x, p) in row.chunks_exact(4).enumerate() {
                if p[3] < ALPHA_CUT || flags.is_some_and(|f| !f[x]) {
                    out.push(TRANSPARENT);
                    continue;
                }
                let want = [0, 1, 2].map(|k| p[k] as f32 + err[x + 1][k]);
                // + 0.5 and truncate: rounding (lookup clamps negatives to 0).
                let idx = self.lookup(want.map(|v| (v + 0.5) as i32));
                let got = self.palette[idx as usize];
                for k in 0..3 {
                    let e = (want[k] - got[k] as f32) * diffusion;
                    err[x + 2][k] += e * 7.0 / 16.0;
                    next[x][k] += e * 3.0 / 16.0;
                    next[x + 1][k] += e * 5.0 / 16.0;
                    next[x + 2][k] += e / 16.0;
                }
                out.push(idx);
            }
            std::mem::swap(&mut err, &mut next);
            next.iter_mut().for_each(|e| *e = [0.0; 3]);
        }
        out
    }
}

/// Squared distance between two colours, weighted 3:4:2 for R, G, B as the
/// eye weighs them.
fn distance(a: [i32; 3], b: [i32; 3]) -> i32 {
    let d = [0, 1, 2].map(|k| a[k] - b[k]);
    3 * d[0] * d[0] + 4 * d[1] * d[1] + 2 * d[2] * d[2]
}

/// The palette entry nearest to `c` (squared [`distance`], weighted 3:4:2 for
/// R, G, B as the eye weighs them; of equal ones, the lowest index), from
/// the palette sorted by green (`by_green`: colour, index): the search
/// starts at `c`'s green and walks outward both ways, and stops on a side
/// once green alone puts every further entry farther than the best yet.
/// Exact: the same entry a search of the whole palette finds.
fn nearest(by_green: &[([i32; 3], u8)], c: [i32; 3]) -> u8 {
    let dist = |p: [i32; 3]| distance(c, p);
    let start = by_green.partition_point(|&(p, _)| p[1] < c[1]);
    let mut best = (i32::MAX, u8::MAX);
    let (mut up, mut down) = (start, start);
    let (mut up_open, mut down_open) = (true, true);
    while up_open || down_open {
        if up_open {
            match by_green.get(up) {
                Some(&(p, i)) if 4 * (p[1] - c[1]).pow(2) <= best.0 => {
                    best = best.min((dist(p), i));
                    up += 1;
                }
                _ => up_open = false,
            }
        }
        if down_open {
            match down.checked_sub(1).map(|k| by_green[k]) {
                Some((p, i)) if 4 * (p[1] - c[1]).pow(2) <= best.0 => {
                    best = best.min((dist(p), i));
                    down -= 1;
                }
                _ => down_open = false,
            }
        }
    }
    best.1
}

/// A pixel's four bytes as one little-endian word (alpha on top).
#[inline(always)]
fn word(p: &[u8]) -> u32 {
    u32::from_le_bytes([p[0], p[1], p[2], p[3]])
}

/// Whether two pixels look the same: equal, or both transparent.
#[inline(always)]
fn same(a: &[u8], b: &[u8]) -> bool {
    // As one word each: comparing the 4-byte slices called memcmp per pixel.
    let (a, b) = (word(a), word(b));
    a == b || ((a >> 24) < ALPHA_CUT as u32 && (b >> 24) < ALPHA_CUT as u32)
}

/// The transparent index.
pub const TRANSPARENT: u8 = 255;
const ALPHA_CUT: u8 = 128;

fn gif_err(file: &Path, e: gif::EncodingError) -> Error {
    match e {
        gif::EncodingError::Io(io) => Error::write(file, io),
        other => Error::Encode {
            file: file.to_path_buf(),
            what: "cannot encode the GIF",
            source: Box::new(other),
        },
    }
}

/// A clip palette of up to 255 colours from the opaque pixels of `samples`:
/// k-means in Oklab (quantette), then, where that leaves slots free (it
/// starts from Wu's boxes, and a flat cartoon fills only a hundred or so),
/// the sample colours that the palette misses worst, weighted by how often
/// they occur, until 255.
pub fn clip_palette(samples: &[&RgbaImage]) -> Vec<[u8; 3]> {
    clip_palette_of(samples, 255)
}

/// [`clip_palette`] with at most `colours` colours (2 to 255): the lever a
/// byte budget pulls (fewer colours, smaller LZW and deflate streams).
pub fn clip_palette_of(samples: &[&RgbaImage], size: u16) -> Vec<[u8; 3]> {
    let colours: Vec<[u8; 3]> = samples.iter().flat_map(|img| opaque_colours(img)).collect();
    palette_of_colours(&colours, size)
}

/// The colours of `img`'s opaque pixels (those a GIF shows), in order: what
/// [`palette_of_colours`] takes. A renderer can turn each sample frame into
/// these as it is drawn and drop the frame.
pub fn opaque_colours(img: &RgbaImage) -> Vec<[u8; 3]> {
    img.pixels()
        .filter(|p| p.0[3] >= ALPHA_CUT)
        .map(|p| [p.0[0], p.0[1], p.0[2]])
        .collect()
}

/// [`clip_palette_of`] from the sample frames' [`opaque_colours`], in order.
pub fn palette_of_colours(colours: &[[u8; 3]], size: u16) -> Vec<[u8; 3]> {
    let wanted = size.clamp(2, 255);
    // The same bytes viewed as quantette's colour type (three u8s, no
    // padding), not a copy: this list is the palette's largest allocation.
    let colours: &[Srgb<u8>] = quantette::deps::palette::cast::from_array_slice(colours);
    if colours.is_empty() {
        return vec![[0, 0, 0]];
    }
    let size = PaletteSize::try_from(wanted).expect("2 to 255 is a palette size");
    let mut palette: Vec<[u8; 3]> = Pipeline::new()
        .palette_size(size)
        // Single-threaded (quantette's `threads` feature is off): its parallel
        // k-means depends on the thread count, and a render must not.
        .quantize_method(QuantizeMethod::kmeans())
        // Each distinct colour once, with its count: eight 512² samples
        // hold about 2 million pixels but far fewer colours (the background
        // repeats in all eight). Without it quantette held every pixel in
        // Oklab (25 MB, the GIF render's peak memory) and took twice as
        // long; the palette's quality is the same (40.129 dB on a 10 s
        // photo clip either way).
        .dedup(true)
        .input_slice(colours)
        .map(|p| p.output_srgb8_palette().into_vec())
        .unwrap_or_default()
        .into_iter()
        .map(|c| [c.red, c.green, c.blue])
        .collect();
    if palette.len() >= wanted as usize {
        return palette;
    }
    // Top up (k-means found fewer colours than wanted: a flat drawing), in a
    // fixed order (sorted colours) so the result is repeatable.
    let mut counts: std::collections::HashMap<[u8; 3], u32> = std::collections::HashMap::new();
    for c in colours {
        *counts.entry([c.red, c.green, c.blue]).or_default() += 1;
    }
    let mut uniq: Vec<([u8; 3], u32)> = counts.into_iter().collect();
    uniq.sort_unstable();
    let dist = |a: [u8; 3], b: [u8; 3]| distance(a.map(i32::from), b.map(i32::from)) as i64;
    let mut miss: Vec<i64> = uniq
        .iter()
        .map(|(c, _)| palette.iter().map(|p| dist(*c, *p)).min().unwrap_or(i64::MAX))
        .collect();
    while palette.len() < wanted as usize {
        let Some((k, score)) = uniq
            .iter()
            .zip(&miss)
            .map(|((_, n), m)| *n as i64 * m)
            .enumerate()
            .max_by_key(|&(k, s)| (s, std::cmp::Reverse(k)))
        else {
            break;
        };
        if score == 0 {
            break;
        }
        let c = uniq[k].0;
        palette.push(c);
        for (m, (u, _)) in miss.iter_mut().zip(&uniq) {
            *m = (*m).min(dist(*u, c));
        }
    }
    palette
}

/// Frames of the clip the palette is built from: eight spread evenly over
/// it, first and last included (a clip of fewer frames repeats some, which
/// weights them in the palette as often).
pub fn palette_frames(frames: usize) -> Vec<usize> {
    let last = frames.saturating_sub(1);
    (0..8).map(|k| k * last / 7).collect()
}

/// An encoded frame, or a note that it repeats the one before.
enum Encoded {
    Same,
    Frame(Box<Frame<'static>>),
}

pub struct GifSink {
    target: PathBuf,
    out: Option<output::Output>,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    mapper: Mapper,
    delays: Vec<u16>,
    /// Index of the next frame to encode.
    next: usize,
    /// The last frame pushed, not yet encoded (it needs its successor).
    carry: Option<RgbaImage>,
    /// The frame before `carry`, already encoded.
    before: Option<RgbaImage>,
    /// Whether `carry` turns a pixel of `before` transparent.
    carry_clears: bool,
    /// The clip has transparent pixels at all.
    has_alpha: bool,
    /// Encoded and waiting: an identical successor adds to its delay.
    pending: Option<Box<Frame<'static>>>,
    /// The clip loops and has transparent pixels: the last frame is stored
    /// whole and cleared, so the first draws onto an empty canvas.
    clear_at_end: bool,
    total: usize,
}

impl GifSink {
    /// A sink for a clip whose palette comes from `samples` (the frames
    /// [`palette_frames`] names) and whose transparency from `source`, the
    /// picture every frame is warped from.
    pub fn for_clip(target: &Path, clip: &ClipInfo, samples: &[RgbaImage], source: &RgbaImage) -> Result<GifSink> {
        let refs: Vec<&RgbaImage> = samples.iter().collect();
        let has_alpha = source.pixels().any(|p| p.0[3] < ALPHA_CUT);
        Self::create(target, clip, clip_palette(&refs), has_alpha)
    }

    /// [`Self::for_clip`] from the samples' [`opaque_colours`], in order
    /// (the frames themselves already dropped).
    pub fn for_colours(target: &Path, clip: &ClipInfo, colours: &[[u8; 3]], source: &RgbaImage) -> Result<GifSink> {
        let has_alpha = source.pixels().any(|p| p.0[3] < ALPHA_CUT);
        Self::create(target, clip, palette_of_colours(colours, 255), has_alpha)
    }

    /// `palette` from [`clip_palette`]; `has_alpha` whether the clip has
    /// transparent pixels.
    pub fn create(target: &Path, clip: &ClipInfo, palette: Vec<[u8; 3]>, has_alpha: bool) -> Result<GifSink> {
        let side = |v: u32| {
            u16::try_from(v).map_err(|_| {
                Error::limit(
                    crate::error::Place::new(target, ""),
                    format!("a {}×{} GIF", clip.width, clip.height),
                    "65535 pixels a side (the GIF format's)",
                    "",
                )
            })
        };
        let (w, h) = (side(clip.width)?, side(clip.height)?);
        let out = output::Output::create(target)?;
        let mut flat: Vec<u8> = palette.iter().flatten().copied().collect();
        flat.resize(256 * 3, 0);
        let mut encoder =
            gif::Encoder::new(BufWriter::new(out.writer()?), w, h, &flat).map_err(|e| gif_err(target, e))?;
        match clip.repeat {
            Repeat::Forever => encoder.set_repeat(gif::Repeat::Infinite),
            Repeat::Times(n) => encoder.set_repeat(gif::Repeat::Finite(n)),
            Repeat::Once => Ok(()),
        }
        .map_err(|e| gif_err(target, e))?;
        let mapper = Mapper::new(palette);
        Ok(GifSink {
            target: target.into(),
            out: Some(out),
            encoder: Some(encoder),
            mapper,
            delays: gif_delays(clip.frames, clip.fps),
            next: 0,
            carry: None,
            before: None,
            carry_clears: false,
            has_alpha,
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

    /// Whether some pixel opaque in `a` is transparent in `b` (then the
    /// frame showing `a` must be cleared before `b` draws).
    fn turns_clear(&self, a: &RgbaImage, b: &RgbaImage) -> bool {
        self.has_alpha
            && a.as_raw()
                .chunks_exact(4)
                .zip(b.as_raw().chunks_exact(4))
                .any(|(p, q)| p[3] >= ALPHA_CUT && q[3] < ALPHA_CUT)
    }

    /// Encodes `cur` after `prev`; `cleared_before`: the frame before is
    /// cleared to background (see [`Self::turns_clear`]), `clear_after`: this
    /// one must be.
    fn encode(&self, prev: Option<&RgbaImage>, cur: &RgbaImage, cleared_before: bool, clear_after: bool) -> Encoded {
        let (w, h) = cur.dimensions();
        let whole = prev.is_none() || cleared_before || clear_after;
        let (x0, y0, x1, y1) = match prev {
            Some(p) if !whole => match super::part::changed_rect_by(p, cur, |a, b| !same(a, b)) {
                Some((x, y, rw, rh)) => (x, y, x + rw, y + rh),
                None => return Encoded::Same,
            },
            _ => (0, 0, w, h),
        };
        // Which pixels of the rectangle changed (all, for a whole frame).
        let changed: Vec<bool> = match prev {
            Some(p) if !whole => {
                let mut changed = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
                for y in y0..y1 {
                    let span = (y * w + x0) as usize * 4..(y * w + x1) as usize * 4;
                    let (a, b) = (&p.as_raw()[span.clone()], &cur.as_raw()[span]);
                    changed.extend(a.chunks_exact(4).zip(b.chunks_exact(4)).map(|(a, b)| !same(a, b)));
                }
                changed
            }
            _ => vec![true; ((x1 - x0) * (y1 - y0)) as usize],
        };
        let (rw, rh) = (x1 - x0, y1 - y0);
        let indices = self.mapper.dither(cur, (x0, y0, rw, rh), &changed);
        // Every side and offset is at most the frame's, which `create`
        // checked fits a u16.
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
        let before = self.before.as_ref();
        let prev = |k: usize| if k == 0 { before } else { all.get(k - 1) };
        let frame = |k: usize| all.get(k).or(carry.as_ref()).expect("frame k ≤ n exists");
        // clears[k]: frame k turns some pixel of the one before transparent;
        // each pair is scanned once, for both frames' encoding.
        let clears: Vec<bool> = (0..=n)
            .into_par_iter()
            .map(|k| {
                if k == 0 {
                    self.carry_clears
                } else {
                    prev(k).is_some_and(|p| self.turns_clear(p, frame(k)))
                }
            })
            .collect();
        let encoded: Vec<Encoded> = (0..n)
            .into_par_iter()
            .map(|k| self.encode(prev(k), &all[k], clears[k], clears[k + 1]))
            .collect();
        for e in encoded {
            let i = self.next;
            self.next += 1;
            self.write(e, i)?;
        }
        self.carry_clears = clears[n];
        if let Some(last) = all.pop() {
            self.before = Some(last);
        }
        self.carry = carry;
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        if let Some(last) = self.carry.take() {
            let clear_after = self.next + 1 == self.total && self.clear_at_end;
            let e = self.encode(self.before.as_ref(), &last, self.carry_clears, clear_after);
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
            .map_err(|e| Error::write(&self.target, e.into_error()))?;
        // Dropped unfinished (an error or a stop), `out` removes its temporary.
        Ok(self.out.take().expect("finish once").commit()?.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole palette searched in order: the first of the nearest.
    fn brute(palette: &[[u8; 3]], c: [i32; 3]) -> u8 {
        let mut best = (i32::MAX, 0u8);
        for (i, p) in palette.iter().enumerate() {
            let dist = distance(c, p.map(i32::from));
            if dist < best.0 {
                best = (dist, i as u8);
            }
        }
        best.1
    }

    #[test]
    fn the_sorted_search_finds_what_the_whole_search_finds() {
        // A small LCG: palettes of 2 to 255 colours (some repeated, some
        // sharing a green) and colours all over the cube.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        for size in [2usize, 3, 16, 100, 255] {
            let mut palette: Vec<[u8; 3]> = (0..size)
                .map(|_| [next() as u8, (next() % 8 * 32) as u8, next() as u8])
                .collect();
            palette[size - 1] = palette[0];
            let m = Mapper::new(palette.clone());
            for _ in 0..20_000 {
                let c = [next() % 256, next() % 256, next() % 256].map(|v| v as i32);
                assert_eq!(nearest(&m.by_green, c), brute(&palette, c), "{size} colours, {c:?}");
            }
        }
    }

    #[test]
    fn every_colour_has_its_own_memo_entry_and_lookups_are_exact() {
        let mut seen = vec![false; 1 << 24];
        for &r in &SPREAD {
            for &g in &SPREAD {
                for &b in &SPREAD {
                    let k = (r as usize) << 2 | (g as usize) << 1 | b as usize;
                    assert!(!seen[k], "two colours share entry {k}");
                    seen[k] = true;
                }
            }
        }
        let palette = vec![[0, 0, 0], [250, 10, 10], [10, 240, 10], [30, 30, 230], [128, 128, 128]];
        let m = Mapper::new(palette.clone());
        for c in [
            [0, 0, 0],
            [255, 0, 0],
            [200, 200, 200],
            [12, 250, 3],
            [40, 20, 250],
            [128, 127, 129],
        ] {
            assert_eq!(m.lookup(c), brute(&palette, c), "{c:?}");
            assert_eq!(m.lookup(c), brute(&palette, c), "{c:?}, from the memo");
        }
    }

    #[test]
    fn pixels_that_did_not_change_stay_transparent_and_pass_no_error() {
        let palette = vec![[0, 0, 0], [255, 255, 255]];
        let m = Mapper::new(palette);
        // Mid grey: dithered, it alternates black and white.
        let img = RgbaImage::from_pixel(8, 2, image::Rgba([128, 128, 128, 255]));
        let all = m.dither_by(&img, (0, 0, 8, 2), 1.0);
        assert!(all.contains(&0) && all.contains(&1), "{all:?}");
        let mut changed = vec![true; 16];
        for k in [1, 2, 9] {
            changed[k] = false;
        }
        let masked = m.dither_masked(&img, (0, 0, 8, 2), 1.0, Some(&changed));
        for (k, (&a, &c)) in masked.iter().zip(&changed).enumerate() {
            assert_eq!(a == TRANSPARENT, !c, "pixel {k}: {masked:?}");
        }
        // No error crosses the unchanged pixels: the pixel after them starts
        // afresh, as the row's first does.
        assert_eq!(masked[3], masked[0]);
        // All changed: the same as mapping every pixel.
        assert_eq!(m.dither_masked(&img, (0, 0, 8, 2), 1.0, Some(&[true; 16])), all);
    }
}
