//! Picture: from posed points to pixels. The mesh over the neutral face
//! and its fold guard (`mesh`), the piecewise-affine warp (`warp`), the
//! open mouth's interior (`mouth`) and the drawing primitives they share
//! (`draw`). Imports only from the face model and the ground modules.

pub(crate) mod draw;
pub mod mesh;
pub mod mouth;
pub mod warp;
