//! A sink whose encoder runs on a thread of its own (libwebp's and
//! libvpx's encoders may not move between threads), fed through a bounded
//! channel: warping the next frames overlaps with encoding these, and
//! memory stays bounded by the channel, never by the clip.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender};

use image::RgbaImage;

use super::{Finished, FrameSink};
use crate::encode::write as output;
use crate::error::{Error, Result};

/// What an encoder thread made.
pub struct Encoded {
    pub data: Vec<u8>,
    /// Frames received.
    pub pushed: usize,
    /// Frames stored (a frame equal to the one before is shown longer).
    pub stored: usize,
}

impl Encoded {
    /// The summary's note on merged frames.
    pub fn note(&self) -> Option<String> {
        let merged = self.pushed - self.stored;
        (merged > 0).then(|| format!("{merged} frames equal to the one before shown longer, not stored again"))
    }
}

/// Frames in flight between the renderer and the encoder thread.
const IN_FLIGHT: usize = 8;

pub struct ThreadedSink {
    target: PathBuf,
    /// "WebP", "WebM": for messages.
    what: &'static str,
    out: Option<output::Output>,
    frames: Option<SyncSender<RgbaImage>>,
    worker: Option<std::thread::JoinHandle<Result<Encoded>>>,
}

impl ThreadedSink {
    /// Starts `encode` on its own thread; it receives the frames in order
    /// until the sink finishes.
    pub fn create(
        target: &Path,
        what: &'static str,
        encode: impl FnOnce(Receiver<RgbaImage>) -> Result<Encoded> + Send + 'static,
    ) -> Result<ThreadedSink> {
        let out = output::Output::create(target)?;
        let (tx, rx) = std::sync::mpsc::sync_channel(IN_FLIGHT);
        let worker = std::thread::Builder::new()
            .name(format!("mien-{}", what.to_ascii_lowercase()))
            .spawn(move || encode(rx))
            .map_err(|e| Error::io(target, format!("cannot start the {what} encoder"), e))?;
        Ok(ThreadedSink {
            target: target.into(),
            what,
            out: Some(out),
            frames: Some(tx),
            worker: Some(worker),
        })
    }

    /// The encoder thread's result (it ended early only on an error).
    fn join(&mut self) -> Result<Encoded> {
        drop(self.frames.take());
        let worker = self.worker.take().expect("joined once");
        let what = self.what;
        worker
            .join()
            .unwrap_or_else(|_| Err(Error::Internal(format!("the {what} encoder thread panicked"))))
    }
}

impl FrameSink for ThreadedSink {
    fn push(&mut self, frames: Vec<RgbaImage>) -> Result<()> {
        for f in frames {
            let sent = self.frames.as_ref().expect("push after finish").send(f);
            if sent.is_err() {
                // The encoder stopped: its error says why.
                return self.join().map(|_| ());
            }
        }
        Ok(())
    }

    fn waits_on_a_thread(&self) -> bool {
        true
    }

    fn finish(mut self: Box<Self>) -> Result<Finished> {
        let encoded = self.join()?;
        let out = self.out.take().expect("finish once");
        {
            use std::io::Write;
            let mut w = out.writer()?;
            w.write_all(&encoded.data).map_err(|e| Error::write(&self.target, e))?;
        }
        let bytes = out.commit()?;
        Ok(Finished {
            bytes,
            note: encoded.note(),
        })
    }
}

impl Drop for ThreadedSink {
    fn drop(&mut self) {
        // Unfinished (an error or a stop): end the encoder thread; `out`
        // removes its temporary.
        if self.worker.is_some() {
            let _ = self.join();
        }
    }
}
