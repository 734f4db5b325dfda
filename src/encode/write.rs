//! Writing outputs without losing anything.
//!
//! An [`Output`] is written to a temporary beside its target and moved into
//! place only by [`Output::commit`], when it is complete:
//!
//! - On Linux the temporary is an unnamed file (`O_TMPFILE`) in the target's
//!   folder, linked into place when complete: nothing can be planted at its
//!   name because it has none, and even SIGKILL or a power cut leaves no
//!   visible temporary. Elsewhere (or on a file system without `O_TMPFILE`)
//!   it is a hidden file with an unpredictable name, created exclusively
//!   (`O_EXCL`, so a symlink planted there is never followed) and removed
//!   on any error or signal.
//! - Temporary names are short (`.mien-XXXXXX.tmp`), so any target name the
//!   file system allows also works for its temporary.
//! - A target that is a symlink is replaced by the new file; the link's
//!   target is never written through (what editors do). A target that is a
//!   device, a FIFO or a socket is refused, never replaced.
//! - An output that is any input of the run — by identity (device and
//!   inode), whatever name, hard link or symlink reaches it — is refused,
//!   when the output is created and again just before it is moved into place.
//! - A stop asked for by a signal is honoured just before the move: the old
//!   target stays and the temporary goes.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result};
use crate::input::{FileId, input_named};

/// Refuses `target` if it is (or links to) a file this run has read.
pub fn refuse_input(target: &Path) -> Result<()> {
    if let Some(id) = FileId::of_path(target)
        && let Some(input) = input_named(id)
    {
        return Err(Error::bad(
            Place::new(target, ""),
            format!("the output is the input {}", input.display()),
            "write the output somewhere else",
        ));
    }
    Ok(())
}

/// Refuses a `target` that exists but is not a regular file or a symlink: a
/// device (`/dev/null`), a FIFO or a socket is never replaced by a file.
pub fn refuse_special(target: &Path) -> Result<()> {
    let kind = std::fs::symlink_metadata(target)
        .ok()
        .and_then(|m| crate::input::special_kind(m.file_type()))
        // A folder is refused by `Output::create` with its own hint.
        .filter(|k| *k != "a folder");
    match kind {
        None => Ok(()),
        Some(kind) => Err(Error::bad(
            Place::new(target, ""),
            format!("the output is {kind}, not a file"),
            "mien writes files: name a file (and `cat` it wherever it should go)",
        )),
    }
}

/// The folder a file output goes into (created if missing).
fn folder_of(target: &Path) -> Result<PathBuf> {
    let dir = target
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, "cannot create the output folder", e))?;
    Ok(dir)
}

/// Names for every named temporary mien makes: hidden and unpredictable.
fn temp_builder() -> tempfile::Builder<'static, 'static> {
    use std::os::unix::fs::PermissionsExt;
    let mut b = tempfile::Builder::new();
    b.prefix(".mien-")
        .suffix(".tmp")
        // Like a file mien creates directly (the umask applies).
        .permissions(std::fs::Permissions::from_mode(0o666));
    b
}

/// One output file being written.
pub struct Output {
    target: PathBuf,
    dir: PathBuf,
    file: File,
    /// `None`: an unnamed `O_TMPFILE`; else a named temporary, removed when
    /// dropped.
    named: Option<tempfile::TempPath>,
}

impl Output {
    /// Starts writing `target`: refuses a folder or an input, creates the
    /// target's folder and the temporary.
    pub fn create(target: &Path) -> Result<Output> {
        Self::create_as(target, true)
    }

    /// [`Output::create`]; `unnamed: false` skips `O_TMPFILE` (the fallback
    /// path, tested on systems that have it).
    fn create_as(target: &Path, unnamed: bool) -> Result<Output> {
        if target.is_dir() {
            return Err(Error::bad(
                Place::new(target, ""),
                "the output is a folder",
                "give a file name, e.g. out/face.png",
            ));
        }
        refuse_special(target)?;
        refuse_input(target)?;
        let dir = folder_of(target)?;
        let (file, named) = match unnamed.then(|| unnamed_in(&dir)).flatten() {
            Some(file) => (file, None),
            None => {
                let tmp = temp_builder()
                    .tempfile_in(&dir)
                    .map_err(|e| Error::io(target, "cannot create the output", e))?;
                let (file, path) = tmp.into_parts();
                (file, Some(path))
            }
        };
        Ok(Output {
            target: target.to_path_buf(),
            dir,
            file,
            named,
        })
    }

    /// The target path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A handle that writes into the temporary (for encoders that own
    /// their writer).
    pub fn writer(&self) -> Result<File> {
        self.file
            .try_clone()
            .map_err(|e| Error::io(&self.target, "cannot create the output", e))
    }

    /// [`Output::writer`] for an encoder that streams a large file: every
    /// few MiB written, it asks the system to start writing them to disk
    /// ([`Streaming`]), so the final sync in [`Output::commit`] waits for
    /// little more than the last of them.
    pub fn streaming_writer(&self) -> Result<Streaming> {
        Ok(Streaming {
            file: self.writer()?,
            written: 0,
            started: 0,
        })
    }

