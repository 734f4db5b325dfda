//! What mien relies on in libvpx's binary interface, written down per
//! release, because libvpx is opened at run time (no headers, no link).
//!
//! Read off every release's public headers by `tools/vpx-abi.sh` (which
//! compiles `tools/vpx-abi-probe.c` against each tag of a libvpx checkout)
//! on 2026-12-25, for 1.8.0 – 1.16.0. Across all of them:
//!
//! - `VPX_ENCODER_ABI_VERSION` changes (it is passed to
//!   `vpx_codec_enc_init_ver`, which refuses any other number), and so does
//!   the size of `vpx_codec_enc_cfg_t` (fields added at its end);
//! - `VPX_DECODER_ABI_VERSION` is 12;
//! - the offsets of every field mien reads or writes, the sizes of the other
//!   structs, and every enum and `#define` value below are the same.
//!
//! The structs below are the leading fields of libvpx's, in its order and
//! with its C types, so that the compiler lays them out as the C compiler
//! does on each platform (`unsigned long` is 32 bits on Windows). The test
//! `vpx_abi_table_matches_the_installed_headers` compiles the same probe
//! against the system's headers, where they exist, and compares every
//! number; `the_recorded_layout_is_the_compilers` compares the offsets on
//! 64-bit Unix with the ones recorded here, everywhere.

use std::os::raw::{c_int, c_long, c_uint, c_ulong, c_void};

/// One libvpx release and the numbers that differ between releases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Release {
    pub version: (u32, u32, u32),
    pub encoder_abi: c_int,
    pub decoder_abi: c_int,
    /// `sizeof(vpx_codec_enc_cfg_t)` on 64-bit Unix.
    pub enc_cfg_size: usize,
}

/// Every release mien can drive, oldest first.
pub const RELEASES: &[Release] = &[
    rel((1, 8, 0), 23, 384),
    rel((1, 8, 1), 23, 384),
    rel((1, 8, 2), 23, 384),
    rel((1, 9, 0), 23, 384),
    rel((1, 10, 0), 24, 384),
    rel((1, 11, 0), 25, 504),
    rel((1, 12, 0), 25, 504),
    rel((1, 13, 0), 30, 504),
    rel((1, 13, 1), 30, 504),
    rel((1, 14, 0), 34, 504),
    rel((1, 14, 1), 34, 504),
    rel((1, 15, 0), 36, 504),
    rel((1, 15, 1), 37, 504),
    rel((1, 15, 2), 37, 504),
    rel((1, 16, 0), 39, 504),
];

const fn rel(version: (u32, u32, u32), encoder_abi: c_int, enc_cfg_size: usize) -> Release {
    Release {
        version,
        encoder_abi,
        decoder_abi: 12,
        enc_cfg_size,
    }
}

/// The release a library reports (`vpx_codec_version()`:
/// major << 16 | minor << 8 | patch).
pub fn release(version: c_int) -> Option<Release> {
    let v = version as u32;
    let v = (v >> 16 & 0xff, v >> 8 & 0xff, v & 0xff);
    RELEASES.iter().copied().find(|r| r.version == v)
}

/// Room for libvpx's encoder configuration, larger than any release's
/// (checked against the table in a test).
pub const ENC_CFG_ROOM: usize = 1024;
/// Room for `vpx_codec_ctx_t` (56 bytes on 64-bit Unix in every release).
pub const CTX_ROOM: usize = 128;

// Enum and #define values (the same in every release).
pub const VPX_CODEC_OK: c_int = 0;
pub const VPX_CODEC_CX_FRAME_PKT: c_int = 0;
pub const VPX_FRAME_IS_KEY: u32 = 0x1;
pub const VPX_RC_ONE_PASS: c_int = 0;
pub const VPX_Q: c_int = 3;
pub const VPX_KF_AUTO: c_int = 1;
pub const VPX_IMG_FMT_I420: c_int = 0x102;
pub const VPX_CS_BT_601: c_int = 1;
pub const VPX_DL_GOOD_QUALITY: c_ulong = 1_000_000;
pub const VP8E_SET_CPUUSED: c_int = 13;
pub const VP8E_SET_ENABLEAUTOALTREF: c_int = 14;
pub const VP8E_SET_CQ_LEVEL: c_int = 25;
pub const VP9E_SET_COLOR_SPACE: c_int = 46;

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Rational {
    pub num: c_int,
    pub den: c_int,
}

