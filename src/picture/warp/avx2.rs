//! The warp's two span loops in AVX2, eight pixels at a time.
//!
//! They do the portable loops' integer arithmetic exactly: each pixel's
//! channels sit in 16-bit lanes (red and blue of one `u32`, green and alpha
//! of another), every product and sum fits its lane (at most 255 × 256 +
//! 128), weights and the sharpened mix's amount are computed from the same
//! 8-bit fractions, and the clamp to the four neighbours' range is taken
//! byte by byte. So the bytes are the portable loops' bytes; a test renders
//! real faces both ways and compares them.
//!
//! Each sample's left and right neighbours are read as one 64-bit pair, so
//! eight samples of a picture take four vectors of four pairs rather than
//! four of eight pixels: with gathers, on CPUs whose gathers cost about a
//! load an element (AMD's), that made the warp about a fifth faster.
//!
//! The pairs are read with plain 64-bit loads, four to a vector, not
//! gathered: on this AMD CPU (Zen 3) gathers were about a twentieth slower
//! than the loads, and gathers under a lane mask a tenth slower again. A
//! span's last few pixels (fewer than eight) are stored under a lane mask;
//! the lanes past the span read the first lane's pixels, which lie in the
//! image, so they too are plain loads (the warp was 8–10 % faster than with
//! masked gathers there: spans are short, and a quarter of the span loop's
//! time was in those). In the alpha-weighted loop, the pixels whose four
//! neighbours' alphas differ are left to the portable sampler.

use std::arch::x86_64::*;

/// Red and blue (or, shifted by 8, green and alpha) of a packed pixel.
const CHANNELS: i32 = 0x00FF_00FF;
/// Rounding before the shift by 8, in both 16-bit lanes.
const HALF: i32 = 0x0080_0080;

/// The position of eight consecutive pixels of a span: 16.16 fixed point,
/// pixel-index space.
struct Steps {
    u: __m256i,
    v: __m256i,
    du8: __m256i,
    dv8: __m256i,
}

impl Steps {
    #[target_feature(enable = "avx2")]
    fn new(u: i32, v: i32, du: i32, dv: i32) -> Steps {
        let k = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        Steps {
            u: _mm256_add_epi32(_mm256_set1_epi32(u), _mm256_mullo_epi32(k, _mm256_set1_epi32(du))),
            v: _mm256_add_epi32(_mm256_set1_epi32(v), _mm256_mullo_epi32(k, _mm256_set1_epi32(dv))),
            // Wrapping: after a span's last eight the positions are unused.
            du8: _mm256_set1_epi32(du.wrapping_mul(8)),
            dv8: _mm256_set1_epi32(dv.wrapping_mul(8)),
        }
    }

    #[target_feature(enable = "avx2")]
    fn advance(&mut self) {
        self.u = _mm256_add_epi32(self.u, self.du8);
        self.v = _mm256_add_epi32(self.v, self.dv8);
    }
}

/// All ones in the first `m` 32-bit lanes (m ≤ 8).
#[target_feature(enable = "avx2")]
fn first(m: usize) -> __m256i {
    _mm256_cmpgt_epi32(_mm256_set1_epi32(m as i32), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))
}

/// Writes the first `m` pixels of `px` to `out` (at least `4 m` bytes).
#[target_feature(enable = "avx2")]
fn store(out: &mut [u8], px: __m256i, m: usize) {
    assert!(out.len() >= 4 * m && m <= 8);
    // SAFETY: the lanes written, the first m, lie in `out` (just checked).
    unsafe {
        if m == 8 {
            _mm256_storeu_si256(out.as_mut_ptr() as *mut __m256i, px)
        } else {
            _mm256_maskstore_epi32(out.as_mut_ptr() as *mut i32, first(m), px)
        }
    }
}

