//! Skins and morph targets: which render nodes draw deformed geometry, with which joint
//! matrices and morph weights, the per-vertex inputs a deformation reads, and a plain CPU
//! reference of the deformation (for tests and the GPU validator).
//!
//! Every render node of a skinned primitive (node with a skin, primitive with `JOINTS_0`
//! and `WEIGHTS_0`) or of a primitive with morph targets is deformed — also in the bind
//! pose. Render nodes that would deform identically (same render primitive, skin and
//! weights source) share one [`Deformation`]. Skinned vertices come out in world space
//! (the skinned mesh node's own transform does not move the mesh), so a skinned render
//! node's world matrix is the identity; morph-only deformation stays in object space.

mod inputs;
mod reference;
mod state;

pub use inputs::{DeformInputs, MorphTarget};
pub use reference::{deform_reference, DeformedVertices};
pub(crate) use state::{DeformState, Derived};

/// One deformed geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformation {
    /// The source render primitive; its UV, colour and index streams are shared.
    pub render_prim: u32,
    /// The skin, or [`crate::NONE`] for morph-only deformation.
    pub skin: u32,
    /// Morph weights in effect, one per morph target (empty without targets).
    pub weights: Vec<f32>,
    /// The render nodes that draw this geometry, ascending.
    pub render_nodes: Vec<u32>,
}
