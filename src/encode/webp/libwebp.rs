//! libwebp's animation encoder, called directly through `libwebp-sys2` (its
//! C sources built by the crate). `webp-animation`'s encoder does not pass
//! libwebp's `method` on and sets lossy coding to one segment (libwebp's
//! default is four), so mien sets up the `WebPConfig` itself: lossy from
//! libwebp's default preset at a quality, lossless at a method and effort.

use std::ffi::CStr;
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

/// An animation being encoded.
pub struct AnimEncoder {
    enc: *mut sys::WebPAnimEncoder,
    config: sys::WebPConfig,
    size: (u32, u32),
}

// SAFETY: the encoder is owned by this value alone and libwebp keeps no
// thread-local state, so it may move to another thread (ThreadedSink).
unsafe impl Send for AnimEncoder {}

impl AnimEncoder {
    /// An encoder for `size` frames; `loop_count` 0 repeats forever.
    pub fn new(size: (u32, u32), loop_count: i32, coding: Coding) -> Result<Self, String> {
        let config = config(coding)?;
        // SAFETY: plain data, initialised by libwebp.
        let mut opts: sys::WebPAnimEncoderOptions = unsafe { std::mem::zeroed() };
        if unsafe { sys::WebPAnimEncoderOptionsInit(&mut opts) } == 0 {
            return Err("libwebp's version does not match its headers".into());
        }
        opts.anim_params.loop_count = loop_count;
        // SAFETY: `opts` is initialised; the sizes were checked (≤ 16383).
        let enc = unsafe { sys::WebPAnimEncoderNew(size.0 as c_int, size.1 as c_int, &opts) };
        if enc.is_null() {
            return Err(format!("libwebp cannot make a {}×{} animation", size.0, size.1));
        }
        Ok(Self { enc, config, size })
    }

    fn error(&self) -> String {
        // SAFETY: libwebp returns a string owned by the encoder (or null).
        let p = unsafe { sys::WebPAnimEncoderGetError(self.enc) };
        if p.is_null() {
            "libwebp failed".into()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }

    /// Adds an RGBA frame that starts at `at_ms`.
    pub fn add(&mut self, rgba: &[u8], at_ms: i32) -> Result<(), String> {
        let (w, h) = self.size;
        assert_eq!(rgba.len(), w as usize * h as usize * 4, "frame of the wrong size");
        // SAFETY: plain data, initialised by libwebp, freed below.
        let mut pic: sys::WebPPicture = unsafe { std::mem::zeroed() };
        if unsafe { sys::WebPPictureInit(&mut pic) } == 0 {
            return Err("libwebp's version does not match its headers".into());
        }
        pic.use_argb = 1;
        pic.width = w as c_int;
        pic.height = h as c_int;
        // SAFETY: `rgba` holds w × h RGBA pixels of stride 4w; libwebp
        // copies them into the picture, which it allocates.
        let imported = unsafe { sys::WebPPictureImportRGBA(&mut pic, rgba.as_ptr(), (w * 4) as c_int) };
        let added = imported != 0 && unsafe { sys::WebPAnimEncoderAdd(self.enc, &mut pic, at_ms, &self.config) } != 0;
        // SAFETY: `pic` was initialised; freeing an unallocated one is a no-op.
        unsafe { sys::WebPPictureFree(&mut pic) };
        if imported == 0 {
            return Err("libwebp is out of memory".into());
        }
        if !added {
            return Err(self.error());
        }
        Ok(())
    }

    /// Ends the last frame at `end_ms` and returns the file's bytes.
    pub fn finish(self, end_ms: i32) -> Result<Vec<u8>, String> {
        // SAFETY: a null frame flushes the encoder, as libwebp documents.
        if unsafe { sys::WebPAnimEncoderAdd(self.enc, ptr::null_mut(), end_ms, ptr::null()) } == 0 {
            return Err(self.error());
        }
        let mut data = sys::WebPData {
            bytes: ptr::null(),
            size: 0,
        };
        // SAFETY: `data` is written by libwebp and freed with WebPDataClear.
        if unsafe { sys::WebPAnimEncoderAssemble(self.enc, &mut data) } == 0 {
            return Err(self.error());
        }
        let bytes = unsafe { std::slice::from_raw_parts(data.bytes, data.size) }.to_vec();
        unsafe { sys::WebPDataClear(&mut data) };
        Ok(bytes)
    }
}

impl Drop for AnimEncoder {
    fn drop(&mut self) {
        // SAFETY: `enc` came from WebPAnimEncoderNew and is deleted once.
        unsafe { sys::WebPAnimEncoderDelete(self.enc) };
    }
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