    /// Moves the complete temporary into place; returns its size in bytes.
    /// A pending stop, an output that turned out to be an input, or a
    /// failed move leaves the old target as it was and no temporary.
    pub fn commit(self) -> Result<u64> {
        crate::cancel::check()?;
        self.file.sync_all().map_err(|e| Error::write(&self.target, e))?;
        refuse_special(&self.target)?;
        refuse_input(&self.target)?;
        let len = self.file.metadata().map_err(|e| Error::write(&self.target, e))?.len();
        let Output {
            target,
            dir,
            file,
            named,
        } = self;
        let moved = |e: std::io::Error| Error::io(&target, "cannot move the output into place", e);
        match named {
            Some(path) => path.persist(&target).map_err(|e| moved(e.error))?,
            None => link_into_place(&file, &dir, &target).map_err(moved)?,
        }
        Ok(len)
    }
}

/// Bytes written between two requests to start writing back ([`Streaming`]).
const WRITE_BACK: u64 = 4 << 20;

/// A temporary's writer that, every 4 MiB (`WRITE_BACK`), starts the
/// system writing them to disk without waiting for it (on Linux,
/// `posix_fadvise(DONTNEED)` on the range, which starts its write-back and
/// drops the pages once written). Writing a 40 MB GIF, the sync before the
/// rename then no longer waits for all 40 MB at the end of the render.
pub struct Streaming {
    file: File,
    written: u64,
    started: u64,
}

impl Write for Streaming {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.written += n as u64;
        if self.written - self.started >= WRITE_BACK {
            #[cfg(target_os = "linux")]
            {
                use rustix::fs::{Advice, fadvise};
                let len = std::num::NonZeroU64::new(self.written - self.started);
                // Only advice: a system that ignores it syncs it all at the end.
                let _ = fadvise(&self.file, self.started, len, Advice::DontNeed);
            }
            self.started = self.written;
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// An unnamed temporary in `dir`, where the system has them and they can be
/// linked in by `/proc/self/fd`.
fn unnamed_in(dir: &Path) -> Option<File> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{Mode, OFlags};
        if !Path::new("/proc/self/fd").is_dir() {
            return None;
        }
        let fd = rustix::fs::open(
            dir,
            OFlags::WRONLY | OFlags::TMPFILE | OFlags::CLOEXEC,
            Mode::from_raw_mode(0o666),
        )
        .ok()?;
        Some(File::from(fd))
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = dir;
        None
    }
}

/// Gives the unnamed `file` the name `target`: linked straight there when
/// the name is free, else linked under a fresh hidden name and renamed over
/// the target (which replaces a symlink rather than following it).
fn link_into_place(file: &File, dir: &Path, target: &Path) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let proc = format!("/proc/self/fd/{}", file.as_raw_fd());
    let link = |to: &Path| -> std::io::Result<()> {
        rustix::fs::linkat(
            rustix::fs::CWD,
            proc.as_str(),
            rustix::fs::CWD,
            to,
            rustix::fs::AtFlags::SYMLINK_FOLLOW,
        )
        .map_err(std::io::Error::from)
    };
    match link(target) {
        Ok(()) => return Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(e),
    }
    let named = temp_builder().make_in(dir, |p| link(p))?;
    named.into_temp_path().persist(target).map_err(|e| e.error)
}

/// Writes `bytes` to `target` atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    let out = Output::create(target)?;
    out.writer()?.write_all(bytes).map_err(|e| Error::write(target, e))?;
    out.commit().map(|_| ())
}

/// The picture formats a still (or sheet, or overlay) can be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StillFormat {
    Png,
    /// Baseline JPEG at quality 92; transparent pixels are flattened on
    /// white (JPEG has no alpha).
    Jpeg,
}

impl StillFormat {
    /// The format `target`'s extension names, or an error listing those
    /// mien writes (never one format under another's name).
    pub fn of(target: &Path) -> Result<StillFormat> {
        let ext = target.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(StillFormat::Png),
            Some("jpg" | "jpeg") => Ok(StillFormat::Jpeg),
            _ => Err(Error::Unsupported {
                place: Place::new(target, ""),
                what: match ext {
                    Some(e) => format!("mien cannot write a .{} picture", crate::error::shorten(&e, 20)),
                    None => "the output has no extension to tell its format".into(),
                },
                hint: "name it .png (keeps transparency) or .jpg".into(),
            }),
        }
    }
}

/// Encodes `img` in the format its name asks for (see [`StillFormat`]) and
/// writes it atomically.
pub fn write_image(target: &Path, img: &image::RgbaImage) -> Result<()> {
    StillFormat::of(target)?;
    Output::create(target)?.write_image(img).map(|_| ())
}

