//! libvpx's VP9 encoder and decoder, opened at run time: the build links
//! nothing and needs no headers. The first `.webm` opens the system's shared
//! library (`MIEN_LIBVPX` names one; else `libvpx.so.12`, `.9`, `.8`, `.7`,
//! `.6`, `libvpx.dylib`, `vpx.dll` …), asks its version before any other
//! call, and drives it only if that release is in [`super::vpx_abi`]'s
//! table (whose ABI number and struct sizes it then uses). Each encoder runs
//! single-threaded, so its bytes do not depend on the machine's cores; the
//! colour and alpha streams are encoded on two threads side by side
//! (super::encode_planes).

use std::os::raw::{c_char, c_int, c_uint, c_ulong, c_void};
use std::ptr;
use std::sync::OnceLock;

use super::vpx_abi::{self as abi, Ctx, CxPkt, DecCfg, EncCfg, Iface, Image, Release};

/// One compressed frame.
#[derive(Debug, Clone)]
pub struct Packet {
    pub pts: i64,
    pub keyframe: bool,
    pub data: Vec<u8>,
}

/// How hard libvpx works (its `--cpu-used` at the "good" deadline; 0 is
/// slowest). 2 is measured in docs/benchmarks-history.md ("WebM").
pub const SPEED: c_int = 2;

/// The functions of an opened libvpx.
struct Fns {
    vp9_cx: abi::IfaceFn,
    vp9_dx: abi::IfaceFn,
    enc_config_default: abi::EncConfigDefaultFn,
    enc_init_ver: abi::EncInitFn,
    dec_init_ver: abi::DecInitFn,
    img_alloc: abi::ImgAllocFn,
    img_free: abi::ImgFreeFn,
    destroy: abi::DestroyFn,
    control: abi::ControlFn,
    encode: abi::EncodeFn,
    get_cx_data: abi::GetCxDataFn,
    decode: abi::DecodeFn,
    get_frame: abi::GetFrameFn,
    error_detail: abi::ErrorDetailFn,
    err_to_string: abi::ErrToStringFn,
}

/// An opened libvpx of a known release; never closed.
pub struct Lib {
    /// The name it was opened by.
    pub name: String,
    pub release: Release,
    f: Fns,
    _lib: libloading::Library,
}

/// Why no libvpx could be used.
#[derive(Debug, Clone)]
pub enum LoadError {
    /// None of these names opened.
    NotFound { tried: Vec<String> },
    /// A libvpx opened, but of a release mien has no table for.
    UnknownRelease { name: String, version: String },
    /// It opened but lacks a function, or is not libvpx.
    Broken { name: String, detail: String },
}

impl LoadError {
    /// What went wrong and what to do, in words.
    pub fn what_and_hint(&self) -> (String, String) {
        let install = "install libvpx — Debian/Ubuntu: sudo apt install libvpx9 (Debian 13, Ubuntu 24.04) or \
                       libvpx7 (Debian 12, Ubuntu 22.04); Fedora: sudo dnf install libvpx; Arch: sudo pacman -S \
                       libvpx; macOS: brew install libvpx — or set MIEN_LIBVPX to the library's path, or render \
                       .webp, .gif or .png instead";
        match self {
            LoadError::NotFound { tried } => (
                format!(
                    "writing WebM needs the libvpx library, and none was found on this machine (tried {})",
                    tried.join(", ")
                ),
                install.into(),
            ),
            LoadError::UnknownRelease { name, version } => {
                let first = show(abi::RELEASES[0].version);
                let last = show(abi::RELEASES[abi::RELEASES.len() - 1].version);
                (
                    format!(
                        "{name} is libvpx {version}, a release this mien does not know (it knows {first} to {last})"
                    ),
                    format!(
                        "install a libvpx from {first} to {last} and set MIEN_LIBVPX to its path, \
                         or update mien; or render .webp, .gif or .png instead"
                    ),
                )
            }
            LoadError::Broken { name, detail } => (
                format!("{name} opened but cannot be used as libvpx ({detail})"),
                install.into(),
            ),
        }
    }
}

fn show((a, b, c): (u32, u32, u32)) -> String {
    format!("{a}.{b}.{c}")
}

/// The names tried, in order.
fn candidates() -> Vec<String> {
    if let Some(p) = std::env::var_os("MIEN_LIBVPX") {
        return vec![p.to_string_lossy().into_owned()];
    }
    let names: &[&str] = if cfg!(target_os = "macos") {
        &[
            "libvpx.dylib",
            "/opt/homebrew/lib/libvpx.dylib",
            "/usr/local/lib/libvpx.dylib",
            "/opt/local/lib/libvpx.dylib",
        ]
    } else if cfg!(windows) {
        &["vpx.dll", "libvpx.dll", "libvpx-1.dll"]
    } else {
        &[
            "libvpx.so.12",
            "libvpx.so.9",
            "libvpx.so.8",
            "libvpx.so.7",
            "libvpx.so.6",
            "libvpx.so",
        ]
    };
    names.iter().map(|s| s.to_string()).collect()
}

