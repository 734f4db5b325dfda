//! APNG (png crate): every frame stored whole and lossless, with its delay as
//! the exact fraction 1/fps (or ms when fps is fractional) and the loop count.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::RgbaImage;

use super::{ClipInfo, Finished, FrameSink};
use crate::clip::{Fps, Repeat};
use crate::encode::write as output;
use crate::error::{Error, Result};

pub struct ApngSink {
    target: PathBuf,
    out: Option<output::Output>,
    writer: Option<png::Writer<BufWriter<File>>>,
}

fn png_err(file: &Path, e: png::EncodingError) -> Error {
    match e {
        png::EncodingError::IoError(io) => Error::write(file, io),
        other => Error::Encode {
            file: file.to_path_buf(),
            what: "cannot encode the APNG",
            source: Box::new(other),
        },
    }
}

/// The frame delay as (numerator, denominator) seconds.
pub fn frame_delay(fps: Fps) -> (u16, u16) {
    let fps = fps.get();
    if fps.fract() == 0.0 && fps <= u16::MAX as f64 {
        (1, fps as u16)
    } else {
        (((1000.0 / fps).round().clamp(1.0, u16::MAX as f64)) as u16, 1000)
    }
}

impl ApngSink {
    pub fn create(target: &Path, clip: &ClipInfo) -> Result<ApngSink> {
        let out = output::Output::create(target)?;
        let mut enc = png::Encoder::new(BufWriter::new(out.writer()?), clip.width, clip.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let plays = match clip.repeat {
            Repeat::Forever => 0,
            Repeat::Once => 1,
            Repeat::Times(n) => n as u32 + 1,
        };
        let frames = u32::try_from(clip.frames).map_err(|_| {
            Error::limit(
                crate::error::Place::new(target, ""),
                format!("{} frames", clip.frames),
                "an APNG's 4294967295 frames",
                "",
            )
        })?;
        enc.set_animated(frames, plays).map_err(|e| png_err(target, e))?;
        let (num, den) = frame_delay(clip.fps);
        enc.set_frame_delay(num, den).map_err(|e| png_err(target, e))?;
        let writer = enc.write_header().map_err(|e| png_err(target, e))?;
        Ok(ApngSink {
            target: target.into(),
            out: Some(out),
            writer: Some(writer),
        })
    }
}

impl FrameSink for ApngSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        let w = self.writer.as_mut().expect("push after finish");
        for f in frames {
            w.write_image_data(f.as_raw()).map_err(|e| png_err(&self.target, e))?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        let w = self.writer.take().expect("finish once");
        w.finish().map_err(|e| png_err(&self.target, e))?;
        // Dropped unfinished (an error or a stop), `out` removes its temporary.
        Ok(self.out.take().expect("finish once").commit()?.into())
    }
}
