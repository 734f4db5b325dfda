//! Animated GIF (gif crate) with one palette for the whole clip.
//!
//! - Palette: k-means in Oklab (quantette) over sample frames of the clip,
//!   255 colours; index 255 is transparent. Each frame is mapped to it
//!   through a memoised nearest-colour table with Floyd–Steinberg dithering
//!   at a quarter strength (`DIFFUSION`), two rows at a time (the bytes of
//!   one row at a time, faster).
//! - Only the changed rectangle of a frame is stored; inside it, pixels that
//!   did not move more than [`DRIFT`] from the colour last stored there are
//!   transparent ("keep what is there"), which both stops dither flicker and
//!   compresses well. A frame where nothing moved that far is not stored:
//!   its delay is added to the one before's.
//! - Transparency from the image's alpha (alpha < 128 is transparent). A GIF
//!   frame cannot make a pixel transparent: when pixels turn transparent
//!   (a chin rising over a cut-out's empty background), their box is
//!   cleared after the frame before shows, by a short trailing frame, and
//!   the next frame draws that box anew (`plan_step`).
//! - Delays rounded so the running total stays exact ([`super::gif_delays`]);
//!   LZW compression ([`super::lzw`]) runs in parallel, frames are written
//!   in order.

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use gif::{DisposalMethod, Frame};
use image::RgbaImage;
use quantette::deps::palette::Srgb;
use quantette::{PaletteSize, Pipeline, QuantizeMethod};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, Ordering};

use super::part::Rect;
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
    memo: Box<[AtomicU8; MEMO]>,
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

/// The memo's entries: one for each colour.
const MEMO: usize = 1 << 24;

/// Rows dithered at once: two overlap their chains of work fully (three
/// or four were slower, with more to hold than there are registers).
const BAND: usize = 2;

impl Mapper {
    pub(crate) fn new(palette: Vec<[u8; 3]>) -> Mapper {
        let memo = bytemuck::allocation::zeroed_box::<[AtomicU8; MEMO]>();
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

    /// The palette index for a colour (channels in 0–255).
    #[cfg(test)]
    fn lookup(&self, c: [i32; 3]) -> u8 {
        self.lookup_packed((c[0] | c[1] << 8 | c[2] << 16) as u32) - 1
    }

    /// The clip palette.
    pub(crate) fn palette(&self) -> &[[u8; 3]] {
        &self.palette
    }

    /// Palette indices for the rectangle (x, y, w, h) of `img`, dithered,
    /// where `changed` ([`Self::dither_masked`]).
    pub(crate) fn dither(&self, img: &RgbaImage, rect: (u32, u32, u32, u32), changed: &[bool]) -> Vec<u8> {
        self.dither_masked(img, rect, DIFFUSION, Some(changed))
    }

    /// [`Self::dither`] with error diffusion `diffusion` (0: none), every
    /// pixel mapped.
    pub(crate) fn dither_by(&self, img: &RgbaImage, rect: (u32, u32, u32, u32), diffusion: f32) -> Vec<u8> {
        self.dither_masked(img, rect, diffusion, None)
    }

    /// Palette indices for the rectangle, dithered; where `changed` (one
    /// flag a pixel of the rectangle, row by row) is false the pixel is
    /// left transparent (what is on screen shows) and, like a transparent
    /// pixel, neither takes nor passes on error.
    ///
    /// Rows go [`BAND`] at a time, each a pixel behind the one above, so
    /// that their pixels' chains of work (add the error, round, look up,
    /// subtract the entry: one pixel's error is the next one's input)
    /// overlap; the errors for the row below stay in registers until they
    /// are final, and a row takes the one above's as it is made.
    fn dither_masked(
        &self,
        img: &RgbaImage,
        (x0, y0, w, h): (u32, u32, u32, u32),
        diffusion: f32,
        changed: Option<&[bool]>,
    ) -> Vec<u8> {
        use wide::f32x4;
        let w_us = w as usize;
        let mut out = vec![TRANSPARENT; w_us * h as usize];
        if w_us == 0 {
            return out;
        }
        // The error each pixel of a band's first row takes from the row
        // above it, and what its last row passes to the next band.
        let mut up: Vec<f32x4> = vec![f32x4::ZERO; w_us];
        let mut below: Vec<f32x4> = vec![f32x4::ZERO; w_us];
        // Entry i + 1 is palette entry i: indexed by a memo slot's value.
        // Each channel holds the half that rounds ([`halved`]).
        let mut colours = [f32x4::ZERO; 256];
        for (c, p) in colours[1..].iter_mut().zip(&self.palette) {
            *c = halved([p[0], p[1], p[2], 0]);
        }
        let all = vec![true; w_us];
        let stride = img.width() as usize * 4;
        let row = |y: usize| {
            let at = (y0 as usize + y) * stride + x0 as usize * 4;
            let px: &[[u8; 4]] = bytemuck::cast_slice(&img.as_raw()[at..at + w_us * 4]);
            let flags = changed.map_or(&all[..], |c| &c[y * w_us..(y + 1) * w_us]);
            (px, flags)
        };
        // The error passed right is (want - got) × diffusion × 7/16 in one
        // multiplication: the same float as two when diffusion is a power
        // of two (or 0), as every caller's is.
        assert!(
            diffusion == 0.0 || (diffusion.is_normal() && diffusion.to_bits() & 0x007f_ffff == 0),
            "diffusion {diffusion} is not 0 or a power of two"
        );
        let k = Weights {
            diffusion: f32x4::splat(diffusion),
            right: f32x4::splat(diffusion * (7.0 / 16.0)),
            down_left: f32x4::splat(3.0 / 16.0),
            down: f32x4::splat(5.0 / 16.0),
            down_right: f32x4::splat(1.0 / 16.0),
        };
        for (y, band) in (0..).step_by(BAND).zip(out.chunks_mut(BAND * w_us)) {
            let full = band.len() == BAND * w_us;
            let mut outs = band.chunks_mut(w_us);
            let mut next = |j: usize| (row(y + j), outs.next().expect("a row of the band"));
            if full {
                self.band::<BAND>(&k, &colours, std::array::from_fn(&mut next), &up, &mut below);
            } else {
                // The last row of an odd height.
                self.band::<1>(&k, &colours, [next(0)], &up, &mut below);
            }
            std::mem::swap(&mut up, &mut below);
        }
        out
    }

    /// Dithers N rows at once (their pixels, flags and indices), each a
    /// pixel behind the one above it: row j's pixel x takes the error row
    /// j − 1 finished for it when that row did pixel x + 1. `up` is the
    /// error the first row takes from above; `below` gets what the last
    /// row passes down.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn band<const N: usize>(
        &self,
        k: &Weights,
        colours: &[wide::f32x4; 256],
        rows: [((&[[u8; 4]], &[bool]), &mut [u8]); N],
        up: &[wide::f32x4],
        below: &mut [wide::f32x4],
    ) {
        let w = up.len();
        let mut state = [Row::default(); N];
        let px: [&[[u8; 4]]; N] = std::array::from_fn(|j| rows[j].0.0);
        let fl: [&[bool]; N] = std::array::from_fn(|j| rows[j].0.1);
        let mut outs: [&mut [u8]; N] = rows.map(|r| r.1);
        let band = Band { px, fl, up, k, colours };
        let lead = (N - 1).min(w);
        for x in 0..lead {
            self.step::<N, true>(&band, &mut outs, &mut state, x, below);
        }
        if lead < w {
            self.middle(&band, &mut outs, &mut state, lead, below);
        }
        for x in w.max(lead)..w + N {
            self.step::<N, true>(&band, &mut outs, &mut state, x, below);
        }
    }

