//! The painted interior's colour ([`Interior::colour`]) for eight pixels of
//! a row at once, with AVX2: lane by lane the same float operations in the
//! same order (no fused multiply-adds), so the same bytes. Per pixel of an
//! open mouth this was half of the interior's time, one pixel at a time.
//!
//! The scalar code's casts are matched where its values can reach them:
//! `as u8` and `as i32` truncate and saturate, which a truncating
//! conversion and a clamp do for every value short of 2³¹ (a colour times
//! a shade of at most 1, a cell of the face's frame) and for NaN.

use std::arch::x86_64::*;

use super::{Heights, Interior, LANES};

/// `x.clamp(lo, hi)` as `f32::clamp` does it: below `lo` gives `lo`, above
/// `hi` gives `hi`, anything else (NaN too) is kept.
#[target_feature(enable = "avx2")]
fn clamp(x: __m256, lo: f32, hi: f32) -> __m256 {
    let (lo, hi) = (_mm256_set1_ps(lo), _mm256_set1_ps(hi));
    let x = _mm256_blendv_ps(x, lo, _mm256_cmp_ps::<_CMP_LT_OQ>(x, lo));
    _mm256_blendv_ps(x, hi, _mm256_cmp_ps::<_CMP_GT_OQ>(x, hi))
}

/// `(x as i32).clamp(0, 255)`: truncated, saturated to a byte (NaN: 0).
#[target_feature(enable = "avx2")]
fn to_byte(x: __m256) -> __m256i {
    let t = _mm256_cvttps_epi32(x);
    _mm256_min_epi32(_mm256_max_epi32(t, _mm256_setzero_si256()), _mm256_set1_epi32(255))
}

/// [`super::shade`]: a channel value darkened to `k`.
#[target_feature(enable = "avx2")]
fn shade(c: u8, k: __m256) -> __m256i {
    to_byte(_mm256_mul_ps(_mm256_set1_ps(c as f32), k))
}

/// [`super::mix`], one channel: `a` moved toward `b` by `t`, rounded.
#[target_feature(enable = "avx2")]
fn mix(a: __m256i, b: __m256i, t: __m256) -> __m256i {
    let (x, y) = (_mm256_cvtepi32_ps(a), _mm256_cvtepi32_ps(b));
    let v = _mm256_add_ps(
        _mm256_add_ps(x, _mm256_mul_ps(_mm256_sub_ps(y, x), t)),
        _mm256_set1_ps(0.5),
    );
    to_byte(v)
}

/// [`Heights::at`] for eight positions.
#[target_feature(enable = "avx2")]
fn height(h: &Heights, x: __m256) -> __m256 {
    let last = (h.values.len() - 1) as f32;
    let f = clamp(
        _mm256_div_ps(_mm256_sub_ps(x, _mm256_set1_ps(h.start)), _mm256_set1_ps(Heights::STEP)),
        0.0,
        last,
    );
    // `f as usize` (NaN: 0), at most len − 2.
    let k = _mm256_max_epi32(_mm256_cvttps_epi32(f), _mm256_setzero_si256());
    let k = _mm256_min_epi32(k, _mm256_set1_epi32(h.values.len().saturating_sub(2) as i32));
    let t = _mm256_sub_ps(f, _mm256_cvtepi32_ps(k));
    let v = h.values.as_ptr();
    // SAFETY: every k lies in 0..=len − 2 (clamped above; a table holds at
    // least two values), so k and k + 1 index the table.
    let (here, next) = unsafe {
        (
            _mm256_i32gather_ps::<4>(v, k),
            _mm256_i32gather_ps::<4>(v, _mm256_add_epi32(k, _mm256_set1_epi32(1))),
        )
    };
    _mm256_add_ps(here, _mm256_mul_ps(_mm256_sub_ps(next, here), t))
}

/// [`super::floor_i32`].
#[target_feature(enable = "avx2")]
fn floor(x: __m256) -> __m256i {
    let t = _mm256_cvttps_epi32(x);
    // The comparison's mask is −1 where x lies below its truncation.
    let below = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_cvtepi32_ps(t)));
    _mm256_add_epi32(t, below)
}

/// [`super::cell_noise`].
#[target_feature(enable = "avx2")]
fn cell_noise(i: __m256i, j: __m256i) -> __m256 {
    let mul = |a: __m256i, k: u32| _mm256_mullo_epi32(a, _mm256_set1_epi32(k as i32));
    let mut h = _mm256_xor_si256(mul(i, 0x9E37_79B1), mul(j, 0x85EB_CA77));
    h = _mm256_xor_si256(h, _mm256_srli_epi32::<15>(h));
    h = mul(h, 0x2C1B_3C6D);
    h = _mm256_xor_si256(h, _mm256_srli_epi32::<12>(h));
    h = mul(h, 0x297A_2D39);
    h = _mm256_xor_si256(h, _mm256_srli_epi32::<15>(h));
    let v = _mm256_cvtepi32_ps(_mm256_srli_epi32::<8>(h));
    _mm256_sub_ps(
        _mm256_div_ps(v, _mm256_set1_ps((1u32 << 23) as f32)),
        _mm256_set1_ps(1.0),
    )
}

