//! Four 32-bit lanes to four bytes, shared by the stages that work a pixel's
//! channels in one vector (the GIF dither's rounding, the mouth interior's
//! mixing): each lane clamped to 0–255, lane 0 the lowest byte.

/// The four lanes of `v` clamped to bytes and packed, lane 0 the lowest
/// byte (as a little-endian pixel's red). On x86-64 two packs with
/// saturation (i32 → i16 → u8) do the clamping, which equals clamping each
/// lane to 0–255 for every i32.
#[inline(always)]
pub fn saturated_bytes(v: wide::i32x4) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use safe_arch::{get_i32_from_m128i_s, m128i, pack_i16_to_u8_m128i, pack_i32_to_i16_m128i};
        let q: m128i = bytemuck::cast(v);
        let words = pack_i32_to_i16_m128i(q, q);
        get_i32_from_m128i_s(pack_i16_to_u8_m128i(words, words)) as u32
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        u32::from_le_bytes(v.to_array().map(|c| c.clamp(0, 255) as u8))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_lane_is_clamped_to_a_byte_in_order() {
        let edges = [
            i32::MIN,
            -70_000,
            -32_769,
            -256,
            -1,
            0,
            1,
            127,
            128,
            254,
            255,
            256,
            32_768,
            70_000,
            i32::MAX,
        ];
        for &a in &edges {
            for &b in &edges {
                let v = [a, b, 255 - b.clamp(0, 255), a / 3];
                let want = u32::from_le_bytes(v.map(|c| c.clamp(0, 255) as u8));
                assert_eq!(saturated_bytes(wide::i32x4::from(v)), want, "{v:?}");
            }
        }
    }
}