    /// Steps `lead` (N − 1) to the row's end, where every row's pixel is in
    /// it. The rows' sums are held in locals here, not in the caller's
    /// state, so that they stay in registers from one pixel to the next
    /// (in memory, each pixel's chain of work waited on a store and its
    /// load).
    #[inline(always)]
    fn middle<const N: usize>(
        &self,
        band: &Band<'_, N>,
        outs: &mut [&mut [u8]; N],
        state: &mut [Row; N],
        lead: usize,
        below: &mut [wide::f32x4],
    ) {
        let w = band.up.len();
        assert!(lead >= N - 1 && below.len() == w, "a band's middle and its rows");
        for ((px, fl), out) in band.px.iter().zip(&band.fl).zip(outs.iter()) {
            assert!(px.len() == w && fl.len() == w && out.len() == w, "a band's rows");
        }
        let mut s = *state;
        // Whether every row's pixel of step x is one the frame keeps
        // (stored transparent, taking and passing no error).
        let kept = |x: usize| (0..N).all(|j| !band.fl[j][x - j]);
        let mut x = lead;
        while x < w {
            if x + 2 < w && kept(x) && kept(x + 1) && kept(x + 2) {
                // A stretch of kept pixels: after two of them no row holds
                // any error, so each step after writes only a zero below
                // (the last row's, for its pixel to the left) and leaves
                // every index transparent, as it already is. The same
                // floats as stepping through, zeros and all.
                let mut end = x + 3;
                while end < w && kept(end) {
                    end += 1;
                }
                self.step::<N, false>(band, outs, &mut s, x, below);
                self.step::<N, false>(band, outs, &mut s, x + 1, below);
                // (As bytes: a memset.)
                bytemuck::cast_slice_mut::<wide::f32x4, u8>(&mut below[x + 2 - N..end - N]).fill(0);
                x = end;
                continue;
            }
            self.step::<N, false>(band, outs, &mut s, x, below);
            x += 1;
        }
        *state = s;
    }

    /// Step x of a band: row j does pixel x − j. With `EDGE` the step may
    /// reach past either end of a row (the band's first and last steps);
    /// without, every row's pixel is in it ([`Self::middle`]), and the
    /// checks compile away.
    #[inline(always)]
    fn step<const N: usize, const EDGE: bool>(
        &self,
        band: &Band<'_, N>,
        outs: &mut [&mut [u8]; N],
        state: &mut [Row; N],
        x: usize,
        below: &mut [wide::f32x4],
    ) {
        let w = band.up.len();
        let mut above = wide::f32x4::ZERO;
        for j in 0..N {
            let Some(at) = x.checked_sub(j) else { break };
            let r = &mut state[j];
            let given = match (j, EDGE) {
                (0, true) => band.up.get(at).copied().unwrap_or_default(),
                (0, false) => band.up[at],
                _ => above,
            };
            if EDGE && at >= w {
                // Past the row's end: what it passes down under its last
                // pixel is final.
                above = r.left;
                if j == N - 1 {
                    below[w - 1] = above;
                }
                continue;
            }
            let (i, done) = self.pixel(band.k, band.colours, band.px[j][at], band.fl[j][at], given, r);
            outs[j][at] = i;
            above = done;
            if j == N - 1 && at >= 1 {
                below[at - 1] = done;
            }
        }
    }

    /// One pixel `p` of a row: its index, and the error of the row below
    /// at the pixel to its left, now final. `above` is the error it takes
    /// from the rows above.
    #[inline(always)]
    fn pixel(
        &self,
        k: &Weights,
        colours: &[wide::f32x4; 256],
        p: [u8; 4],
        f: bool,
        above: wide::f32x4,
        r: &mut Row,
    ) -> (u8, wide::f32x4) {
        use wide::f32x4;
        if p[3] < ALPHA_CUT || !f {
            // No error taken or passed: the sums below with a zero error,
            // the same floats but for the sign of a zero (which no sum
            // with a pixel's channel sees).
            r.carry = f32x4::ZERO;
            let done = r.left;
            r.left = r.under;
            r.under = f32x4::ZERO;
            return (TRANSPARENT, done);
        }
        // The colour wanted, + 0.5 a channel: the error from above is
        // added first, as it is known a step before the error from the
        // left, which ends the chain of work from one pixel to the next
        // (round, look up, subtract: each addition in it costs the whole
        // band its latency).
        let want = (halved(p) + above) + r.carry;
        let slot = self.lookup_packed(truncated_bytes(want));
        let diff = want - colours[slot as usize];
        r.carry = diff * k.right;
        let e = diff * k.diffusion;
        let done = r.left + e * k.down_left;
        r.left = r.under + e * k.down;
        r.under = e * k.down_right;
        (slot.wrapping_sub(1), done)
    }

    /// The memo's entry for a colour given as red | green << 8 | blue << 16
    /// (the top byte ignored).
    #[inline(always)]
    fn memo_at(c: u32) -> usize {
        let spread = |v: u32| SPREAD[(v & 0xff) as usize] as usize;
        (spread(c) << 2 | spread(c >> 8) << 1 | spread(c >> 16)) & (MEMO - 1)
    }

    /// The palette index for a colour given as red | green << 8 | blue << 16
    /// (the top byte ignored).
    #[inline(always)]
    fn lookup_packed(&self, c: u32) -> u8 {
        let slot = &self.memo[Self::memo_at(c)];
        match slot.load(Ordering::Relaxed) {
            UNSET => self.fill(slot, c),
            i => i,
        }
    }

    /// A memo entry filled: the colour's nearest entry, searched. Out of
    /// line and cold, so that the dither's loop keeps its sums in
    /// registers (a call there made the compiler keep them in memory, for
    /// a search a photo's clip makes for a few percent of its pixels).
    #[cold]
    #[inline(never)]
    fn fill(&self, slot: &AtomicU8, c: u32) -> u8 {
        let i = nearest(&self.by_green, [0, 8, 16].map(|s| (c >> s & 0xff) as i32));
        slot.store(i + 1, Ordering::Relaxed);
        i + 1
    }
}

/// A pixel's channels as floats, each + 0.5 (the fourth lane 0): what
/// rounding a channel adds, added once to the pixel and to each palette
/// colour (whose difference it leaves as it was) rather than to every
/// colour wanted, so that truncating rounds ([`truncated_bytes`]).
#[inline(always)]
fn halved(p: [u8; 4]) -> wide::f32x4 {
    wide::f32x4::from([p[0] as f32 + 0.5, p[1] as f32 + 0.5, p[2] as f32 + 0.5, 0.0])
}

/// The first three lanes truncated toward zero and clamped to 0–255,
/// packed as red | green << 8 | blue << 16 (the top byte is the fourth
/// lane's): a channel + 0.5 ([`halved`]) rounded. On x86-64 the packing
/// with saturation ([`crate::lanes::saturated_bytes`]) does the clamping.
#[inline(always)]
fn truncated_bytes(v: wide::f32x4) -> u32 {
    crate::lanes::saturated_bytes(v.fast_trunc_int())
}

/// The weights of Floyd–Steinberg's error diffusion, at `diffusion`.
struct Weights {
    diffusion: wide::f32x4,
    right: wide::f32x4,
    down_left: wide::f32x4,
    down: wide::f32x4,
    down_right: wide::f32x4,
}