/// [`super::round_to_u8`].
#[target_feature(enable = "avx2")]
fn round_to_byte(x: __m256) -> __m256i {
    let t = _mm256_cvttps_epi32(x);
    let f = _mm256_sub_ps(x, _mm256_cvtepi32_ps(t));
    // Masks of −1: one more at a fraction of a half or more, one less
    // at minus a half or less.
    let up = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(f, _mm256_set1_ps(0.5)));
    let down = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LE_OQ>(f, _mm256_set1_ps(-0.5)));
    let t = _mm256_add_epi32(_mm256_sub_epi32(t, up), down);
    _mm256_min_epi32(_mm256_max_epi32(t, _mm256_setzero_si256()), _mm256_set1_epi32(255))
}

/// The painted colours of pixels x..x + 8 of row y: [`Interior::colour`]'s
/// steps, eight lanes at a time.
///
#[target_feature(enable = "avx2")]
pub(super) fn colours(i: &Interior, x: u32, y: u32) -> [[u8; 4]; LANES] {
    let p = i.palette;
    let ps = _mm256_set1_ps;
    let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let px = _mm256_add_ps(
        _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(x as i32), lanes)),
        ps(0.5),
    );
    let dx = _mm256_sub_ps(px, ps(i.centre.x));
    let dy = ps(y as f32 + 0.5 - i.centre.y);
    let qx = _mm256_add_ps(_mm256_mul_ps(dx, ps(i.h_axis.x)), _mm256_mul_ps(dy, ps(i.h_axis.y)));
    let qy = _mm256_add_ps(_mm256_mul_ps(dx, ps(i.up.x)), _mm256_mul_ps(dy, ps(i.up.y)));
    let across = clamp(_mm256_div_ps(qx, ps(i.half_width)), -1.0, 1.0);
    let taper = _mm256_sqrt_ps(_mm256_sub_ps(ps(1.0), _mm256_mul_ps(across, across)));
    let light = _mm256_add_ps(ps(0.55), _mm256_mul_ps(ps(0.45), taper));
    let mut c = [0, 1, 2].map(|k| shade(p.cavity[k], light));
    let mut alpha = _mm256_set1_epi32(i32::from(p.cavity[3]));
    let above_lower = _mm256_sub_ps(qy, height(i.lower, qx));
    let t = _mm256_mul_ps(
        ps(0.7),
        clamp(
            _mm256_add_ps(_mm256_sub_ps(_mm256_mul_ps(ps(i.tongue), taper), above_lower), ps(0.5)),
            0.0,
            1.0,
        ),
    );
    for (c, &to) in c.iter_mut().zip(&p.tongue) {
        *c = mix(*c, shade(to, light), t);
    }
    alpha = mix(alpha, _mm256_set1_epi32(i32::from(p.tongue[3])), t);
    let below_upper = _mm256_sub_ps(height(i.upper, qx), qy);
    let contact = _mm256_add_ps(ps(0.8), _mm256_mul_ps(ps(0.2), clamp(below_upper, 0.0, 1.0)));
    let lit_teeth = _mm256_mul_ps(_mm256_sqrt_ps(light), contact);
    let t = clamp(
        _mm256_add_ps(
            _mm256_sub_ps(_mm256_mul_ps(ps(i.teeth_band), taper), below_upper),
            ps(0.5),
        ),
        0.0,
        1.0,
    );
    for (c, &to) in c.iter_mut().zip(&p.teeth) {
        *c = mix(*c, shade(to, lit_teeth), t);
    }
    alpha = mix(alpha, _mm256_set1_epi32(i32::from(p.teeth[3])), t);
    if p.grain > 0.0 {
        let f = c.map(|v| _mm256_cvtepi32_ps(v));
        let luma = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(ps(0.299), f[0]), _mm256_mul_ps(ps(0.587), f[1])),
            _mm256_mul_ps(ps(0.114), f[2]),
        );
        let lit = clamp(_mm256_div_ps(luma, ps(p.lip_luma)), 0.2, 1.5);
        let n = _mm256_mul_ps(_mm256_mul_ps(cell_noise(floor(qx), floor(qy)), ps(p.grain)), lit);
        for k in 0..3 {
            c[k] = round_to_byte(_mm256_add_ps(f[k], n));
        }
    }
    let packed = _mm256_or_si256(
        _mm256_or_si256(c[0], _mm256_slli_epi32::<8>(c[1])),
        _mm256_or_si256(_mm256_slli_epi32::<16>(c[2]), _mm256_slli_epi32::<24>(alpha)),
    );
    let mut out = [0u32; LANES];
    // SAFETY: `out` holds eight u32s, the 32 bytes stored.
    unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), packed) };
    out.map(u32::to_le_bytes)
}
