//! libwebp's encoder and muxer, called directly through `libwebp-sys2` (its
//! C sources built by the crate): each frame's rectangle is coded as a
//! still WebP ([`encode_still`], so frames can be coded in parallel) and the
//! muxer puts them in one animation ([`assemble`]). mien sets up the
//! `WebPConfig` itself: lossy from libwebp's default preset at a quality
//! (four segments, method 4, as `cwebp -q`), lossless at a method and effort.

use std::os::raw::c_int;
use std::ptr;

use libwebp_sys as sys;

/// How a frame is coded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coding {
    /// VP8 at a quality (0–100), alpha coded losslessly.
    Lossy { quality: f32 },
    /// VP8L at a method (0 fastest – 6 smallest) and effort (0–100).
    Lossless { method: u8, effort: f32 },
}

/// libwebp's encoder settings for `coding` (lossy: its default preset with
/// its method 4, as `cwebp -q`).
fn config(coding: Coding) -> Result<sys::WebPConfig, String> {
    // SAFETY: WebPConfig is plain data; libwebp initialises every field.
    let mut c: sys::WebPConfig = unsafe { std::mem::zeroed() };
    let (quality, lossless, method) = match coding {
        Coding::Lossy { quality } => (quality, 0, 4),
        Coding::Lossless { method, effort } => (effort, 1, method as c_int),
    };
    // SAFETY: `c` is a valid, writable WebPConfig.
    if unsafe { sys::WebPConfigPreset(&mut c, sys::WEBP_PRESET_DEFAULT, quality) } == 0 {
        return Err("libwebp's version does not match its headers".into());
    }
    c.lossless = lossless;
    c.method = method;
    // SAFETY: as above.
    if unsafe { sys::WebPValidateConfig(&c) } == 0 {
        return Err(format!("libwebp refused the settings {coding:?}"));
    }
    Ok(c)
}

/// One frame of an animation: a still WebP of its rectangle, where it
/// goes, how long it shows, and whether it is drawn over what is there.
pub struct Frame {
    pub webp: Vec<u8>,
    pub at: (u32, u32),
    pub duration_ms: i32,
    pub over: bool,
}

/// libwebp's memory writer, as the safe function pointer its picture holds.
extern "C" fn write_to_memory(data: *const u8, size: usize, picture: *const sys::WebPPicture) -> c_int {
    // SAFETY: libwebp calls this with its own data and a picture whose
    // `custom_ptr` is the WebPMemoryWriter set in `encode_still`.
    unsafe { sys::WebPMemoryWrite(data, size, picture) }
}

/// Encodes a `w` × `h` RGBA picture (stride 4w) as a still WebP.
pub fn encode_still(rgba: &[u8], (w, h): (u32, u32), coding: Coding) -> Result<Vec<u8>, String> {
    assert_eq!(rgba.len(), w as usize * h as usize * 4, "picture of the wrong size");
    let config = config(coding)?;
    // SAFETY: plain data, initialised by libwebp, freed below.
    let mut pic: sys::WebPPicture = unsafe { std::mem::zeroed() };
    if unsafe { sys::WebPPictureInit(&mut pic) } == 0 {
        return Err("libwebp's version does not match its headers".into());
    }
    let mut writer: sys::WebPMemoryWriter = unsafe { std::mem::zeroed() };
    // SAFETY: `writer` is valid and writable.
    unsafe { sys::WebPMemoryWriterInit(&mut writer) };
    pic.use_argb = 1;
    pic.width = w as c_int;
    pic.height = h as c_int;
    pic.writer = Some(write_to_memory);
    pic.custom_ptr = (&mut writer as *mut sys::WebPMemoryWriter).cast();
    // SAFETY: `rgba` holds w × h RGBA pixels of stride 4w; libwebp copies
    // them into the picture, which it allocates. `writer` outlives the
    // encoding, which writes into memory it owns.
    let imported = unsafe { sys::WebPPictureImportRGBA(&mut pic, rgba.as_ptr(), (w * 4) as c_int) };
    let encoded = imported != 0 && unsafe { sys::WebPEncode(&config, &mut pic) } != 0;
    let code = pic.error_code;
    // SAFETY: `pic` was initialised; freeing an unallocated one is a no-op.
    unsafe { sys::WebPPictureFree(&mut pic) };
    let bytes = if writer.mem.is_null() {
        Vec::new()
    } else {
        // SAFETY: libwebp wrote `size` bytes at `mem`.
        unsafe { std::slice::from_raw_parts(writer.mem, writer.size) }.to_vec()
    };
    // SAFETY: frees what the writer allocated (or nothing).
    unsafe { sys::WebPMemoryWriterClear(&mut writer) };
    if imported == 0 {
        return Err("libwebp is out of memory".into());
    }
    if !encoded {
        return Err(format!("libwebp could not encode a {w}×{h} frame (error {code})"));
    }
    Ok(bytes)
}