/// The errors a row passes on while it is dithered: to the next pixel, and
/// (partly summed) to the row below under the last pixel and to its right.
/// Each sum for the row below is added up in the order the rows' arrays
/// once added it (the pixel to the left's share first); it starts from its
/// first share rather than from 0 plus it, the same float but for the sign
/// of a zero, which no rounding of a channel sees.
#[derive(Default, Clone, Copy)]
struct Row {
    carry: wide::f32x4,
    left: wide::f32x4,
    under: wide::f32x4,
}

/// A band's rows as [`Mapper::band`] reads them: each row's pixels and
/// flags, the error its first row takes from above, and the weights and
/// palette colours every step uses.
struct Band<'a, const N: usize> {
    px: [&'a [[u8; 4]]; N],
    fl: [&'a [bool]; N],
    up: &'a [wide::f32x4],
    k: &'a Weights,
    colours: &'a [wide::f32x4; 256],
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

/// Levels (0–255) a stored pixel's channel may drift from the colour last
/// stored for it before it is stored again. A frame stores the pixels that
/// moved further from what the screen shows (or that turned transparent or
/// opaque); the others stay transparent, showing what is there. Compared
/// with the frame before instead, a slow change of a level a frame would
/// never be stored. Most of a photo clip's changed pixels change by a level
/// or two as the mesh eases: 36 300 a frame changed at all on a 20 s
/// 512² clip, 15 500 by more than two levels. Those few levels are under
/// the palette's own error (its 255 colours and the dither): mapping and
/// compressing them was most of a GIF render's CPU, for no visible change.
pub const DRIFT: u8 = 2;

/// Whether a pixel `cur` must be stored over `shown`, the colour last
/// stored there (both read as little-endian `u32`s: alpha is the top byte,
/// and an alpha under [`ALPHA_CUT`] is one whose top bit is clear): some
/// channel is more than [`DRIFT`] away, or it turned transparent or
/// opaque; never when both are transparent. Branch-free, so that the
/// compiler compares a row's pixels several at a time.
#[inline(always)]
fn moved(shown: u32, cur: u32) -> bool {
    const _: () = assert!(ALPHA_CUT == 128, "transparent means the top bit clear");
    let far = |s: u32| ((shown >> s) as u8).abs_diff((cur >> s) as u8) > DRIFT;
    let flipped = (shown ^ cur) >> 31 != 0;
    (far(0) | far(8) | far(16) | far(24) | flipped) & ((shown | cur) >> 31 != 0)
}

/// A lane mask's four bits ([`wide::u32x4::to_bitmask`]) as four flags.
const FLAGS: [[bool; 4]; 16] = {
    let mut t = [[false; 4]; 16];
    let mut m = 0;
    while m < 16 {
        let mut lane = 0;
        while lane < 4 {
            t[m][lane] = m >> lane & 1 != 0;
            lane += 1;
        }
        m += 1;
    }
    t
};

/// [`moved`] for four pixels at once (their `u32`s): all ones in a lane
/// that moved, else zeros.
#[inline(always)]
fn moved4(shown: wide::u32x4, cur: wide::u32x4) -> wide::u32x4 {
    use wide::{u8x16, u32x4};
    let (s, c): (u8x16, u8x16) = (bytemuck::cast(shown), bytemuck::cast(cur));
    // Each byte's distance, less the drift: not zero where it is further.
    let far: u32x4 = bytemuck::cast((s.saturating_sub(c) | c.saturating_sub(s)).saturating_sub(u8x16::splat(DRIFT)));
    let top = u32x4::splat(1 << 31);
    let any = far | ((shown ^ cur) & top);
    !any.simd_eq(u32x4::ZERO) & ((shown | cur) & top).simd_eq(top)
}

/// Whether any pixel of `img` is transparent (alpha under the cut a GIF
/// makes): then the clip needs the transparent index and clearing frames.
pub fn has_transparency(img: &RgbaImage) -> bool {
    img.pixels().any(|p| p.0[3] < ALPHA_CUT)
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

pub struct GifSink {
    target: PathBuf,
    out: Option<output::Output>,
    encoder: Option<gif::Encoder<BufWriter<output::Streaming>>>,
    mapper: Mapper,
    delays: Vec<u16>,
    /// Index of the next frame to encode.
    next: usize,
    /// The last frame pushed, not yet encoded (it needs its successor).
    carry: Option<(RgbaImage, Option<Rect>)>,
    /// Each pixel's colour as last stored (None before the first frame):
    /// what the screen shows, but for the palette's error ([`moved`]).
    shown: Option<RgbaImage>,
    /// Frames encoded and no longer needed ([`FrameSink::spent`]).
    spent: super::Spent,
    /// The box cleared after the last frame encoded showed, which `carry` redraws
    /// ([`plan_step`]).
    cleared: Option<Rect>,
    /// Whether a frame may end in a short one that clears ([`plan_step`]).
    split: bool,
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
        let has_alpha = has_transparency(source);
        Self::create(target, clip, clip_palette(&refs), has_alpha)
    }

    /// [`Self::for_clip`] from the samples' [`opaque_colours`], in order
    /// (the frames themselves already dropped).
    pub fn for_colours(target: &Path, clip: &ClipInfo, colours: &[[u8; 3]], source: &RgbaImage) -> Result<GifSink> {
        let has_alpha = has_transparency(source);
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
            gif::Encoder::new(BufWriter::new(out.streaming_writer()?), w, h, &flat).map_err(|e| gif_err(target, e))?;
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
            shown: None,
            spent: Default::default(),
            cleared: None,
            split: true,
            has_alpha,
            pending: None,
            clear_at_end: has_alpha && clip.repeat != Repeat::Once,
            total: clip.frames,
        })
    }

    /// The bounding box of the pixels opaque in `a` and transparent in `b`
    /// (looked for in `within`, where `b` differs from `a`): the frame
    /// showing `a` must have them cleared before `b` draws, since `b`
    /// cannot clear them ([`plan_step`]).
    fn turned_clear(&self, a: &RgbaImage, b: &RgbaImage, within: Option<Rect>) -> Option<Rect> {
        if !self.has_alpha {
            return None;
        }
        super::part::span_box(a, b, within?, turning_clear)
    }

    /// Queues frame `index` (None: it repeats the one before, whose delay
    /// grows by its own); after it, for [`After::Trailing`], the frame that
    /// clears its box, which takes [`TRAILING`] of the delay.
    fn write(&mut self, e: Option<Box<Frame<'static>>>, after: After, index: usize) -> Result<()> {
        let delay = self.delays.get(index).copied().unwrap_or(4);
        let Some(mut f) = e else {
            if let Some(p) = self.pending.as_mut() {
                p.delay = p.delay.saturating_add(delay);
            }
            return Ok(());
        };
        f.delay = delay;
        if let After::Trailing((x, y, w, h)) = after {
            f.delay = delay - TRAILING;
            self.queue(f)?;
            // Nothing drawn (every pixel transparent), then cleared.
            let mut c = Frame::from_indexed_pixels(
                w as u16,
                h as u16,
                vec![TRANSPARENT; (w * h) as usize],
                Some(TRANSPARENT),
            );
            (c.left, c.top, c.delay, c.dispose) = (x as u16, y as u16, TRAILING, DisposalMethod::Background);
            c.buffer = super::lzw::encode(&c.buffer).into();
            f = Box::new(c);
        }
        self.queue(f)
    }

    /// Writes the frame pending and keeps `f` in its place (its delay may
    /// still grow).
    fn queue(&mut self, f: Box<Frame<'static>>) -> Result<()> {
        if let Some(p) = self.pending.replace(f) {
            let enc = self.encoder.as_mut().expect("write before finish");
            enc.write_lzw_pre_encoded_frame(&p)
                .map_err(|e| gif_err(&self.target, e))?;
        }
        Ok(())
    }

    /// Stores only rendered frames: pixels turning transparent are cleared
    /// by disposing the frame before, never by a short frame of its own
    /// (see `plan_step`). For a platform that holds a GIF to a frame rate (the
    /// stored frames can be larger).
    pub fn frames_as_rendered(mut self) -> GifSink {
        self.split = false;
        self
    }

    /// Whether frame `index` lasts long enough to give [`TRAILING`] to a
    /// clearing frame and keep as much itself (browsers show a delay under 2
    /// hundredths as 10).
    fn long(&self, index: usize) -> bool {
        self.split && self.delays.get(index).is_some_and(|&d| d >= 2 * TRAILING)
    }

    /// Encodes `cur` as its [`Step`] says (None: it repeats the frame
    /// before): its rectangle, the pixels `stored` names drawn and the rest
    /// transparent; disposed after showing for [`After::Dispose`].
    fn encode(&self, cur: &RgbaImage, stored: &Stored, step: Step) -> Option<Box<Frame<'static>>> {
        let rect = step.rect?;
        let clear_after = step.after == After::Dispose;
        let (x0, y0, rw, rh) = rect;
        let mut changed = vec![false; (rw * rh) as usize];
        if let Some((sx, sy, sw, sh)) = stored.region {
            // The rectangle holds what is stored, and may reach past it (a
            // box to be cleared after it shows).
            let (lo, hi) = (sx.max(x0), (sx + sw).min(x0 + rw));
            for y in sy.max(y0)..(sy + sh).min(y0 + rh) {
                let from = ((y - sy) * sw + lo - sx) as usize;
                let to = ((y - y0) * rw + lo - x0) as usize;
                let n = hi.saturating_sub(lo) as usize;
                changed[to..to + n].copy_from_slice(&stored.flags[from..from + n]);
            }
        }
        let indices = self.mapper.dither(cur, rect, &changed);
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
        f.buffer = super::lzw::encode(&f.buffer).into();
        Some(Box::new(f))
    }
}

