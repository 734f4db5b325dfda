//! Reading inputs safely: every file mien reads goes through [`open`].
//!
//! - Only regular files are read. A FIFO, a device (`/dev/zero`), a socket or
//!   a folder — named directly or through a symlink — is refused with its
//!   name. The file is opened non-blocking, so opening a FIFO cannot wait for
//!   a writer, and then checked on the open descriptor, so it cannot be
//!   swapped between the check and the read.
//! - Every read is bounded: text inputs by [`Limits::text_bytes`], pictures
//!   and recordings by [`Limits::media_bytes`]; a longer file is a limit
//!   error naming the file, the limit and its flag.
//! - A leading UTF-8 byte-order mark (Windows editors write one) is dropped
//!   from every text input.
//! - Each file opened is remembered by identity (device and inode, after
//!   symlinks), so that [`crate::encode::write`] can refuse to write over any input
//!   of the run, whatever name or link it is reached by.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Place, Result};
use crate::limits::Limits;

/// A file's identity: the same for every name, hard link or symlink of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileId {
    dev: u64,
    ino: u64,
}

impl FileId {
    pub fn of(meta: &std::fs::Metadata) -> FileId {
        use std::os::unix::fs::MetadataExt;
        FileId {
            dev: meta.dev(),
            ino: meta.ino(),
        }
    }
    /// The identity of what `path` names (symlinks followed), if it exists.
    pub fn of_path(path: &Path) -> Option<FileId> {
        std::fs::metadata(path).ok().map(|m| FileId::of(&m))
    }
}

/// Every input opened by this process, by identity.
static OPENED: Mutex<Vec<(PathBuf, FileId)>> = Mutex::new(Vec::new());

fn remember(path: &Path, id: FileId) {
    let mut opened = OPENED.lock().unwrap_or_else(|e| e.into_inner());
    if input_among(&opened, id).is_none() {
        opened.push((path.to_path_buf(), id));
    }
}

/// The input (as it was named) that `id` is, if any.
pub fn input_named(id: FileId) -> Option<PathBuf> {
    input_among(&OPENED.lock().unwrap_or_else(|e| e.into_inner()), id)
}

/// The name in `opened` that still names the file `id`. A name since
/// deleted no longer names the input: its inode may be another file's now
/// (a long-lived studio, or tests in one process).
fn input_among(opened: &[(PathBuf, FileId)], id: FileId) -> Option<PathBuf> {
    opened
        .iter()
        .find(|(p, i)| *i == id && FileId::of_path(p) == Some(id))
        .map(|(p, _)| p.clone())
}

/// What a file that is not a regular file is, for messages ("a folder",
/// "a device" …); `None` for a regular file or a symlink. Shared by the
/// readers here and the writers' refusal of special targets.
pub fn special_kind(ft: std::fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    Some(if ft.is_file() || ft.is_symlink() {
        return None;
    } else if ft.is_dir() {
        "a folder"
    } else if ft.is_fifo() {
        "a named pipe (FIFO)"
    } else if ft.is_char_device() || ft.is_block_device() {
        "a device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    })
}

/// Opens `path` for reading if it is a regular file, and remembers it as an
/// input. `what` names it in errors ("the timeline", "the face image").
pub fn open(path: &Path, what: &'static str) -> Result<(File, u64)> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
        .open(path)
        .map_err(|e| Error::io(path, read_action(what), e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, read_action(what), e))?;
    if !meta.is_file() {
        return Err(Error::bad(
            Place::new(path, ""),
            format!(
                "cannot read {what}: it is {}, not a regular file",
                special_kind(meta.file_type()).unwrap_or("not a regular file")
            ),
            "give a file saved on disk",
        ));
    }
    remember(path, FileId::of(&meta));
    Ok((file, meta.len()))
}

fn read_action(what: &str) -> String {
    format!("cannot read {what}")
}

fn too_big(path: &Path, size: u64, limit: u64, flag: &str) -> Error {
    Error::limit(
        Place::new(path, ""),
        format!("a file of {} bytes or more", size),
        format!("{limit} bytes"),
        flag,
    )
}

/// Reads at most `limit` bytes of `path`; a longer file (or one that grows
/// while it is read) is a limit error.
fn read_bounded(path: &Path, what: &'static str, limit: u64, flag: &str) -> Result<Vec<u8>> {
    let (file, len) = open(path, what)?;
    if len > limit {
        return Err(too_big(path, len, limit, flag));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, read_action(what), e))?;
    if bytes.len() as u64 > limit {
        return Err(too_big(path, bytes.len() as u64, limit, flag));
    }
    Ok(bytes)
}

/// Reads a binary input of at most `limit` bytes (`flag` raises it).
pub fn read_bytes(path: &Path, what: &'static str, limit: u64, flag: &str) -> Result<Vec<u8>> {
    read_bounded(path, what, limit, flag)
}

/// Reads a text input: a regular file, at most `limits.text_bytes`, UTF-8,
/// without a leading byte-order mark.
pub fn read_text(path: &Path, what: &'static str, limits: &Limits) -> Result<String> {
    let bytes = read_bounded(path, what, limits.text_bytes, "--max-input-bytes")?;
    match String::from_utf8(bytes) {
        Ok(text) => Ok(strip_bom(&text).to_string()),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            Err(Error::bad(
                Place::new(path, format!("line {line}")),
                format!("{what} is not UTF-8 text (byte {at})"),
                "save it as UTF-8",
            ))
        }
    }
}