/// Panics unless every pixel the span's samples read lies in `len`: the
/// positions are affine in the pixel index, so their ends bound them.
fn check(len: usize, w: usize, n: usize, u: i32, v: i32, du: i32, dv: i32) {
    let ends = |a: i32, d: i32| {
        let b = a as i64 + d as i64 * (n as i64 - 1);
        (b.min(a as i64), b.max(a as i64))
    };
    let ((u0, u1), (v0, v1)) = (ends(u, du), ends(v, dv));
    assert!(u0 >= 0 && v0 >= 0, "warp: a span starts outside the image");
    let (x, y) = ((u1 >> 16) as usize, (v1 >> 16) as usize);
    assert!(
        x < w && y * w + x + w + 1 < len,
        "warp: a span reads past the padded image"
    );
}

/// Where eight samples read and how they weigh their four neighbours,
/// worked out once for every picture sampled at them.
struct Positions {
    /// Pixel indices of pixels 0, 1, 4, 5 and of 2, 3, 6, 7 ([`gather`]).
    ja: [i32; 4],
    jb: [i32; 4],
    wts: [__m256i; 4],
    fx: __m256i,
    fy: __m256i,
}

/// The positions in `s` (row stride `w`) and their weights as
/// [`super::neighbours`] works them out, for the first `m` lanes: the
/// lanes after them read the first lane's pixels (their results are not
/// stored).
#[target_feature(enable = "avx2")]
fn positions(w: usize, s: &Steps, m: usize) -> Positions {
    let byte = _mm256_set1_epi32(0xFF);
    let fx = _mm256_and_si256(_mm256_srli_epi32(s.u, 8), byte);
    let fy = _mm256_and_si256(_mm256_srli_epi32(s.v, 8), byte);
    let idx = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_srli_epi32(s.v, 16), _mm256_set1_epi32(w as i32)),
        _mm256_srli_epi32(s.u, 16),
    );
    let idx = if m == 8 {
        idx
    } else {
        _mm256_blendv_epi8(_mm256_permutevar8x32_epi32(idx, _mm256_setzero_si256()), idx, first(m))
    };
    // Pixels 0, 1, 4, 5 go in the first vector and 2, 3, 6, 7 in the
    // second, so that one in-lane shuffle of the two puts eight pixels in
    // order ([`gather`]).
    let idx = _mm256_permutevar8x32_epi32(idx, _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7));
    // fx · fy ≤ 255²: the 16-bit product is exact (the high lanes are 0).
    let w11 = _mm256_srli_epi32(_mm256_add_epi32(_mm256_mullo_epi16(fx, fy), _mm256_set1_epi32(128)), 8);
    let w00 = _mm256_sub_epi32(_mm256_add_epi32(_mm256_set1_epi32(256), w11), _mm256_add_epi32(fx, fy));
    let both = |x: __m256i| _mm256_or_si256(x, _mm256_slli_epi32(x, 16));
    let (ia, ib) = (_mm256_castsi256_si128(idx), _mm256_extracti128_si256::<1>(idx));
    let lanes4 = |v: __m128i| -> [i32; 4] { bytemuck::cast(v) };
    Positions {
        ja: lanes4(ia),
        jb: lanes4(ib),
        wts: [
            both(w00),
            both(_mm256_sub_epi32(fx, w11)),
            both(_mm256_sub_epi32(fy, w11)),
            both(w11),
        ],
        fx,
        fy,
    }
}