#[repr(C)]
pub struct FixedBuf {
    pub buf: *mut c_void,
    pub sz: usize,
}

/// `vpx_codec_enc_cfg_t` up to `kf_max_dist` (its later fields are left as
/// `vpx_codec_enc_config_default` wrote them).
#[repr(C)]
pub struct EncCfg {
    pub g_usage: c_uint,
    pub g_threads: c_uint,
    pub g_profile: c_uint,
    pub g_w: c_uint,
    pub g_h: c_uint,
    pub g_bit_depth: c_int,
    pub g_input_bit_depth: c_uint,
    pub g_timebase: Rational,
    pub g_error_resilient: u32,
    pub g_pass: c_int,
    pub g_lag_in_frames: c_uint,
    pub rc_dropframe_thresh: c_uint,
    pub rc_resize_allowed: c_uint,
    pub rc_scaled_width: c_uint,
    pub rc_scaled_height: c_uint,
    pub rc_resize_up_thresh: c_uint,
    pub rc_resize_down_thresh: c_uint,
    pub rc_end_usage: c_int,
    pub rc_twopass_stats_in: FixedBuf,
    pub rc_firstpass_mb_stats_in: FixedBuf,
    pub rc_target_bitrate: c_uint,
    pub rc_min_quantizer: c_uint,
    pub rc_max_quantizer: c_uint,
    pub rc_undershoot_pct: c_uint,
    pub rc_overshoot_pct: c_uint,
    pub rc_buf_sz: c_uint,
    pub rc_buf_initial_sz: c_uint,
    pub rc_buf_optimal_sz: c_uint,
    pub rc_2pass_vbr_bias_pct: c_uint,
    pub rc_2pass_vbr_minsection_pct: c_uint,
    pub rc_2pass_vbr_maxsection_pct: c_uint,
    pub rc_2pass_vbr_corpus_complexity: c_uint,
    pub kf_mode: c_int,
    pub kf_min_dist: c_uint,
    pub kf_max_dist: c_uint,
}

/// `vpx_codec_dec_cfg_t`, whole.
#[repr(C)]
pub struct DecCfg {
    pub threads: c_uint,
    pub w: c_uint,
    pub h: c_uint,
}

/// `vpx_image_t` up to `stride` (libvpx allocates it; mien only reads it
/// and writes into its planes).
#[repr(C)]
pub struct Image {
    pub fmt: c_int,
    pub cs: c_int,
    pub range: c_int,
    pub w: c_uint,
    pub h: c_uint,
    pub bit_depth: c_uint,
    pub d_w: c_uint,
    pub d_h: c_uint,
    pub r_w: c_uint,
    pub r_h: c_uint,
    pub x_chroma_shift: c_uint,
    pub y_chroma_shift: c_uint,
    pub planes: [*mut u8; 4],
    pub stride: [c_int; 4],
}

/// The frame member of `vpx_codec_cx_pkt_t`'s data union, up to `flags`.
#[repr(C)]
pub struct FramePkt {
    pub buf: *mut c_void,
    pub sz: usize,
    pub pts: i64,
    pub duration: c_ulong,
    pub flags: u32,
}

/// `vpx_codec_cx_pkt_t` as far as a frame packet goes (libvpx owns it).
#[repr(C)]
pub struct CxPkt {
    pub kind: c_int,
    pub frame: FramePkt,
}