/// `img` as the PNG file [`Output::write_image`] writes for a `.png` still
/// (the studio serves these bytes, so its "Save PNG" is `mien still`'s).
pub fn png_bytes(img: &image::RgbaImage) -> Result<Vec<u8>> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| Error::Encode {
            file: "the studio's preview".into(),
            what: "cannot encode the picture",
            source: Box::new(e),
        })?;
    Ok(bytes.into_inner())
}

/// `img` as a PNG made for speed, not size (fdeflate's fastest mode with
/// the Up filter): the same pixels as [`png_bytes`] in a tenth of the time,
/// for the studio's live preview.
pub fn png_fast_bytes(img: &image::RgbaImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let fail = |e: png::EncodingError| Error::Encode {
        file: "the studio's preview".into(),
        what: "cannot encode the picture",
        source: Box::new(e),
    };
    {
        let mut enc = png::Encoder::new(&mut bytes, img.width(), img.height());
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fastest);
        let mut w = enc.write_header().map_err(fail)?;
        w.write_image_data(img.as_raw()).map_err(fail)?;
        w.finish().map_err(fail)?;
    }
    Ok(bytes)
}

impl Output {
    /// Encodes `img` into this output in the format its name asks for and
    /// moves it into place. (Created before the work that makes `img`, an
    /// output is checked early and a signal during that work finds it.)
    pub fn write_image(self, img: &image::RgbaImage) -> Result<u64> {
        let target = self.target.clone();
        let format = StillFormat::of(&target)?;
        let mut w = std::io::BufWriter::new(self.writer()?);
        let encoded = match format {
            StillFormat::Png => img.write_to(&mut w, image::ImageFormat::Png),
            StillFormat::Jpeg => {
                let flat = flatten_on_white(img);
                image::codecs::jpeg::JpegEncoder::new_with_quality(&mut w, 92).encode_image(&flat)
            }
        };
        encoded.map_err(|e| match e {
            image::ImageError::IoError(io) => Error::write(&target, io),
            other => Error::Encode {
                file: target.clone(),
                what: "cannot encode the picture",
                source: Box::new(other),
            },
        })?;
        w.into_inner()
            .map_err(|e| Error::write(&target, e.into_error()))?
            .flush()
            .map_err(|e| Error::write(&target, e))?;
        self.commit()
    }
}

/// `img` composited on white, without alpha.
fn flatten_on_white(img: &image::RgbaImage) -> image::RgbImage {
    image::RgbImage::from_fn(img.width(), img.height(), |x, y| {
        let p = img.get_pixel(x, y).0;
        let a = u32::from(p[3]);
        image::Rgb([0, 1, 2].map(|k| ((u32::from(p[k]) * a + 255 * (255 - a) + 127) / 255) as u8))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn both_kinds_of_temporary_commit_or_vanish() {
        for unnamed in [true, false] {
            let dir = tempfile::tempdir().unwrap();
            let target = dir.path().join("out.bin");
            std::fs::write(&target, b"old").unwrap();
            // Dropped before commit: the old file stays, no temporary.
            let out = Output::create_as(&target, unnamed).unwrap();
            out.writer().unwrap().write_all(b"half").unwrap();
            let during = entries(dir.path());
            drop(out);
            assert_eq!(std::fs::read(&target).unwrap(), b"old");
            assert_eq!(entries(dir.path()), vec!["out.bin"], "unnamed: {unnamed}");
            if unnamed {
                assert_eq!(during, vec!["out.bin"], "an unnamed temporary is invisible");
            } else {
                assert_eq!(during.len(), 2, "{during:?}");
                assert!(
                    during[0].starts_with(".mien-") && during[0].ends_with(".tmp"),
                    "{during:?}"
                );
            }
            // Committed: replaced in place, nothing else left.
            let out = Output::create_as(&target, unnamed).unwrap();
            out.writer().unwrap().write_all(b"new").unwrap();
            assert_eq!(out.commit().unwrap(), 3);
            assert_eq!(std::fs::read(&target).unwrap(), b"new");
            assert_eq!(entries(dir.path()), vec!["out.bin"]);
            // With the permissions of a file created directly (the umask
            // applies), not a temporary's 0600.
            use std::os::unix::fs::PermissionsExt;
            let plain = dir.path().join("plain");
            std::fs::File::create(&plain).unwrap();
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&target), mode(&plain), "unnamed: {unnamed}");
            std::fs::remove_file(&plain).unwrap();
            // A new name, and a target that is a symlink (replaced, not
            // followed).
            std::fs::write(dir.path().join("real"), b"keep").unwrap();
            std::os::unix::fs::symlink(dir.path().join("real"), dir.path().join("link")).unwrap();
            for name in ["fresh", "link"] {
                let t = dir.path().join(name);
                let out = Output::create_as(&t, unnamed).unwrap();
                out.writer().unwrap().write_all(b"x").unwrap();
                out.commit().unwrap();
                assert!(std::fs::symlink_metadata(&t).unwrap().is_file());
            }
            assert_eq!(std::fs::read(dir.path().join("real")).unwrap(), b"keep");
            assert_eq!(entries(dir.path()), vec!["fresh", "link", "out.bin", "real"]);
        }
    }
}
