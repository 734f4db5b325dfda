//! mien makes one face picture talk and emote, with MPEG-4 Facial Animation
//! Parameters and a piecewise-affine mesh warp. No neural network, no GPU.
//! The formats and the face model are documented in the repository's
//! `docs/` (points, units, parameters, expressions, timelines, lip-sync).
//!
//! # A still
//!
//! Load a picture and its landmark file into a [`Subject`], resolve an
//! expression from the built-in profiles, and render it:
//!
//! ```
//! use std::path::Path;
//! use mien::motion::profile::Profiles;
//!
//! let faces = Path::new(env!("CARGO_MANIFEST_DIR")).join("faces");
//! let subject = mien::Subject::load(&faces.join("sample.png"), &faces.join("sample.json"))?;
//! let profiles = Profiles::builtin()?;
//! let smile = profiles.expression("smile", mien::error::Place::new("example", ""))?;
//! let (frame, limited) = subject.render(&profiles.rig, &smile.faps.scaled(1.0));
//! assert_eq!(frame.dimensions(), subject.image().dimensions());
//! assert_eq!(limited.scale, 1.0); // the fold guard did not have to step in
//! assert_ne!(&frame, subject.image()); // the smile moved the mouth
//! # Ok::<(), mien::Error>(())
//! ```
//!
//! # A clip
//!
//! Load a timeline (it names its face; paths in it are relative to it) and
//! render it to the file its name asks for:
//!
//! ```
//! use std::path::Path;
//! use mien::motion::{profile::Profiles, timeline};
//!
//! let root = Path::new(env!("CARGO_MANIFEST_DIR"));
//! let out = std::env::temp_dir().join(format!("mien-doc-{}.gif", std::process::id()));
//! let profiles = Profiles::builtin()?;
//! let overrides = timeline::Overrides {
//!     output: Some(out.to_string_lossy().into_owned()),
//!     size: Some(64),
//!     ..Default::default()
//! };
//! let tl = timeline::load(&root.join("timelines/wink.toml"), &profiles, &overrides)?;
//! let summary = mien::render::render(&tl, &profiles, &mien::render::Silent)?;
//! assert_eq!(summary.frames, tl.frame_count());
//! assert_eq!(std::fs::metadata(&out)?.len(), summary.bytes);
//! # std::fs::remove_file(&out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The pipeline, and the folder that owns each step
//!
//! ```text
//!  load      picture + landmark file ─▶ Face       face/ (model; fdp.rs, ibug.rs:
//!                                                  the file formats), subject.rs
//!  find      picture ─▶ 468 mesh points ─▶ 66      face/finder/ (`--landmarks auto`:
//!            (or iBUG's 68)                        MediaPipe's models on rten)
//!  resolve   profiles/*.toml ─▶ FapVector          motion/profile.rs, fap.rs
//!            timeline ─▶ Timeline                  motion/timeline.rs (lipsync.rs,
//!                                                  audio.rs, cue.rs)
//!  sequence  Timeline × t ─▶ FapVector             motion/sequence.rs, ease.rs
//!  pose      FapVector ─▶ 66 posed points          motion/rig.rs
//!  mesh      posed points ─▶ mesh vertices,        picture/mesh.rs
//!            held back if a triangle would fold
//!  warp      vertices ─▶ pixels                    picture/warp.rs
//!  paint     the open mouth's interior             picture/mouth.rs
//!  encode    frames ─▶ GIF / APNG / WebP /         encode/ (write.rs: every file
//!            PNG frames, stills                    mien writes, atomically)
//! ```
//!
//! `render.rs` drives a timeline through the whole pipeline a window of
//! frames at a time; `sticker.rs` fits a clip to a messenger's preset;
//! `studio/` serves the interactive editor (a local web page that calls
//! the same functions as the commands); `commands.rs` holds the binary's commands as library
//! calls and `bench.rs` its benchmark; `sample.rs` draws the built-in sample
//! face (for examples, tests and benchmarks) and `cartoons.rs` two more in
//! other styles (for tests). The pictures only the command
//! line makes — the contact sheet and the inspection overlay — live with it
//! (`src/cli/`).
//!
//! # The module graph
//!
//! Each stage imports only from the stages below it (`tests/architecture.rs`
//! checks this on every file):
//!
//! ```text
//!  top       lib, subject, render, sticker, studio, commands, bench, sample, cartoons
//!              │
//!  stages    motion     picture     encode      (siblings: none imports another)
//!              │          │           │
//!  model     face ────────┘           │
//!              │                      │
//!  ground    input ─ limits, cancel ─ error, clip, lanes
//! ```
//!
//! The ground modules are what every stage shares: the error type
//! (`error`), the clip's time unit, repeat and output kind (`clip`), resource
//! limits (`limits`), bounded reading of input files (`input`), stopping on
//! a signal (`cancel`) and a pixel's four channels packed to bytes from one
//! vector (`lanes`); and, for the unit tests only, a seeded generator
//! (`test_rng`). Folders group a stage's files so that adding to a
//! stage (a landmark finder in `face/`, an encoder in `encode/`) touches one
//! folder.
#![deny(unsafe_code)]

pub mod bench;
pub mod cancel;
pub mod cartoons;
pub mod clip;
pub mod commands;
pub mod encode;
pub mod error;
pub mod face;
pub mod input;
pub mod lanes;
pub mod limits;
pub mod motion;
pub mod picture;
pub mod render;
pub mod sample;
pub mod sticker;
pub mod studio;
mod subject;
#[cfg(test)]
mod test_rng;

pub use error::{Error, Result};
pub use subject::{Pose, Subject, load_face_files, load_image, load_image_within};
