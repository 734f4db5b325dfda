//! A folder of PNG frames, `frame_0001.png` …
//!
//! The folder may hold anything else: mien only ever replaces or removes the
//! `frame_NNNN.png` files it writes itself, and only once the new set is
//! complete. Frames are written into a private hidden staging folder inside
//! the target (`.mien-XXXXXX.tmp`, mode 0700, removed on any error or
//! signal), then each is renamed onto its name; frames left from an earlier,
//! longer render (`frame_NNNN.png` past the new count, in exactly mien's
//! spelling) are removed after, and the summary says how many. Every other
//! file in the folder stays byte-identical.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use rayon::prelude::*;

use super::{Finished, FrameSink};
use crate::encode::write as output;
use crate::error::{Error, Place, Result};

pub struct PngSequenceSink {
    target: PathBuf,
    staging: Option<tempfile::TempDir>,
    next: usize,
}

/// File name of frame `i` (0-based).
pub fn frame_name(i: usize) -> String {
    format!("frame_{:04}.png", i + 1)
}

/// The 0-based index of a file named exactly as [`frame_name`] names one.
pub fn frame_index(name: &str) -> Option<usize> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".png")?;
    if !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: usize = digits.parse().ok()?;
    (n >= 1 && frame_name(n - 1) == name).then_some(n - 1)
}

/// The existing frame files in `dir`, by index.
fn existing_frames(dir: &Path) -> Result<Vec<(usize, PathBuf)>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, "cannot list the output folder", e))?;
    let mut found = Vec::new();
    for e in entries.flatten() {
        if let Some(i) = e.file_name().to_str().and_then(frame_index) {
            found.push((i, e.path()));
        }
    }
    found.sort();
    Ok(found)
}

impl PngSequenceSink {
    pub fn create(target: &Path) -> Result<PngSequenceSink> {
        if target.exists() && !target.is_dir() {
            return Err(Error::bad(
                Place::new(target, ""),
                "exists and is not a folder",
                "a PNG sequence goes into a folder: name one that is free or a folder",
            ));
        }
        std::fs::create_dir_all(target).map_err(|e| Error::io(target, "cannot create the output folder", e))?;
        // Refuse early if a frame this render would replace is an input.
        for (_, path) in existing_frames(target)? {
            output::refuse_special(&path)?;
            output::refuse_input(&path)?;
        }
        let staging = tempfile::Builder::new()
            .prefix(".mien-")
            .suffix(".tmp")
            .tempdir_in(target)
            .map_err(|e| Error::io(target, "cannot create a staging folder in the output folder", e))?;
        Ok(PngSequenceSink {
            target: target.into(),
            staging: Some(staging),
            next: 0,
        })
    }
}

impl FrameSink for PngSequenceSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let first = self.next;
        self.next += frames.len();
        let dir = self.staging.as_ref().expect("push before finish").path().to_path_buf();
        frames.par_iter().enumerate().try_for_each(|(k, f)| {
            let path = dir.join(frame_name(first + k));
            f.save_with_format(&path, image::ImageFormat::Png).map_err(|e| match e {
                image::ImageError::IoError(io) => Error::write(&path, io),
                other => Error::Encode {
                    file: path.clone(),
                    what: "cannot encode the frame",
                    source: Box::new(other),
                },
            })
        })
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        crate::cancel::check()?;
        let staging = self.staging.take().expect("finish once");
        let mut bytes = 0;
        // Check every name first, so that a refusal changes nothing.
        for i in 0..self.next {
            let to = self.target.join(frame_name(i));
            output::refuse_special(&to)?;
            if to.is_dir() {
                return Err(Error::bad(
                    Place::new(&to, ""),
                    "a folder has a frame's name",
                    "move it away, or write the frames elsewhere",
                ));
            }
            output::refuse_input(&to)?;
        }
        for i in 0..self.next {
            let (from, to) = (staging.path().join(frame_name(i)), self.target.join(frame_name(i)));
            bytes += std::fs::metadata(&from).map(|m| m.len()).unwrap_or(0);
            std::fs::rename(&from, &to).map_err(|e| Error::io(&to, "cannot move the frame into place", e))?;
        }
        let mut removed = 0;
        for (i, path) in existing_frames(&self.target)? {
            if i >= self.next {
                output::refuse_input(&path)?;
                std::fs::remove_file(&path).map_err(|e| Error::io(&path, "cannot remove an older frame", e))?;
                removed += 1;
            }
        }
        staging
            .close()
            .map_err(|e| Error::io(&self.target, "cannot remove the staging folder", e))?;
        let note = (removed > 0).then(|| {
            format!(
                "removed {removed} older frame{} past {} (left from a longer render)",
                if removed == 1 { "" } else { "s" },
                frame_name(self.next - 1)
            )
        });
        Ok(Finished { bytes, note })
    }
}
