//! libvpx's VP9 encoder and decoder, through `env-libvpx-sys` (the system's
//! libvpx; Debian: libvpx-dev). Each encoder runs single-threaded, so its
//! bytes do not depend on the machine's cores; the colour and alpha
//! streams are encoded on two threads side by side (super::encode_planes).

use std::os::raw::{c_int, c_uint, c_ulong};
use std::ptr;

use vpx_sys as sys;

/// One compressed frame.
#[derive(Debug, Clone)]
pub struct Packet {
    pub pts: i64,
    pub keyframe: bool,
    pub data: Vec<u8>,
}

/// How hard libvpx works (its `--cpu-used` at the "good" deadline; 0 is
/// slowest). 2 is measured in BENCHMARKS.md ("WebM").
pub const SPEED: c_int = 2;

fn check(ctx: *mut sys::vpx_codec_ctx_t, e: sys::vpx_codec_err_t, what: &str) -> Result<(), String> {
    if e == sys::vpx_codec_err_t::VPX_CODEC_OK {
        return Ok(());
    }
    // SAFETY: libvpx returns static or context-owned C strings.
    let text = |p: *const std::os::raw::c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let detail = if ctx.is_null() {
        String::new()
    } else {
        unsafe { text(sys::vpx_codec_error_detail(ctx)) }
    };
    Err(
        format!("{what}: {} {detail}", unsafe { text(sys::vpx_codec_err_to_string(e)) })
            .trim()
            .to_string(),
    )
}

/// A VP9 encoder at a constant quality (`crf`, 0 best – 63 worst), time
/// in milliseconds.
pub struct Encoder {
    // Boxed: libvpx may keep pointers into the context.
    ctx: Box<sys::vpx_codec_ctx_t>,
    // The picture handed to libvpx, in its own layout (strides).
    img: *mut sys::vpx_image_t,
    width: u32,
    height: u32,
}

impl Encoder {
    pub fn new(width: u32, height: u32, crf: u8, keyframe_every: u32) -> Result<Encoder, String> {
        // SAFETY: plain C structs, filled by libvpx before use.
        unsafe {
            let iface = sys::vpx_codec_vp9_cx();
            // Its enums have no zero value: libvpx fills it.
            let mut cfg = std::mem::MaybeUninit::<sys::vpx_codec_enc_cfg_t>::uninit();
            check(
                ptr::null_mut(),
                sys::vpx_codec_enc_config_default(iface, cfg.as_mut_ptr(), 0),
                "libvpx's defaults",
            )?;
            let mut cfg = cfg.assume_init();
            cfg.g_w = width;
            cfg.g_h = height;
            cfg.g_timebase = sys::vpx_rational { num: 1, den: 1000 };
            cfg.g_threads = 1;
            cfg.g_lag_in_frames = 25;
            cfg.g_pass = sys::vpx_enc_pass::VPX_RC_ONE_PASS;
            cfg.rc_end_usage = sys::vpx_rc_mode::VPX_Q;
            cfg.rc_min_quantizer = 0;
            cfg.rc_max_quantizer = 63;
            cfg.rc_dropframe_thresh = 0;
            cfg.kf_mode = sys::vpx_kf_mode::VPX_KF_AUTO;
            cfg.kf_min_dist = 0;
            cfg.kf_max_dist = keyframe_every.max(1);
            let mut ctx: Box<sys::vpx_codec_ctx_t> = Box::new(std::mem::zeroed());
            let c: *mut sys::vpx_codec_ctx_t = &mut *ctx;
            check(
                ptr::null_mut(),
                sys::vpx_codec_enc_init_ver(c, iface, &cfg, 0, sys::VPX_ENCODER_ABI_VERSION as c_int),
                "cannot start libvpx's VP9 encoder",
            )?;
            let img = sys::vpx_img_alloc(ptr::null_mut(), sys::vpx_img_fmt::VPX_IMG_FMT_I420, width, height, 1);
            if img.is_null() {
                sys::vpx_codec_destroy(&mut *ctx);
                return Err("libvpx cannot allocate a picture".into());
            }
            let mut enc = Encoder {
                ctx,
                img,
                width,
                height,
            };
            let c: *mut sys::vpx_codec_ctx_t = &mut *enc.ctx;
            let set = |id: sys::vp8e_enc_control_id, v: c_int| {
                check(
                    c,
                    sys::vpx_codec_control_(c, id as c_int, v),
                    "libvpx refused a setting",
                )
            };
            set(sys::vp8e_enc_control_id::VP8E_SET_CQ_LEVEL, crf.min(63) as c_int)?;
            set(
                sys::vp8e_enc_control_id::VP8E_SET_CPUUSED,
                std::env::var("MIEN_VPX_SPEED")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(SPEED),
            )?;
            set(sys::vp8e_enc_control_id::VP8E_SET_ENABLEAUTOALTREF, 1)?;
            set(
                sys::vp8e_enc_control_id::VP9E_SET_COLOR_SPACE,
                sys::vpx_color_space::VPX_CS_BT_601 as c_int,
            )?;
            Ok(enc)
        }
    }