/// Which pixels of `cur` are stored ([`moved`] from `shown`, what shows,
/// or in the box `cleared` after the frame before showed, where the canvas
/// is empty and every pixel is drawn anew), looked for only in `within`
/// (where `cur` differs from the frame before; None: nowhere) and
/// `cleared`; what shows becomes `cur` there. Also returns the bounding
/// box of the pixels that moved (None: none did). The first frame is
/// stored whole. Rows are compared in parallel: a pixel's comparisons
/// depend only on its own earlier ones.
fn store(
    shown: &mut Option<RgbaImage>,
    cur: &RgbaImage,
    within: Option<Rect>,
    cleared: Option<Rect>,
) -> (Stored, Option<Rect>) {
    let (w, h) = cur.dimensions();
    let Some(screen) = shown.as_mut().filter(|s| s.dimensions() == (w, h)) else {
        *shown = Some(cur.clone());
        let whole = (0, 0, w, h);
        let flags = vec![true; (w * h) as usize];
        return (
            Stored {
                region: Some(whole),
                flags,
            },
            Some(whole),
        );
    };
    let Some(region) = union(within, cleared) else {
        return (
            Stored {
                region: None,
                flags: Vec::new(),
            },
            None,
        );
    };
    let (rx, ry, rw, rh) = region;
    let mut flags = vec![false; (rw * rh) as usize];
    let stride = w as usize * 4;
    let span = (rx as usize * 4)..((rx + rw) as usize * 4);
    let rows = ry as usize * stride..(ry + rh) as usize * stride;
    // Each row's first and one past its last moved pixel, if any.
    let moved_in: Vec<Option<(u32, u32)>> = screen.as_mut()[rows.clone()]
        .par_chunks_mut(stride)
        .zip(cur.as_raw()[rows].par_chunks(stride))
        .zip(flags.par_chunks_mut(rw as usize))
        .enumerate()
        .with_min_len(8)
        .map(|(j, ((s, c), f))| {
            let (s, c) = (&mut s[span.clone()], &c[span.clone()]);
            // Nothing moved outside the pixels that differ from what
            // shows (compared as bytes, quickly).
            let span = differing(s, c).and_then(|(lo, hi)| {
                let (a, b) = compare_row(&mut s[lo * 4..hi * 4], &c[lo * 4..hi * 4], &mut f[lo..hi])?;
                Some((a + lo as u32, b + lo as u32))
            });
            let s: &mut [[u8; 4]] = bytemuck::cast_slice_mut(s);
            let c: &[[u8; 4]] = bytemuck::cast_slice(c);
            if let Some((cx, cy, cw, ch)) = cleared
                && (cy..cy + ch).contains(&(ry + j as u32))
            {
                let (lo, hi) = ((cx - rx) as usize, (cx + cw - rx) as usize);
                f[lo..hi].fill(true);
                s[lo..hi].copy_from_slice(&c[lo..hi]);
            }
            span
        })
        .collect();
    let mut bound: Option<Rect> = None;
    for (j, m) in moved_in.into_iter().enumerate() {
        if let Some((a, b)) = m {
            bound = union(bound, Some((rx + a, ry + j as u32, b - a, 1)));
        }
    }
    (
        Stored {
            region: Some(region),
            flags,
        },
        bound,
    )
}

/// The pixels of a row (as bytes) from the first where `s` and `c` differ
/// to one past the last (None: they are the same), found four pixels (one
/// vector comparison) at a time.
fn differing(s: &[u8], c: &[u8]) -> Option<(usize, usize)> {
    span_where(s, c, |a, b| !a.simd_eq(b).to_bitmask() & 0xffff, |p, q| p != q)
}

/// The pixels of a row (as bytes) from the first opaque in `a` and
/// transparent in `b` to one past the last (None: there are none): alpha's
/// top bit (the cut, 128) set in `a` and clear in `b`.
fn turning_clear(a: &[u8], b: &[u8]) -> Option<(usize, usize)> {
    const _: () = assert!(ALPHA_CUT == 128, "the top bit of alpha is the cut");
    span_where(
        a,
        b,
        |p, q| (p & !q).to_bitmask() & 0x8888,
        |p, q| p[3] >= ALPHA_CUT && q[3] < ALPHA_CUT,
    )
}