/// The four neighbours of the eight positions `at` from `src` (row stride
/// `w`). A pixel and its right neighbour are one 64-bit load: two vectors
/// of four pairs a row, loaded one by one (faster than gathers on this AMD
/// CPU: module comment).
///
/// # Safety
/// Every index read, (v >> 16) · w + (u >> 16) + {0, 1, w, w + 1} in each
/// lane's position (the lanes past a span's end hold its first lane's),
/// must lie in `src` ([`check`]).
#[target_feature(enable = "avx2")]
unsafe fn gather(src: *const u32, w: usize, at: &Positions) -> [__m256i; 4] {
    let pairs = |row: *const u32| {
        let load = |idx: &[i32; 4]| {
            // SAFETY: the caller vouches for every index and its right
            // neighbour.
            let pair = |k: usize| unsafe { (row.add(idx[k] as usize) as *const i64).read_unaligned() };
            _mm256_castsi256_ps(_mm256_set_m128i(
                _mm_set_epi64x(pair(3), pair(2)),
                _mm_set_epi64x(pair(1), pair(0)),
            ))
        };
        let (a, b) = (load(&at.ja), load(&at.jb));
        (
            _mm256_castps_si256(_mm256_shuffle_ps::<0b10_00_10_00>(a, b)),
            _mm256_castps_si256(_mm256_shuffle_ps::<0b11_01_11_01>(a, b)),
        )
    };
    // SAFETY: as above, for the row below.
    let ((p00, p01), (p10, p11)) = (pairs(src), pairs(unsafe { src.add(w) }));
    [p00, p01, p10, p11]
}

/// The bilinear sample of the neighbours `px` with the weights of `at`
/// (each in both 16-bit lanes of its `u32`), as (red, blue) and (green,
/// alpha) 16-bit lanes, each at most 255 (as [`super::weigh`]).
#[target_feature(enable = "avx2")]
fn weigh(px: &[__m256i; 4], at: &Positions) -> (__m256i, __m256i) {
    let mask = _mm256_set1_epi32(CHANNELS);
    let (mut rb, mut ga) = (_mm256_set1_epi32(HALF), _mm256_set1_epi32(HALF));
    for (p, wt) in px.iter().zip(&at.wts) {
        rb = _mm256_add_epi16(rb, _mm256_mullo_epi16(_mm256_and_si256(*p, mask), *wt));
        ga = _mm256_add_epi16(ga, _mm256_mullo_epi16(_mm256_srli_epi16(*p, 8), *wt));
    }
    (_mm256_srli_epi16(rb, 8), _mm256_srli_epi16(ga, 8))
}

/// (red, blue) and (green, alpha) lanes packed back into pixels.
#[target_feature(enable = "avx2")]
fn pack(rb: __m256i, ga: __m256i) -> __m256i {
    _mm256_or_si256(rb, _mm256_slli_epi16(ga, 8))
}

/// [`super::BETWEEN`] of each fraction: 4 f (256 − f) / 256, rounded, which
/// is (f (256 − f) + 32) >> 6 (at most 16 416, so a 16-bit product serves).
#[target_feature(enable = "avx2")]
fn between(f: __m256i) -> __m256i {
    let g = _mm256_sub_epi32(_mm256_set1_epi32(256), f);
    _mm256_srli_epi32(_mm256_add_epi32(_mm256_mullo_epi16(f, g), _mm256_set1_epi32(32)), 6)
}

/// [`super::sharp_loop`], eight pixels at a time (the last few masked).
/// Panics without AVX2.
#[allow(clippy::too_many_arguments)]
pub(super) fn sharp_span(src: &[u32], sharp: &[u32], w: usize, row: &mut [u8], u: i32, v: i32, du: i32, dv: i32) {
    assert!(
        is_x86_feature_detected!("avx2"),
        "warp: the AVX2 kernel on a CPU without it"
    );
    // SAFETY: the CPU has AVX2 (just checked; std caches the answer).
    unsafe { sharp_span_avx2(src, sharp, w, row, u, v, du, dv) }
}

/// [`super::span_loop`], eight pixels at a time (the last few masked): the
/// plain bilinear sample where a pixel's four neighbours share one alpha,
/// else [`super::bilinear`]'s alpha-weighted one. Panics without AVX2.
pub(super) fn span(src: &[u32], w: usize, row: &mut [u8], u: i32, v: i32, du: i32, dv: i32) {
    assert!(
        is_x86_feature_detected!("avx2"),
        "warp: the AVX2 kernel on a CPU without it"
    );
    // SAFETY: the CPU has AVX2 (just checked; std caches the answer).
    unsafe { span_avx2(src, w, row, u, v, du, dv) }
}

