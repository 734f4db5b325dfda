//! Motion: what moves, and when. FAP vectors (`fap`), the profiles that
//! name them (`profile`, over `profiles/`), the rig that turns a vector into
//! displaced points (`rig`), and time: easing (`ease`), viseme cues (`cue`),
//! lip-sync files and recordings (`lipsync`, `audio`), timelines
//! (`timeline`) and the sequencer that samples one at any time
//! (`sequence`). Imports only from the face model and the ground modules.

pub mod audio;
pub mod cue;
pub mod ease;
pub mod fap;
pub mod lipsync;
pub mod profile;
pub mod rig;
pub mod sequence;
pub mod timeline;