/// Opens a picture or recording for a streaming decoder: a regular file of
/// at most `limits.media_bytes`, read through a bound.
pub fn open_media(path: &Path, what: &'static str, limits: &Limits) -> Result<std::io::BufReader<File>> {
    let (file, len) = open(path, what)?;
    if len > limits.media_bytes {
        return Err(too_big(path, len, limits.media_bytes, "--max-media-bytes"));
    }
    Ok(std::io::BufReader::new(file))
}

/// `text` without a leading UTF-8 byte-order mark.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Parses TOML into `T`; a syntax or schema error names the file, line and
/// column.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    let text = strip_bom(text);
    toml::from_str(text).map_err(|e| {
        let at = match e.span() {
            Some(span) => {
                // Byte positions: count bytes, so a span inside a multi-byte
                // character cannot panic.
                let before = &text.as_bytes()[..span.start.min(text.len())];
                let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
                let col = before.len() - before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {col}")
            }
            None => String::new(),
        };
        Error::bad(Place::new(file, at), plain_message(e.message().trim_end()), "")
    })
}

/// serde_json's message without its " at line L column C" (the place says
/// it already), in plain words ([`plain_message`]).
pub fn json_message(e: &serde_json::Error) -> String {
    let what = e.to_string();
    plain_message(what.split(" at line ").next().unwrap_or(&what))
}

/// A parser's message in words a person uses: serde names the Rust types a
/// value was read into (`expected u32`, `struct RawBlink`, `untagged enum
/// RawLoop`); those become what the file may write there.
pub fn plain_message(message: &str) -> String {
    const TYPES: [(&str, &str); 12] = [
        ("expected u8", "expected a whole number from 0 to 255"),
        ("expected u16", "expected a whole number from 0 to 65535"),
        ("expected u32", "expected a whole number from 0 to 4294967295"),
        ("expected u64", "expected a whole number, 0 or more"),
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected i32", "expected a whole number"),
        ("expected i64", "expected a whole number"),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
        ("expected a sequence", "expected a list ([…])"),
        ("expected a map", "expected a table ({ key = value })"),
        ("expected a boolean", "expected true or false"),
    ];
    const FOUND: [(&str, &str); 6] = [
        ("invalid value: integer ", "the number "),
        ("invalid type: integer ", "found the number "),
        ("invalid type: floating point ", "found the number "),
        ("invalid type: string ", "found the text "),
        ("invalid type: boolean ", "found "),
        (
            "floating-point number overflowed",
            "the number is too large (at most about 1.8e308)",
        ),
    ];
    let mut s = message.to_string();
    for (from, to) in TYPES.iter().chain(FOUND.iter()) {
        s = s.replace(from, to);
    }
    if s.starts_with("the number ") && s.contains(", expected a whole number") {
        s = s.replacen(", expected", " is out of range: expected", 1);
    }
    // `expected struct RawBlink` / `… untagged enum RawLoop`: the type's name
    // is mien's, not the file's.
    if let Some(i) = s.find("expected struct ") {
        s.truncate(i);
        s.push_str("expected a table ({ key = value })");
    }
    if s.contains("did not match any variant of untagged enum") {
        s = "this value is not one of the forms this key takes (docs/timeline.md lists them)".into();
    }
    s
}

/// Parses JSON into `T`; an error names the file, line and column.
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    let text = strip_bom(text);
    serde_json::from_str(text).map_err(|e| {
        let what = json_message(&e);
        Error::bad(
            Place::new(file, format!("line {}, column {}", e.line(), e.column())),
            what,
            "",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_deleted_is_no_longer_an_input() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("face.json");
        std::fs::write(&path, "{}").unwrap();
        let id = FileId::of_path(&path).unwrap();
        remember(&path, id);
        assert_eq!(input_named(id), Some(path.clone()));
        std::fs::remove_file(&path).unwrap();
        assert_eq!(input_named(id), None, "a deleted input's inode may be another file's");
    }
}
