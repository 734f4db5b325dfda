//! Stopping cleanly on a signal.
//!
//! [`install`] makes SIGINT (Ctrl-C), SIGTERM and SIGHUP set one flag
//! instead of killing the process; every long loop (frames, sheet tiles,
//! benchmark runs) and every output's final move into place calls [`check`],
//! which turns the flag into [`Error::Cancelled`]. The error unwinds through
//! the writers, whose temporaries are removed on drop, so a signal leaves the
//! old output and no temporary; `main` exits with 128 + the signal's number.
//!
//! SIGXFSZ (a write past `ulimit -f`) is caught and ignored, so that the write
//! fails with `EFBIG` and is reported with the file's name, instead of
//! killing mien with a core dump and a temporary left behind.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::error::{Error, Result};

/// The signal that asked to stop, or 0.
static SIGNAL: AtomicUsize = AtomicUsize::new(0);
/// Set by SIGXFSZ; only there so the signal has a harmless handler.
static FILE_TOO_LARGE: AtomicBool = AtomicBool::new(false);

/// Installs the handlers (once per process; later calls do nothing new).
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize)?;
    }
    signal_hook::flag::register(SIGXFSZ, &FILE_TOO_LARGE)?;
    Ok(())
}

/// The signal received, if any.
pub fn requested() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s as i32),
    }
}

/// `Err(Cancelled)` once a stop was asked for.
pub fn check() -> Result<()> {
    match requested() {
        None => Ok(()),
        Some(signal) => Err(Error::Cancelled { signal }),
    }
}
