//! Picture: from posed points to pixels. The mesh over the neutral face
//! and its fold guard (`mesh`), the piecewise-affine warp (`warp`), the
//! open mouth's interior (`mouth`), the eyelids (`eyes`), the creases
//! (`creases`), the regions that must not bend (`rigid`), the drawing
//! primitives they share (`draw`) and the box a frame is drawn in when
//! only part of it changed (`bounds`). Imports only from the face model
//! and the ground modules.

pub mod bounds;
pub mod creases;
/// Drawing primitives. Public only so that the binary's contact sheet and
/// overlay can draw; not part of the library's API.
#[doc(hidden)]
pub mod draw;
pub mod eyes;
pub mod mesh;
pub mod mouth;
pub mod rigid;
pub mod warp;

pub use bounds::Bounds;