#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn sharp_span_avx2(src: &[u32], sharp: &[u32], w: usize, row: &mut [u8], u: i32, v: i32, du: i32, dv: i32) {
    let n = row.len() / 4;
    if n == 0 {
        return;
    }
    check(src.len().min(sharp.len()), w, n, u, v, du, dv);
    let mut s = Steps::new(u, v, du, dv);
    let half = _mm256_set1_epi32(HALF);
    for k in (0..n).step_by(8) {
        let m = (n - k).min(8);
        let at = positions(w, &s, m);
        // SAFETY: `check` bounded every index of the span's pixels (the
        // lanes past its end read its first pixel's).
        let (a, b) = unsafe { (gather(src.as_ptr(), w, &at), gather(sharp.as_ptr(), w, &at)) };
        let [p0, p1, p2, p3] = a;
        let lo = _mm256_min_epu8(_mm256_min_epu8(p0, p1), _mm256_min_epu8(p2, p3));
        let hi = _mm256_max_epu8(_mm256_max_epu8(p0, p1), _mm256_max_epu8(p2, p3));
        let k32 = _mm256_max_epi32(between(at.fx), between(at.fy));
        let keep = _mm256_sub_epi32(_mm256_set1_epi32(256), k32);
        let (kk, keep) = (
            _mm256_or_si256(k32, _mm256_slli_epi32(k32, 16)),
            _mm256_or_si256(keep, _mm256_slli_epi32(keep, 16)),
        );
        let ((a_rb, a_ga), (b_rb, b_ga)) = (weigh(&a, &at), weigh(&b, &at));
        let mix = |x: __m256i, y: __m256i| {
            let sum = _mm256_add_epi16(_mm256_mullo_epi16(x, keep), _mm256_mullo_epi16(y, kk));
            _mm256_srli_epi16(_mm256_add_epi16(sum, half), 8)
        };
        let x = pack(mix(a_rb, b_rb), mix(a_ga, b_ga));
        store(&mut row[k * 4..], _mm256_min_epu8(_mm256_max_epu8(x, lo), hi), m);
        s.advance();
    }
}

#[target_feature(enable = "avx2")]
fn span_avx2(src: &[u32], w: usize, row: &mut [u8], u: i32, v: i32, du: i32, dv: i32) {
    let n = row.len() / 4;
    if n == 0 {
        return;
    }
    check(src.len(), w, n, u, v, du, dv);
    let mut s = Steps::new(u, v, du, dv);
    for k in (0..n).step_by(8) {
        let m = (n - k).min(8);
        let at = positions(w, &s, m);
        // SAFETY: `check` bounded every index of the span's pixels (the
        // lanes past its end read its first pixel's).
        let a = unsafe { gather(src.as_ptr(), w, &at) };
        let alpha = |p: __m256i| _mm256_srli_epi32(p, 24);
        let a0 = alpha(a[0]);
        let same = _mm256_and_si256(
            _mm256_cmpeq_epi32(a0, alpha(a[1])),
            _mm256_and_si256(_mm256_cmpeq_epi32(a0, alpha(a[2])), _mm256_cmpeq_epi32(a0, alpha(a[3]))),
        );
        let (rb, ga) = weigh(&a, &at);
        let out = &mut row[k * 4..];
        store(out, pack(rb, ga), m);
        let mixed = !_mm256_movemask_ps(_mm256_castsi256_ps(same)) & ((1 << m) - 1);
        if mixed != 0 {
            for lane in (0..m).filter(|l| mixed & (1 << l) != 0) {
                let (lu, lv) = (u + du * (k + lane) as i32, v + dv * (k + lane) as i32);
                out[lane * 4..lane * 4 + 4].copy_from_slice(&super::bilinear(src, w, lu, lv));
            }
        }
        s.advance();
    }
}