    /// Encodes one I420 picture (super::yuv's layout: Y at even width ×
    /// even height, then U, then V), shown from `pts` for `duration` ms;
    /// returns the packets ready so far.
    pub fn encode(&mut self, i420: &[u8], pts: i64, duration: u64) -> Result<Vec<Packet>, String> {
        assert_eq!(i420.len(), super::yuv::i420_len(self.width, self.height));
        let (w, h) = (self.width as usize, self.height as usize);
        let (we, he) = (w.div_ceil(2) * 2, h.div_ceil(2) * 2);
        let (y, uv) = i420.split_at(we * he);
        let (u, v) = uv.split_at((we / 2) * (he / 2));
        // SAFETY: `img` was allocated by libvpx for this size; each row
        // copied is within its plane (rows × stride).
        unsafe {
            let img = &mut *self.img;
            for (k, plane, pw, ph, stride) in [
                (0, y, w, h, we),
                (1, u, w.div_ceil(2), h.div_ceil(2), we / 2),
                (2, v, w.div_ceil(2), h.div_ceil(2), we / 2),
            ] {
                for row in 0..ph {
                    ptr::copy_nonoverlapping(
                        plane[row * stride..].as_ptr(),
                        img.planes[k].add(row * img.stride[k] as usize),
                        pw,
                    );
                }
            }
            self.submit(self.img, pts, duration)
        }
    }

    /// The packets still in the encoder's look-ahead.
    pub fn finish(&mut self) -> Result<Vec<Packet>, String> {
        let mut out = Vec::new();
        loop {
            let got = unsafe { self.submit(ptr::null(), 0, 0)? };
            if got.is_empty() {
                return Ok(out);
            }
            out.extend(got);
        }
    }

    unsafe fn submit(&mut self, img: *const sys::vpx_image_t, pts: i64, duration: u64) -> Result<Vec<Packet>, String> {
        let c: *mut sys::vpx_codec_ctx_t = &mut *self.ctx;
        unsafe {
            check(
                c,
                sys::vpx_codec_encode(c, img, pts, duration as c_ulong, 0, sys::VPX_DL_GOOD_QUALITY as c_ulong),
                "libvpx cannot encode a frame",
            )?;
            let mut out = Vec::new();
            let mut iter: sys::vpx_codec_iter_t = ptr::null();
            loop {
                let pkt = sys::vpx_codec_get_cx_data(c, &mut iter);
                if pkt.is_null() {
                    break;
                }
                if (*pkt).kind == sys::vpx_codec_cx_pkt_kind::VPX_CODEC_CX_FRAME_PKT {
                    let f = (*pkt).data.frame;
                    out.push(Packet {
                        pts: f.pts,
                        keyframe: f.flags & sys::VPX_FRAME_IS_KEY != 0,
                        data: std::slice::from_raw_parts(f.buf as *const u8, f.sz as usize).to_vec(),
                    });
                }
            }
            Ok(out)
        }
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        // SAFETY: initialised in new().
        unsafe {
            sys::vpx_codec_destroy(&mut *self.ctx);
            sys::vpx_img_free(self.img);
        }
    }
}

/// A decoded picture: 8-bit Y, U, V planes (chroma at half size, rounded
/// up), rows packed.
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub y: Vec<u8>,
    pub u: Vec<u8>,
    pub v: Vec<u8>,
}

/// libvpx's VP9 decoder.
pub struct Decoder {
    ctx: Box<sys::vpx_codec_ctx_t>,
}

impl Decoder {
    pub fn new() -> Result<Decoder, String> {
        // SAFETY: as for the encoder.
        unsafe {
            let mut ctx: Box<sys::vpx_codec_ctx_t> = Box::new(std::mem::zeroed());
            let cfg = sys::vpx_codec_dec_cfg_t { threads: 1, w: 0, h: 0 };
            check(
                ptr::null_mut(),
                sys::vpx_codec_dec_init_ver(
                    &mut *ctx,
                    sys::vpx_codec_vp9_dx(),
                    &cfg,
                    0,
                    sys::VPX_DECODER_ABI_VERSION as c_int,
                ),
                "cannot start libvpx's VP9 decoder",
            )?;
            Ok(Decoder { ctx })
        }
    }

    /// Decodes one frame (a VP9 superframe shows one picture).
    pub fn decode(&mut self, data: &[u8]) -> Result<Picture, String> {
        let c: *mut sys::vpx_codec_ctx_t = &mut *self.ctx;
        // SAFETY: the image libvpx returns stays valid until the next call.
        unsafe {
            check(
                c,
                sys::vpx_codec_decode(c, data.as_ptr(), data.len() as c_uint, ptr::null_mut(), 0),
                "libvpx cannot decode a frame",
            )?;
            let mut iter: sys::vpx_codec_iter_t = ptr::null();
            let img = sys::vpx_codec_get_frame(c, &mut iter);
            if img.is_null() {
                return Err("a VP9 frame that shows no picture".into());
            }
            let img = &*img;
            if img.fmt != sys::vpx_img_fmt::VPX_IMG_FMT_I420 {
                return Err(format!("a VP9 picture in {:?}, not 8-bit 4:2:0", img.fmt));
            }
            let (w, h) = (img.d_w as usize, img.d_h as usize);
            let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
            let plane = |k: usize, pw: usize, ph: usize| -> Vec<u8> {
                let stride = img.stride[k] as usize;
                let mut out = Vec::with_capacity(pw * ph);
                for row in 0..ph {
                    out.extend_from_slice(std::slice::from_raw_parts(img.planes[k].add(row * stride), pw));
                }
                out
            };
            Ok(Picture {
                width: w as u32,
                height: h as u32,
                y: plane(0, w, h),
                u: plane(1, cw, ch),
                v: plane(2, cw, ch),
            })
        }
    }
}

impl Drop for Decoder {
    fn drop(&mut self) {
        // SAFETY: initialised in new().
        unsafe {
            sys::vpx_codec_destroy(&mut *self.ctx);
        }
    }
}