/// The process's libvpx, opened on first use.
pub fn lib() -> Result<&'static Lib, LoadError> {
    static LIB: OnceLock<Result<Lib, LoadError>> = OnceLock::new();
    LIB.get_or_init(open).as_ref().map_err(Clone::clone)
}

fn open() -> Result<Lib, LoadError> {
    let tried = candidates();
    for name in &tried {
        // SAFETY: opening a shared library runs its initialisers; libvpx's
        // only set up CPU feature tables.
        let Ok(lib) = (unsafe { libloading::Library::new(name) }) else {
            continue;
        };
        return bind(name, lib);
    }
    Err(LoadError::NotFound { tried })
}

fn bind(name: &str, lib: libloading::Library) -> Result<Lib, LoadError> {
    let broken = |detail: String| LoadError::Broken {
        name: name.to_string(),
        detail,
    };
    macro_rules! sym {
        ($t:ty, $s:literal) => {
            // SAFETY: the type is the function's C signature (vpx_abi.rs,
            // checked against the headers by a test).
            *unsafe { lib.get::<$t>(concat!($s, "\0").as_bytes()) }
                .map_err(|_| broken(format!("it has no function {}", $s)))?
        };
    }
    // The version first: nothing else is called on a release not in the
    // table.
    let version: abi::VersionFn = sym!(abi::VersionFn, "vpx_codec_version");
    // SAFETY: `int vpx_codec_version(void)` in every release.
    let v = unsafe { version() };
    let Some(release) = abi::release(v) else {
        let v = v as u32;
        return Err(LoadError::UnknownRelease {
            name: name.to_string(),
            version: show((v >> 16 & 0xff, v >> 8 & 0xff, v & 0xff)),
        });
    };
    let f = Fns {
        vp9_cx: sym!(abi::IfaceFn, "vpx_codec_vp9_cx"),
        vp9_dx: sym!(abi::IfaceFn, "vpx_codec_vp9_dx"),
        enc_config_default: sym!(abi::EncConfigDefaultFn, "vpx_codec_enc_config_default"),
        enc_init_ver: sym!(abi::EncInitFn, "vpx_codec_enc_init_ver"),
        dec_init_ver: sym!(abi::DecInitFn, "vpx_codec_dec_init_ver"),
        img_alloc: sym!(abi::ImgAllocFn, "vpx_img_alloc"),
        img_free: sym!(abi::ImgFreeFn, "vpx_img_free"),
        destroy: sym!(abi::DestroyFn, "vpx_codec_destroy"),
        control: sym!(abi::ControlFn, "vpx_codec_control_"),
        encode: sym!(abi::EncodeFn, "vpx_codec_encode"),
        get_cx_data: sym!(abi::GetCxDataFn, "vpx_codec_get_cx_data"),
        decode: sym!(abi::DecodeFn, "vpx_codec_decode"),
        get_frame: sym!(abi::GetFrameFn, "vpx_codec_get_frame"),
        error_detail: sym!(abi::ErrorDetailFn, "vpx_codec_error_detail"),
        err_to_string: sym!(abi::ErrToStringFn, "vpx_codec_err_to_string"),
    };
    Ok(Lib {
        name: name.to_string(),
        release,
        f,
        _lib: lib,
    })
}

fn opened() -> Result<&'static Lib, String> {
    lib().map_err(|e| e.what_and_hint().0)
}

/// Room for a `vpx_codec_ctx_t`, zeroed; boxed, as libvpx may keep
/// pointers into it.
#[repr(C, align(16))]
struct CtxRoom([u8; abi::CTX_ROOM]);

impl CtxRoom {
    fn new() -> Box<CtxRoom> {
        Box::new(CtxRoom([0; abi::CTX_ROOM]))
    }
    fn ptr(&mut self) -> *mut Ctx {
        self.0.as_mut_ptr().cast()
    }
}

/// Room for any release's `vpx_codec_enc_cfg_t`.
#[repr(C, align(16))]
struct CfgRoom([u8; abi::ENC_CFG_ROOM]);

impl Lib {
    fn check(&self, ctx: *mut Ctx, e: c_int, what: &str) -> Result<(), String> {
        if e == abi::VPX_CODEC_OK {
            return Ok(());
        }
        // SAFETY: libvpx returns static or context-owned C strings.
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let detail = if ctx.is_null() {
            String::new()
        } else {
            text(unsafe { (self.f.error_detail)(ctx) })
        };
        Err(
            format!("{what}: {} {detail}", text(unsafe { (self.f.err_to_string)(e) }))
                .trim()
                .to_string(),
        )
    }
}

/// A VP9 encoder at a constant quality (`crf`, 0 best – 63 worst), time
/// in milliseconds.
pub struct Encoder {
    lib: &'static Lib,
    ctx: Box<CtxRoom>,
    // The picture handed to libvpx, in its own layout (strides).
    img: *mut Image,
    width: u32,
    height: u32,
}