/// The functions mien calls, by their C names and C signatures.
pub type Iface = *const c_void;
pub type Ctx = c_void;
pub type IfaceFn = unsafe extern "C" fn() -> Iface;
pub type VersionFn = unsafe extern "C" fn() -> c_int;
pub type EncConfigDefaultFn = unsafe extern "C" fn(Iface, *mut EncCfg, c_uint) -> c_int;
pub type EncInitFn = unsafe extern "C" fn(*mut Ctx, Iface, *const EncCfg, c_long, c_int) -> c_int;
pub type DecInitFn = unsafe extern "C" fn(*mut Ctx, Iface, *const DecCfg, c_long, c_int) -> c_int;
pub type ImgAllocFn = unsafe extern "C" fn(*mut Image, c_int, c_uint, c_uint, c_uint) -> *mut Image;
pub type ImgFreeFn = unsafe extern "C" fn(*mut Image);
pub type DestroyFn = unsafe extern "C" fn(*mut Ctx) -> c_int;
pub type ControlFn = unsafe extern "C" fn(*mut Ctx, c_int, ...) -> c_int;
pub type EncodeFn = unsafe extern "C" fn(*mut Ctx, *const Image, i64, c_ulong, c_long, c_ulong) -> c_int;
pub type GetCxDataFn = unsafe extern "C" fn(*mut Ctx, *mut *const c_void) -> *const CxPkt;
pub type DecodeFn = unsafe extern "C" fn(*mut Ctx, *const u8, c_uint, *mut c_void, c_long) -> c_int;
pub type GetFrameFn = unsafe extern "C" fn(*mut Ctx, *mut *const c_void) -> *mut Image;
pub type ErrorDetailFn = unsafe extern "C" fn(*const Ctx) -> *const std::os::raw::c_char;
pub type ErrToStringFn = unsafe extern "C" fn(c_int) -> *const std::os::raw::c_char;

/// The probe's keys for the offsets and sizes mien's structs must match:
/// the compiler's value for each, and the one `tools/vpx-abi.sh` printed
/// for every release on x86-64 Linux (LP64; the same in all of them).
pub fn layout() -> Vec<(&'static str, usize, usize)> {
    use std::mem::{offset_of, size_of};
    let frame = offset_of!(CxPkt, frame);
    vec![
        ("vpx_codec_enc_cfg_t.g_threads", offset_of!(EncCfg, g_threads), 4),
        ("vpx_codec_enc_cfg_t.g_w", offset_of!(EncCfg, g_w), 12),
        ("vpx_codec_enc_cfg_t.g_h", offset_of!(EncCfg, g_h), 16),
        ("vpx_codec_enc_cfg_t.g_timebase", offset_of!(EncCfg, g_timebase), 28),
        ("vpx_codec_enc_cfg_t.g_pass", offset_of!(EncCfg, g_pass), 40),
        (
            "vpx_codec_enc_cfg_t.g_lag_in_frames",
            offset_of!(EncCfg, g_lag_in_frames),
            44,
        ),
        (
            "vpx_codec_enc_cfg_t.rc_dropframe_thresh",
            offset_of!(EncCfg, rc_dropframe_thresh),
            48,
        ),
        ("vpx_codec_enc_cfg_t.rc_end_usage", offset_of!(EncCfg, rc_end_usage), 72),
        (
            "vpx_codec_enc_cfg_t.rc_min_quantizer",
            offset_of!(EncCfg, rc_min_quantizer),
            116,
        ),
        (
            "vpx_codec_enc_cfg_t.rc_max_quantizer",
            offset_of!(EncCfg, rc_max_quantizer),
            120,
        ),
        ("vpx_codec_enc_cfg_t.kf_mode", offset_of!(EncCfg, kf_mode), 160),
        ("vpx_codec_enc_cfg_t.kf_min_dist", offset_of!(EncCfg, kf_min_dist), 164),
        ("vpx_codec_enc_cfg_t.kf_max_dist", offset_of!(EncCfg, kf_max_dist), 168),
        ("sizeof.vpx_codec_dec_cfg_t", size_of::<DecCfg>(), 12),
        ("vpx_codec_dec_cfg_t.threads", offset_of!(DecCfg, threads), 0),
        ("vpx_codec_dec_cfg_t.w", offset_of!(DecCfg, w), 4),
        ("vpx_codec_dec_cfg_t.h", offset_of!(DecCfg, h), 8),
        ("vpx_image_t.fmt", offset_of!(Image, fmt), 0),
        ("vpx_image_t.d_w", offset_of!(Image, d_w), 24),
        ("vpx_image_t.d_h", offset_of!(Image, d_h), 28),
        ("vpx_image_t.planes", offset_of!(Image, planes), 48),
        ("vpx_image_t.stride", offset_of!(Image, stride), 80),
        ("vpx_codec_cx_pkt_t.kind", offset_of!(CxPkt, kind), 0),
        (
            "vpx_codec_cx_pkt_t.data.frame.buf",
            frame + offset_of!(FramePkt, buf),
            8,
        ),
        ("vpx_codec_cx_pkt_t.data.frame.sz", frame + offset_of!(FramePkt, sz), 16),
        (
            "vpx_codec_cx_pkt_t.data.frame.pts",
            frame + offset_of!(FramePkt, pts),
            24,
        ),
        (
            "vpx_codec_cx_pkt_t.data.frame.flags",
            frame + offset_of!(FramePkt, flags),
            40,
        ),
    ]
}

