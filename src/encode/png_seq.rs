//! A folder of PNG frames, `frame_0001.png` …, written into a temporary
//! folder beside the target and swapped into place when complete.

use std::path::{Path, PathBuf};

use image::RgbaImage;
use rayon::prelude::*;

use super::FrameSink;
use crate::error::{Error, Result};
use crate::output;

pub struct PngSequenceSink {
    target: PathBuf,
    tmp: PathBuf,
    next: usize,
    done: bool,
}

/// File name of frame `i` (0-based).
pub fn frame_name(i: usize) -> String {
    format!("frame_{:04}.png", i + 1)
}

impl PngSequenceSink {
    pub fn create(target: &Path) -> Result<PngSequenceSink> {
        if target.exists() && !target.is_dir() {
            return Err(Error::bad(
                crate::error::Place::new(target, ""),
                "exists and is not a folder",
                "a PNG sequence goes into a folder: name one that is free or a folder",
            ));
        }
        let tmp = output::temp_for(target)?;
        std::fs::create_dir_all(&tmp).map_err(|e| Error::io(target, "cannot create the output folder", e))?;
        Ok(PngSequenceSink {
            target: target.into(),
            tmp,
            next: 0,
            done: false,
        })
    }
}

impl FrameSink for PngSequenceSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let first = self.next;
        self.next += frames.len();
        frames.par_iter().enumerate().try_for_each(|(k, f)| {
            let path = self.tmp.join(frame_name(first + k));
            f.save_with_format(&path, image::ImageFormat::Png)
                .map_err(|e| Error::Image {
                    file: path.clone(),
                    action: "cannot write the frame",
                    source: e,
                })
        })
    }

    fn finish(mut self: Box<Self>) -> Result<u64> {
        let size: u64 = std::fs::read_dir(&self.tmp)
            .map(|d| d.filter_map(|e| e.ok()?.metadata().ok()).map(|m| m.len()).sum())
            .unwrap_or(0);
        // Swap: an existing folder is moved aside, replaced, then removed.
        let old = self.target.with_file_name(format!(
            ".{}.{}.old",
            self.target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            std::process::id()
        ));
        let had = self.target.exists();
        if had {
            std::fs::rename(&self.target, &old)
                .map_err(|e| Error::io(&self.target, "cannot replace the output folder", e))?;
        }
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            if had {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(Error::io(&self.target, "cannot move the output into place", e));
        }
        if had {
            let _ = std::fs::remove_dir_all(&old);
        }
        self.done = true;
        Ok(size)
    }
}

impl Drop for PngSequenceSink {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