impl Encoder {
    pub fn new(width: u32, height: u32, crf: u8, keyframe_every: u32) -> Result<Encoder, String> {
        let lib = opened()?;
        let f = &lib.f;
        // SAFETY: the configuration's room is larger than the release's
        // struct (vpx_abi's test), libvpx fills it, and EncCfg is its
        // leading fields.
        unsafe {
            let iface: Iface = (f.vp9_cx)();
            let mut room = Box::new(CfgRoom([0; abi::ENC_CFG_ROOM]));
            let cfg: *mut EncCfg = room.0.as_mut_ptr().cast();
            lib.check(
                ptr::null_mut(),
                (f.enc_config_default)(iface, cfg, 0),
                "libvpx's defaults",
            )?;
            let c = &mut *cfg;
            c.g_w = width;
            c.g_h = height;
            c.g_timebase = abi::Rational { num: 1, den: 1000 };
            c.g_threads = 1;
            c.g_lag_in_frames = 25;
            c.g_pass = abi::VPX_RC_ONE_PASS;
            c.rc_end_usage = abi::VPX_Q;
            c.rc_min_quantizer = 0;
            c.rc_max_quantizer = 63;
            c.rc_dropframe_thresh = 0;
            c.kf_mode = abi::VPX_KF_AUTO;
            c.kf_min_dist = 0;
            c.kf_max_dist = keyframe_every.max(1);
            let mut ctx = CtxRoom::new();
            lib.check(
                ptr::null_mut(),
                (f.enc_init_ver)(ctx.ptr(), iface, cfg, 0, lib.release.encoder_abi),
                "cannot start libvpx's VP9 encoder",
            )?;
            let img = (f.img_alloc)(ptr::null_mut(), abi::VPX_IMG_FMT_I420, width, height, 1);
            if img.is_null() {
                (f.destroy)(ctx.ptr());
                return Err("libvpx cannot allocate a picture".into());
            }
            let mut enc = Encoder {
                lib,
                ctx,
                img,
                width,
                height,
            };
            let c = enc.ctx.ptr();
            let set = |id: c_int, v: c_int| lib.check(c, (f.control)(c, id, v), "libvpx refused a setting");
            set(abi::VP8E_SET_CQ_LEVEL, crf.min(63) as c_int)?;
            set(
                abi::VP8E_SET_CPUUSED,
                std::env::var("MIEN_VPX_SPEED")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(SPEED),
            )?;
            set(abi::VP8E_SET_ENABLEAUTOALTREF, 1)?;
            set(abi::VP9E_SET_COLOR_SPACE, abi::VPX_CS_BT_601)?;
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

    unsafe fn submit(&mut self, img: *const Image, pts: i64, duration: u64) -> Result<Vec<Packet>, String> {
        let (lib, c) = (self.lib, self.ctx.ptr());
        unsafe {
            lib.check(
                c,
                (lib.f.encode)(c, img, pts, duration as c_ulong, 0, abi::VPX_DL_GOOD_QUALITY),
                "libvpx cannot encode a frame",
            )?;
            let mut out = Vec::new();
            let mut iter: *const c_void = ptr::null();
            loop {
                let pkt: *const CxPkt = (lib.f.get_cx_data)(c, &mut iter);
                if pkt.is_null() {
                    break;
                }
                if (*pkt).kind == abi::VPX_CODEC_CX_FRAME_PKT {
                    let f = &(*pkt).frame;
                    out.push(Packet {
                        pts: f.pts,
                        keyframe: f.flags & abi::VPX_FRAME_IS_KEY != 0,
                        data: std::slice::from_raw_parts(f.buf as *const u8, f.sz).to_vec(),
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
            (self.lib.f.destroy)(self.ctx.ptr());
            (self.lib.f.img_free)(self.img);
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
    lib: &'static Lib,
    ctx: Box<CtxRoom>,
}

impl Decoder {
    pub fn new() -> Result<Decoder, String> {
        let lib = opened()?;
        // SAFETY: as for the encoder; DecCfg is the whole struct.
        unsafe {
            let mut ctx = CtxRoom::new();
            let cfg = DecCfg { threads: 1, w: 0, h: 0 };
            lib.check(
                ptr::null_mut(),
                (lib.f.dec_init_ver)(ctx.ptr(), (lib.f.vp9_dx)(), &cfg, 0, lib.release.decoder_abi),
                "cannot start libvpx's VP9 decoder",
            )?;
            Ok(Decoder { lib, ctx })
        }
    }

    /// Decodes one frame (a VP9 superframe shows one picture).
    pub fn decode(&mut self, data: &[u8]) -> Result<Picture, String> {
        let (lib, c) = (self.lib, self.ctx.ptr());
        // SAFETY: the image libvpx returns stays valid until the next call.
        unsafe {
            lib.check(
                c,
                (lib.f.decode)(c, data.as_ptr(), data.len() as c_uint, ptr::null_mut(), 0),
                "libvpx cannot decode a frame",
            )?;
            let mut iter: *const c_void = ptr::null();
            let img = (lib.f.get_frame)(c, &mut iter);
            if img.is_null() {
                return Err("a VP9 frame that shows no picture".into());
            }
            let img = &*img;
            if img.fmt != abi::VPX_IMG_FMT_I420 {
                return Err(format!("a VP9 picture in format {:#x}, not 8-bit 4:2:0", img.fmt));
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
            (self.lib.f.destroy)(self.ctx.ptr());
        }
    }
}
