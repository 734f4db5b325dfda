//! Viseme cues: a mouth shape held over a span of time. Typed visemes,
//! lip-sync files and the sequencer all speak in cues; this module sits below
//! them so none imports another for it.

use crate::clip::Seconds;
use crate::motion::fap::FapVector;

/// Default length of the last cue of a script or timeline when nothing ends
/// it (s).
pub const LAST_VISEME: Seconds = 0.25;

/// One viseme event, resolved: the mouth shape holds from `at` to `end`.
#[derive(Debug, Clone)]
pub struct VisemeCue {
    pub at: Seconds,
    pub end: Seconds,
    pub faps: FapVector,
    /// What the cue was written as (a viseme or mouth-shape name), for
    /// showing the track (the studio); the sequencer reads only `faps`.
    pub label: String,
}
