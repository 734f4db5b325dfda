//! Writing outputs without losing anything: every file is written to a
//! temporary file beside its target and renamed into place, so a failed run
//! leaves the previous file intact and no half-written file behind. An output
//! that is one of the run's inputs is refused.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Place, Result};

/// Refuses an output path that would overwrite an input or is a folder.
pub fn check_target(target: &Path, inputs: &[&Path]) -> Result<()> {
    check_target_kind(target, inputs, false)
}

/// [`check_target`], where `folder` says the output is itself a folder.
pub fn check_target_kind(target: &Path, inputs: &[&Path], folder: bool) -> Result<()> {
    if !folder && target.is_dir() {
        return Err(Error::bad(
            Place::new(target, ""),
            "the output is a folder",
            "give a file name, e.g. out/face.png",
        ));
    }
    for input in inputs {
        let same = match (std::fs::canonicalize(target), std::fs::canonicalize(input)) {
            (Ok(a), Ok(b)) => a == b || (folder && b.starts_with(&a)),
            _ => false,
        };
        if same {
            return Err(Error::bad(
                Place::new(target, ""),
                format!("the output is the input {}", input.display()),
                "write the output somewhere else",
            ));
        }
    }
    Ok(())
}

/// Creates the folder that will hold `target` and names a temporary path
/// beside it (hidden, with this process's ID), where the output is written
/// before [`move_into_place`].
pub fn temp_for(target: &Path) -> Result<PathBuf> {
    let dir = target
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create the output folder", e))?;
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    Ok(dir.join(format!(".{name}.{}.tmp", std::process::id())))
}

/// Renames the finished temporary `tmp` onto `target`; returns the size
/// written. If the rename fails the temporary is removed.
pub fn move_into_place(tmp: &Path, target: &Path) -> Result<u64> {
    std::fs::rename(tmp, target).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        Error::io(target, "cannot move the output into place", e)
    })?;
    Ok(std::fs::metadata(target).map(|m| m.len()).unwrap_or(0))
}

/// Writes `bytes` to `target` atomically (temporary file + rename).
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_for(target)?;
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    let result = written
        .map_err(|e| Error::io(target, "cannot write the output", e))
        .and_then(|()| move_into_place(&tmp, target));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map(|_| ())
}

/// Encodes `img` as PNG and writes it atomically.
pub fn write_png(target: &Path, img: &image::RgbaImage) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| Error::Image {
            file: target.to_path_buf(),
            action: "cannot encode PNG",
            source: e,
        })?;
    write_atomic(target, &bytes)
}