/// The pixels of a row from the first where `pixel` holds (of `a`'s and
/// `b`'s) to one past the last, four at a time: `quad` gives bit 4i + j set
/// (some j) where `pixel` holds for pixel i of the four, and `pixel` does
/// the last few.
fn span_where(
    a: &[u8],
    b: &[u8],
    quad: impl Fn(wide::u8x16, wide::u8x16) -> u32,
    pixel: impl Fn(&[u8], &[u8]) -> bool,
) -> Option<(usize, usize)> {
    let n = a.len() / 4;
    let quads = n / 4;
    let load = |p: &[u8], k: usize| bytemuck::pod_read_unaligned::<wide::u8x16>(&p[k * 16..k * 16 + 16]);
    let bits = |k: usize| quad(load(a, k), load(b, k));
    let one = |x: &usize| pixel(&a[x * 4..x * 4 + 4], &b[x * 4..x * 4 + 4]);
    let first = (0..quads).find_map(|k| {
        let m = bits(k);
        (m != 0).then(|| k * 4 + m.trailing_zeros() as usize / 4)
    });
    let first = match first {
        Some(x) => x,
        None => (quads * 4..n).find(one)?,
    };
    let last = (quads * 4..n).rev().find(one).unwrap_or_else(|| {
        (first / 4..quads)
            .rev()
            .find_map(|k| {
                let m = bits(k);
                (m != 0).then(|| k * 4 + (31 - m.leading_zeros()) as usize / 4)
            })
            .expect("the first is in a quad")
    });
    Some((first, last + 1))
}

/// [`store`] in one row: `s` what shows, `c` the frame (as bytes), `f` the
/// flags, set where a pixel moved (and what shows becomes the frame's
/// there). Returns the first and one past the last pixel that moved.
fn compare_row(s: &mut [u8], c: &[u8], f: &mut [bool]) -> Option<(u32, u32)> {
    // The first and one past the last pixel that moved.
    let mut span: Option<(u32, u32)> = None;
    let mut note = |x: u32| span = Some(span.map_or((x, x + 1), |(a, _)| (a, x + 1)));
    let quads = s
        .chunks_exact_mut(16)
        .zip(c.chunks_exact(16))
        .zip(f.chunks_exact_mut(4));
    for (q, ((s, c), f)) in quads.enumerate() {
        let (was, now) = (bytemuck::pod_read_unaligned(s), bytemuck::pod_read_unaligned(c));
        let m = moved4(was, now);
        s.copy_from_slice(bytemuck::bytes_of(&m.bitselect(now, was)));
        let bits = m.to_bitmask();
        f.copy_from_slice(&FLAGS[bits as usize]);
        if bits != 0 {
            let x = q as u32 * 4;
            // (The first keeps a span's start, the second sets its end.)
            note(x + bits.trailing_zeros());
            note(x + 31 - bits.leading_zeros());
        }
    }
    let done = f.len() / 4 * 4;
    for (x, ((s, c), f)) in s[done * 4..]
        .chunks_exact_mut(4)
        .zip(c[done * 4..].chunks_exact(4))
        .zip(&mut f[done..])
        .enumerate()
    {
        let word = |p: &[u8]| u32::from_le_bytes([p[0], p[1], p[2], p[3]]);
        *f = moved(word(s), word(c));
        if *f {
            s.copy_from_slice(c);
            note((done + x) as u32);
        }
    }
    span
}

/// Which pixels of a frame are stored ([`store`]): those of
/// `region` whose flag (one a pixel, row by row) is set; none outside it.
struct Stored {
    region: Option<Rect>,
    flags: Vec<bool>,
}

/// The smallest rectangle holding both (either may be absent).
fn union(a: Option<Rect>, b: Option<Rect>) -> Option<Rect> {
    match (a, b) {
        (Some((ax, ay, aw, ah)), Some((bx, by, bw, bh))) => {
            let (x0, y0) = (ax.min(bx), ay.min(by));
            let (x1, y1) = ((ax + aw).max(bx + bw), (ay + ah).max(by + bh));
            Some((x0, y0, x1 - x0, y1 - y0))
        }
        (a, b) => a.or(b),
    }
}

/// Hundredths of a second of a frame's delay given to the frame that
/// clears its box ([`After::Trailing`]).
const TRAILING: u16 = 2;

/// What follows a frame's showing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum After {
    /// Nothing: the next frame draws over it.
    Keep,
    /// Its rectangle is cleared to background (disposed).
    Dispose,
    /// A frame drawing nothing over this box, then clearing it, takes the
    /// last [`TRAILING`] hundredths of the delay.
    Trailing(Rect),
}

/// How one frame is stored ([`plan_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Step {
    /// None: the frame repeats the one before.
    rect: Option<Rect>,
    after: After,
}

/// How frame k of a run is stored. A GIF frame cannot make a pixel
/// transparent, so the pixels frame k + 1 turns transparent (the box
/// `clears[k]`, a chin rising over a cut-out's empty background) are
/// cleared after frame k shows: by a trailing frame clearing just that box
/// when frame k lasts long enough (`long[k]`), else by disposing frame k,
/// whose rectangle then holds the box. The frame after redraws what was
/// cleared. Disposing frame k instead every time, its successor would have
/// to redraw all of its rectangle and then be disposed in turn: each
/// rectangle holding the last, a few frames grow to the whole picture.
/// `changed`: the box where frame k moved from what shows ([`moved`]);
/// `clears`: the box frame k + 1 turns transparent; `cleared`: the box
/// cleared after the frame before showed, which frame k draws anew.
/// Returns the step and the box cleared after frame k shows.
fn plan_step(changed: Option<Rect>, clears: Option<Rect>, long: bool, cleared: Option<Rect>) -> (Step, Option<Rect>) {
    let own = union(changed, cleared);
    let (rect, after) = match clears {
        None => (own, After::Keep),
        Some(b) if long && own.is_some() => (own, After::Trailing(b)),
        Some(b) => (union(own, Some(b)), After::Dispose),
    };
    let cleared = match after {
        After::Keep => None,
        After::Dispose => rect,
        After::Trailing(b) => Some(b),
    };
    (Step { rect, after }, cleared)
}