/// The probe's keys for the constants, with mien's value for each.
pub fn constants() -> Vec<(&'static str, i64)> {
    vec![
        ("VPX_CODEC_OK", VPX_CODEC_OK as i64),
        ("VPX_CODEC_CX_FRAME_PKT", VPX_CODEC_CX_FRAME_PKT as i64),
        ("VPX_FRAME_IS_KEY", VPX_FRAME_IS_KEY as i64),
        ("VPX_RC_ONE_PASS", VPX_RC_ONE_PASS as i64),
        ("VPX_Q", VPX_Q as i64),
        ("VPX_KF_AUTO", VPX_KF_AUTO as i64),
        ("VPX_IMG_FMT_I420", VPX_IMG_FMT_I420 as i64),
        ("VPX_CS_BT_601", VPX_CS_BT_601 as i64),
        ("VPX_DL_GOOD_QUALITY", VPX_DL_GOOD_QUALITY as i64),
        ("VP8E_SET_CPUUSED", VP8E_SET_CPUUSED as i64),
        ("VP8E_SET_ENABLEAUTOALTREF", VP8E_SET_ENABLEAUTOALTREF as i64),
        ("VP8E_SET_CQ_LEVEL", VP8E_SET_CQ_LEVEL as i64),
        ("VP9E_SET_COLOR_SPACE", VP9E_SET_COLOR_SPACE as i64),
    ]
}

/// The size of `vpx_codec_ctx_t` recorded for every release on LP64.
pub const RECORDED_CTX_SIZE: usize = 56;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_ordered_and_fits_the_room() {
        for w in RELEASES.windows(2) {
            assert!(w[0].version < w[1].version, "{:?}", w);
            assert!(w[0].encoder_abi <= w[1].encoder_abi, "{:?}", w);
        }
        assert!(RELEASES.iter().all(|r| r.enc_cfg_size <= ENC_CFG_ROOM));
        const { assert!(RECORDED_CTX_SIZE <= CTX_ROOM) };
        assert!(std::mem::size_of::<EncCfg>() <= RELEASES[0].enc_cfg_size);
        assert_eq!(release(1 << 16 | 12 << 8).map(|r| r.encoder_abi), Some(25));
        assert_eq!(release(1 << 16 | 15 << 8 | 1).map(|r| r.encoder_abi), Some(37));
        assert_eq!(release(1 << 16 | 17 << 8), None);
        assert_eq!(release(2 << 16 | 12 << 8), None);
    }

    #[cfg(all(target_pointer_width = "64", unix))]
    #[test]
    fn the_recorded_layout_is_the_compilers() {
        for (key, ours, recorded) in layout() {
            assert_eq!(ours, recorded, "{key}");
        }
    }
}