/// An animated WebP of `frames` on a `size` canvas, played `loop_count`
/// times (0: forever), on a transparent background.
pub fn assemble(size: (u32, u32), loop_count: i32, frames: &[Frame]) -> Result<Vec<u8>, String> {
    // SAFETY: a new mux, deleted below.
    let mux = unsafe { sys::WebPMuxNew() };
    if mux.is_null() {
        return Err("libwebp is out of memory".into());
    }
    let result = (|| {
        let check = |e: sys::WebPMuxError, what: &str| {
            if e == sys::WEBP_MUX_OK {
                Ok(())
            } else {
                Err(format!("libwebp could not {what} (mux error {e})"))
            }
        };
        for f in frames {
            let info = sys::WebPMuxFrameInfo {
                bitstream: sys::WebPData {
                    bytes: f.webp.as_ptr(),
                    size: f.webp.len(),
                },
                x_offset: f.at.0 as c_int,
                y_offset: f.at.1 as c_int,
                duration: f.duration_ms,
                id: sys::WEBP_CHUNK_ANMF,
                dispose_method: sys::WEBP_MUX_DISPOSE_NONE,
                blend_method: if f.over {
                    sys::WEBP_MUX_BLEND
                } else {
                    sys::WEBP_MUX_NO_BLEND
                },
                pad: [0],
            };
            // SAFETY: `info` points at bytes that live until the mux is
            // assembled (copy_data 0: the mux refers to them).
            check(unsafe { sys::WebPMuxPushFrame(mux, &info, 0) }, "add a frame")?;
        }
        let params = sys::WebPMuxAnimParams { bgcolor: 0, loop_count };
        // SAFETY: `mux` is valid; the parameters are plain data.
        check(
            unsafe { sys::WebPMuxSetAnimationParams(mux, &params) },
            "set the loop count",
        )?;
        check(
            unsafe { sys::WebPMuxSetCanvasSize(mux, size.0 as c_int, size.1 as c_int) },
            "set the canvas size",
        )?;
        let mut data = sys::WebPData {
            bytes: ptr::null(),
            size: 0,
        };
        // SAFETY: `data` is written by libwebp and freed with WebPDataClear.
        check(
            unsafe { sys::WebPMuxAssemble(mux, &mut data) },
            "assemble the animation",
        )?;
        let bytes = unsafe { std::slice::from_raw_parts(data.bytes, data.size) }.to_vec();
        unsafe { sys::WebPDataClear(&mut data) };
        Ok(bytes)
    })();
    // SAFETY: `mux` came from WebPMuxNew and is deleted once.
    unsafe { sys::WebPMuxDelete(mux) };
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_reach_libwebp() {
        let lossy = config(Coding::Lossy { quality: 80.0 }).unwrap();
        assert_eq!((lossy.lossless, lossy.method, lossy.segments), (0, 4, 4));
        assert_eq!(lossy.quality, 80.0);
        let fast = config(Coding::Lossless { method: 0, effort: 0.0 }).unwrap();
        assert_eq!((fast.lossless, fast.method), (1, 0));
        assert!(config(Coding::Lossless { method: 9, effort: 0.0 }).is_err());
    }
}