impl FrameSink for GifSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let whole = super::whole_boxes(&frames);
        self.push_changed(frames, whole)
    }

    fn push_changed(&mut self, frames: Vec<RgbaImage>, changed: Vec<Option<Rect>>) -> Result<()> {
        assert_eq!(frames.len(), changed.len(), "a box a frame");
        let (mut all, mut within): (Vec<RgbaImage>, Vec<Option<Rect>>) = self
            .carry
            .take()
            .into_iter()
            .chain(frames.into_iter().zip(changed))
            .unzip();
        let carry = all.pop().zip(within.pop());
        // Encode every frame but the last (it waits for its successor).
        let n = all.len();
        let frame = |k: usize| match all.get(k) {
            Some(f) => (f, within[k]),
            None => carry.as_ref().map(|(f, b)| (f, *b)).expect("frame k ≤ n exists"),
        };
        // The box frame k + 1 turns transparent, scanned only where the
        // renderer says the two differ (the carry's is scanned with the
        // next window, where it is encoded).
        let clears: Vec<Option<Rect>> = (0..n)
            .into_par_iter()
            .map(|k| {
                let (next, next_within) = frame(k + 1);
                self.turned_clear(&all[k], next, next_within)
            })
            .collect();
        // What each frame stores depends on what the ones before left
        // showing, and on the box the one before clears.
        let mut steps = Vec::with_capacity(n);
        for k in 0..n {
            let (stored, moved) = store(&mut self.shown, &all[k], within[k], self.cleared);
            let (step, cleared) = plan_step(moved, clears[k], self.long(self.next + k), self.cleared);
            self.cleared = cleared;
            steps.push((stored, step));
        }
        let encoded: Vec<Option<Box<Frame<'static>>>> = steps
            .par_iter()
            .enumerate()
            .map(|(k, (stored, step))| self.encode(&all[k], stored, *step))
            .collect();
        for (e, (_, s)) in encoded.into_iter().zip(steps) {
            let i = self.next;
            self.next += 1;
            self.write(e, s.after, i)?;
        }
        self.spent.set(all);
        self.carry = carry;
        Ok(())
    }

    fn spent(&mut self) -> Vec<RgbaImage> {
        self.spent.take()
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        if let Some((last, within)) = self.carry.take() {
            let (w, h) = last.dimensions();
            // A looping clip with transparency ends on an empty canvas, so
            // that its first frame draws as it did the first time.
            let end = (self.next + 1 == self.total && self.clear_at_end).then_some((0, 0, w, h));
            let (stored, moved) = store(&mut self.shown, &last, within, self.cleared);
            let (step, _) = plan_step(moved, end, self.long(self.next), self.cleared);
            let e = self.encode(&last, &stored, step);
            let i = self.next;
            self.next += 1;
            self.write(e, step.after, i)?;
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
    fn truncated_bytes_are_the_lanes_clamped_to_a_byte_and_truncated() {
        let mut v = -300.0f32;
        while v < 600.0 {
            let lanes = [v, v * 0.5 + 3.0, -v, 0.0];
            let want = [0, 1, 2].map(|k| lanes[k].clamp(0.0, 255.0) as u32);
            // The fourth lane is in the top byte, not read.
            assert_eq!(
                truncated_bytes(wide::f32x4::from(lanes)) & 0xff_ffff,
                want[0] | want[1] << 8 | want[2] << 16,
                "{lanes:?}"
            );
            // Steps of 1/8 hit every integer and half exactly.
            v += 0.125;
        }
    }

    /// The dithering one row at a time, as it was first written but for
    /// the order of a pixel's sums (the error from the left kept apart
    /// from the row's array and added last): the rows dithered two at a
    /// time must give its bytes.
    fn dither_one_row_at_a_time(
        m: &Mapper,
        img: &RgbaImage,
        (x0, y0, w, h): (u32, u32, u32, u32),
        diffusion: f32,
        changed: Option<&[bool]>,
    ) -> Vec<u8> {
        let w = w as usize;
        let mut out = vec![TRANSPARENT; w * h as usize];
        // The error from the row above, and (`carry`) from the pixel to
        // the left; a pixel wants its colour + 0.5 (which truncating
        // rounds) + the first + the second, added in that order.
        let mut err = vec![[0.0f32; 4]; w + 2];
        let mut next = vec![[0.0f32; 4]; w + 2];
        for y in 0..h as usize {
            let mut carry = [0.0f32; 4];
            for x in 0..w {
                let p = img.get_pixel(x0 + x as u32, y0 + y as u32).0;
                if p[3] < ALPHA_CUT || !changed.is_none_or(|c| c[y * w + x]) {
                    carry = [0.0; 4];
                    continue;
                }
                let a = err[x + 1];
                let want: [f32; 3] = std::array::from_fn(|k| ((p[k] as f32 + 0.5) + a[k]) + carry[k]);
                let idx = m.lookup(want.map(|v| (v as i32).clamp(0, 255)));
                let got = m.palette[idx as usize].map(|c| c as f32 + 0.5);
                let e: [f32; 4] = std::array::from_fn(|k| if k < 3 { (want[k] - got[k]) * diffusion } else { 0.0 });
                carry = e.map(|v| v * 7.0 / 16.0);
                for (j, m) in [(0, 3.0), (1, 5.0), (2, 1.0)] {
                    (0..4).for_each(|k| next[x + j][k] += e[k] * m / 16.0);
                }
                out[y * w + x] = idx;
            }
            std::mem::swap(&mut err, &mut next);
            next.iter_mut().for_each(|e| *e = [0.0; 4]);
        }
        out
    }

    #[test]
    fn dithering_two_rows_at_a_time_gives_the_bytes_of_one_row_at_a_time() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let palette: Vec<[u8; 3]> = (0..200).map(|_| [next() as u8, next() as u8, next() as u8]).collect();
        let m = Mapper::new(palette);
        for (w, h) in [(1, 1), (1, 6), (7, 1), (5, 2), (9, 7), (33, 16), (64, 31)] {
            // A smooth gradient (long runs of error) with noise, some
            // pixels transparent.
            let img = RgbaImage::from_fn(w + 3, h + 2, |x, y| {
                let n = next();
                let a = if n % 11 == 0 { 0 } else { 255 };
                image::Rgba([(x * 7 + y) as u8, (y * 9) as u8 ^ (n >> 8) as u8 & 15, (x * y) as u8, a])
            });
            let rect = (2, 1, w, h);
            let mask: Vec<bool> = (0..w * h).map(|_| next() % 3 != 0).collect();
            // Changes in a few places only: rows with none, rows whose
            // drawn pixels start and end well inside.
            let sparse: Vec<bool> = (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    y % 3 != 1 && (x + 2 * y) % 7 < 2 && next() % 4 != 0
                })
                .collect();
            // Blocks of changed and kept pixels, a band of rows high, in
            // diagonal stripes (two bands changed, one kept): under a kept
            // stretch the row below changes, and two bands above it the
            // rows did (the error a kept stretch passes down must be zero,
            // not what the band two before left in the buffer).
            let blocks: Vec<bool> = (0..w * h).map(|i| ((i % w) / 5 + (i / w) / 2) % 3 != 1).collect();
            for diffusion in [0.0, DIFFUSION, 1.0] {
                for changed in [None, Some(&mask[..]), Some(&sparse[..]), Some(&blocks[..])] {
                    assert_eq!(
                        m.dither_masked(&img, rect, diffusion, changed),
                        dither_one_row_at_a_time(&m, &img, rect, diffusion, changed),
                        "{w}×{h}, diffusion {diffusion}, masked {}",
                        changed.is_some()
                    );
                }
            }
        }
    }

    #[test]
    fn the_sorted_search_finds_what_the_whole_search_finds() {
        // A small LCG: palettes of 2 to 255 colours (some repeated, some
        // sharing a green) and colours all over the cube.
        let mut rng = crate::test_rng::Lcg::new(12345u64);
        let mut next = || rng.next_u32();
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

    /// [`plan_step`] over a run of frames: each step with the box cleared
    /// before it, and the box cleared after the run.
    #[allow(clippy::type_complexity)]
    fn plan(
        changed: &[Option<Rect>],
        clears: &[Option<Rect>],
        long: &[bool],
        mut cleared: Option<Rect>,
    ) -> (Vec<(Step, Option<Rect>)>, Option<Rect>) {
        let mut steps = Vec::new();
        for k in 0..changed.len() {
            let (step, after) = plan_step(changed[k], clears[k], long[k], cleared);
            steps.push((step, cleared));
            cleared = after;
        }
        (steps, cleared)
    }

    #[test]
    fn a_clearing_frame_keeps_every_rectangle_to_what_changed() {
        let b = |x| Some((x, x, 2, 2));
        // Every frame changes a box and its successor turns another box
        // transparent: with trailing clears, frame k stores its own change
        // and the box cleared after frame k − 1, never more.
        let changed = [b(0), b(10), b(20), b(30)];
        let clears = [b(5), b(15), b(25), b(35)];
        let (steps, cleared) = plan(&changed, &clears, &[true; 4], None);
        assert_eq!(
            steps[0],
            (
                Step {
                    rect: b(0),
                    after: After::Trailing((5, 5, 2, 2))
                },
                None
            )
        );
        for k in 1..4 {
            assert_eq!(steps[k].1, clears[k - 1]);
            assert_eq!(steps[k].0.rect, union(changed[k], clears[k - 1]));
            assert_eq!(steps[k].0.after, After::Trailing(clears[k].unwrap()));
        }
        assert_eq!(cleared, b(35));
        // Too short to split: each frame is disposed, so each must hold the
        // box, and its successor redraws its whole rectangle.
        let (steps, cleared) = plan(&changed, &clears, &[false; 4], None);
        let mut last = None;
        for k in 0..4 {
            let want = union(union(changed[k], last), clears[k]);
            assert_eq!(
                steps[k],
                (
                    Step {
                        rect: want,
                        after: After::Dispose
                    },
                    last
                )
            );
            last = want;
        }
        assert_eq!(cleared, last);
        // Nothing changes and nothing clears: the frame repeats.
        let (steps, _) = plan(&[None], &[None], &[true], None);
        assert_eq!(steps[0].0.rect, None);
    }

    /// Each frame of the GIF at `path` as it shows (disposal applied), with
    /// its rectangle and delay.
    fn shown(path: &Path) -> Vec<(RgbaImage, Rect, u16)> {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
        let pal = d.global_palette().unwrap().to_vec();
        let mut canvas = RgbaImage::new(d.width() as u32, d.height() as u32);
        let mut out = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            let r = (f.left as u32, f.top as u32, f.width as u32, f.height as u32);
            for (k, &i) in f.buffer.iter().enumerate() {
                let (x, y) = (r.0 + k as u32 % r.2, r.1 + k as u32 / r.2);
                if i != TRANSPARENT {
                    let c = &pal[i as usize * 3..i as usize * 3 + 3];
                    canvas.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
                }
            }
            out.push((canvas.clone(), r, f.delay));
            if f.dispose == DisposalMethod::Background {
                for k in 0..r.2 * r.3 {
                    canvas.put_pixel(r.0 + k % r.2, r.1 + k / r.2, image::Rgba([0; 4]));
                }
            }
        }
        out
    }

    #[test]
    fn four_pixels_move_as_each_one_moves() {
        let mut rng = crate::test_rng::Lcg::new(11u64);
        // Channels near each other (around the drift) and alphas either
        // side of the cut, as well as any values.
        let near = |rng: &mut crate::test_rng::Lcg, a: u32| {
            let d = (rng.next_u32() % (2 * DRIFT as u32 + 5)) as i32 - DRIFT as i32 - 2;
            (a as i32 + d).clamp(0, 255) as u32
        };
        for case in 0..200_000 {
            let (mut s, mut c) = ([0u32; 4], [0u32; 4]);
            for lane in 0..4 {
                let a = rng.next_u32();
                let b = if case % 3 == 0 {
                    rng.next_u32()
                } else {
                    let bytes = a.to_le_bytes().map(|v| near(&mut rng, u32::from(v)) as u8);
                    u32::from_le_bytes(bytes)
                };
                (s[lane], c[lane]) = (a, b);
            }
            let m = moved4(wide::u32x4::from(s), wide::u32x4::from(c)).to_array();
            for lane in 0..4 {
                let want = if moved(s[lane], c[lane]) { u32::MAX } else { 0 };
                assert_eq!(m[lane], want, "{:08x} {:08x}", s[lane], c[lane]);
            }
        }
        // The edges: a level past the drift moves, the drift does not; a
        // turn to transparent moves however near; two transparent never do.
        let px = |r: u8, a: u8| u32::from_le_bytes([r, 9, 9, a]);
        assert!(!moved(px(100, 255), px(100 + DRIFT, 255)));
        assert!(moved(px(100, 255), px(101 + DRIFT, 255)));
        assert!(moved(px(100, 128), px(100, 127)));
        assert!(!moved(px(0, 0), px(200, 100)));
    }

    #[test]
    fn what_is_stored_is_each_pixel_that_moved_with_its_box() {
        // Frames of scattered small and large changes (some turning
        // transparent), widths that leave 0 to 3 pixels after the groups of
        // four, boxes to look in and boxes cleared at random: the flags,
        // the box of what moved and what shows afterwards, against
        // `moved` a pixel at a time.
        let mut rng = crate::test_rng::Lcg::new(5u64);
        for (w, h) in [(1u32, 1u32), (7, 3), (16, 5), (37, 9), (64, 4)] {
            let mut cur = RgbaImage::from_fn(w, h, |_, _| image::Rgba(rng.next_u32().to_le_bytes()));
            let mut shown = None;
            store(&mut shown, &cur, None, None);
            assert!(shown.as_ref() == Some(&cur), "the first frame shows whole");
            for _ in 0..60 {
                let before = shown.clone().unwrap();
                for p in cur.pixels_mut() {
                    match rng.next_u32() % 8 {
                        0 => p.0 = rng.next_u32().to_le_bytes(),
                        1 | 2 => {
                            let c = (rng.next_u32() % 4) as usize;
                            let d = (rng.next_u32() % (2 * DRIFT as u32 + 3)) as i32 - DRIFT as i32 - 1;
                            p.0[c] = (p.0[c] as i32 + d).clamp(0, 255) as u8;
                        }
                        _ => {}
                    }
                }
                // `within` must hold every pixel that differs from the frame
                // before; here every pixel may, so it is the whole frame.
                let within = Some((0, 0, w, h));
                let cleared = rng.next_u32().is_multiple_of(3).then(|| {
                    let (x, y) = (rng.next_u32() % w, rng.next_u32() % h);
                    (x, y, 1 + rng.next_u32() % (w - x), 1 + rng.next_u32() % (h - y))
                });
                let (stored, bound) = store(&mut shown, &cur, within, cleared);
                let region = union(within, cleared).unwrap();
                assert_eq!(stored.region, Some(region));
                let mut want_bound = None;
                for (x, y, p) in cur.enumerate_pixels() {
                    let was = u32::from_le_bytes(before.get_pixel(x, y).0);
                    let m = moved(was, u32::from_le_bytes(p.0));
                    let forced = cleared
                        .is_some_and(|(cx, cy, cw, ch)| (cx..cx + cw).contains(&x) && (cy..cy + ch).contains(&y));
                    if m {
                        want_bound = union(want_bound, Some((x, y, 1, 1)));
                    }
                    let flag = stored.flags[((y - region.1) * region.2 + x - region.0) as usize];
                    assert_eq!(flag, m || forced, "{w}×{h}: pixel ({x}, {y})");
                    let now = shown.as_ref().unwrap().get_pixel(x, y);
                    assert_eq!(now, if m || forced { p } else { before.get_pixel(x, y) }, "({x}, {y})");
                }
                assert_eq!(bound, want_bound, "{w}×{h}");
            }
        }
    }

    #[test]
    fn the_pixels_that_differ_are_found_from_the_first_to_the_last() {
        // Rows of 1 to 20 pixels (0 to 3 left after the groups of four)
        // with one or two pixels differing in one byte of the four: the
        // span against a pixel at a time.
        for n in 1..=20usize {
            let s = vec![7u8; n * 4];
            assert_eq!(differing(&s, &s), None, "{n} the same");
            for a in 0..n {
                for b in a..n {
                    let mut c = s.clone();
                    c[a * 4 + (a + b) % 4] ^= 1;
                    c[b * 4 + b % 4] ^= 2;
                    assert_eq!(differing(&s, &c), Some((a, b + 1)), "{n} pixels, {a} and {b}");
                }
            }
        }
    }

    #[test]
    fn the_box_turning_clear_is_found_four_pixels_at_a_time_as_one_at_a_time() {
        // Frames whose pixels are each opaque or transparent at random
        // (alpha near the cut too), sparse and dense, widths leaving 0 to 3
        // after the groups of four, random boxes to look in: against the
        // pixel-at-a-time scan.
        let mut rng = crate::test_rng::Lcg::new(21u64);
        let alphas = [0u8, 1, 126, 127, 128, 129, 200, 255];
        for (w, h) in [(1u32, 1u32), (5, 4), (8, 3), (19, 7), (34, 5)] {
            for density in [2u32, 16, 200] {
                let frame = |rng: &mut crate::test_rng::Lcg, base: &RgbaImage| {
                    let mut f = base.clone();
                    for p in f.pixels_mut() {
                        if rng.next_u32().is_multiple_of(density) {
                            p.0[3] = alphas[(rng.next_u32() % 8) as usize];
                            p.0[0] ^= rng.next_u32() as u8;
                        }
                    }
                    f
                };
                let a = frame(&mut rng, &RgbaImage::from_pixel(w, h, image::Rgba([9, 9, 9, 255])));
                let b = frame(&mut rng, &a);
                let (x, y) = (rng.next_u32() % w, rng.next_u32() % h);
                for within in [
                    (0, 0, w, h),
                    (x, y, 1 + rng.next_u32() % (w - x), 1 + rng.next_u32() % (h - y)),
                ] {
                    let want = crate::encode::part::changed_rect_within(
                        &a,
                        &b,
                        |p, q| (p[3] >= ALPHA_CUT) & (q[3] < ALPHA_CUT),
                        within,
                    );
                    assert_eq!(
                        crate::encode::part::span_box(&a, &b, within, turning_clear),
                        want,
                        "{w}×{h} in {within:?}, 1 in {density}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_slow_change_shows_within_the_drift_and_is_stored_only_past_it() {
        // The right side brightens a level a frame (twelve frames); the
        // left never changes. The palette holds every colour, so what shows
        // is exactly what was last stored. (26 pixels: rows are compared
        // four at a time, and the last two one at a time.)
        let frames: Vec<RgbaImage> = (0..13u8)
            .map(|k| {
                RgbaImage::from_fn(26, 8, |x, _| {
                    image::Rgba([if x < 12 { 100 } else { 100 + k }, 50, 50, 255])
                })
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ramp.gif");
        let clip = ClipInfo {
            width: 26,
            height: 8,
            frames: frames.len(),
            fps: crate::clip::Fps::new(25.0).unwrap(),
            repeat: Repeat::Once,
            quality: None,
        };
        let palette: Vec<[u8; 3]> = (100..=112).map(|r| [r, 50, 50]).collect();
        let mut sink: Box<dyn FrameSink> = Box::new(GifSink::create(&path, &clip, palette, false).unwrap());
        sink.push(frames[..5].to_vec()).unwrap();
        sink.push(frames[5..].to_vec()).unwrap();
        sink.finish().unwrap();
        let shown = shown(&path);
        // Stored when the ramp is DRIFT + 1 levels past what shows: frames
        // 0, 3, 6, 9 and 12 for a drift of 2 (compared with the frame
        // before instead, a level a frame, it would never be stored again).
        let step = DRIFT as usize + 1;
        assert_eq!(shown.len(), 1 + 12 / step);
        let mut at = 0;
        for (k, f) in frames.iter().enumerate() {
            if k > 0 && k % step == 0 {
                at += 1;
                // Only the ramp is stored.
                assert_eq!(shown[at].1, (12, 0, 14, 8), "frame {k}");
            }
            for (p, q) in f.pixels().zip(shown[at].0.pixels()) {
                let far = (0..3).map(|c| p.0[c].abs_diff(q.0[c])).max().unwrap();
                assert!(far <= DRIFT, "frame {k}: shows {q:?} for {p:?}");
            }
        }
        assert_eq!(shown.last().unwrap().0.get_pixel(20, 4).0, [112, 50, 50, 255]);
    }

    #[test]
    fn a_cut_out_shrinking_over_transparency_shows_exactly_and_stores_only_its_edge() {
        // A disc on a transparent ground, shrinking a pixel a frame, with a
        // small patch changing colour elsewhere: every frame turns a ring
        // transparent.
        let frames: Vec<RgbaImage> = (0..12u32)
            .map(|k| {
                RgbaImage::from_fn(96, 96, |x, y| {
                    let (dx, dy) = (x as f32 - 48.0, y as f32 - 48.0);
                    if (dx * dx + dy * dy).sqrt() < 40.0 - k as f32 {
                        let patch = (44..48).contains(&x) && (44..48).contains(&y);
                        image::Rgba(if patch {
                            [k as u8 * 20, 0, 0, 255]
                        } else {
                            [40, 160, 90, 255]
                        })
                    } else {
                        image::Rgba([0, 0, 0, 0])
                    }
                })
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        for (fps, split) in [(25.0, true), (60.0, true), (25.0, false)] {
            let path = dir.path().join(format!("disc-{fps}-{split}.gif"));
            let clip = ClipInfo {
                width: 96,
                height: 96,
                frames: frames.len(),
                fps: crate::clip::Fps::new(fps).unwrap(),
                repeat: Repeat::Forever,
                quality: None,
            };
            let palette = vec![[40, 160, 90], [0, 0, 0], [20, 0, 0], [220, 0, 0], [100, 0, 0]];
            let mut sink = GifSink::create(&path, &clip, palette, true).unwrap();
            if !split {
                sink = sink.frames_as_rendered();
            }
            let mut sink: Box<dyn FrameSink> = Box::new(sink);
            sink.push(frames[..5].to_vec()).unwrap();
            sink.push(frames[5..].to_vec()).unwrap();
            sink.finish().unwrap();
            let shown = shown(&path);
            // Expand to one decoded frame per rendered one, by time.
            let delays = super::gif_delays(frames.len(), clip.fps);
            let (mut k, mut left, mut at) = (0, shown[0].2 as i32, Vec::new());
            for d in &delays {
                while left <= 0 {
                    k += 1;
                    left += shown[k].2 as i32;
                }
                at.push(k);
                left -= *d as i32;
            }
            for (i, f) in frames.iter().enumerate() {
                let s = &shown[at[i]].0;
                for (p, q) in f.pixels().zip(s.pixels()) {
                    assert_eq!(
                        p.0[3] >= ALPHA_CUT,
                        q.0[3] == 255,
                        "{fps} fps, frame {i}: transparency differs"
                    );
                }
            }
            let total: u32 = shown.iter().map(|s| s.2 as u32).sum();
            assert_eq!(total, delays.iter().map(|&d| d as u32).sum::<u32>());
            let area = |r: Rect| r.2 * r.3;
            let biggest = shown[1..shown.len() - 1].iter().map(|s| area(s.1)).max().unwrap();
            if split && fps == 25.0 {
                // Each frame after the first stores the ring it uncovers and the
                // one it must redraw (at most an 82-pixel square), not all
                // 96 × 96; the clip ends on a whole clear, for the loop.
                assert!(biggest <= 82 * 82, "{biggest} pixels");
                assert_eq!(shown.last().unwrap().1, (0, 0, 96, 96));
            } else {
                // At 60 fps (delays of 1–2 hundredths), or asked not to, no
                // frame is split: each is disposed and holds what the one
                // before held.
                assert_eq!(shown.len(), frames.len());
            }
        }
    }
}
