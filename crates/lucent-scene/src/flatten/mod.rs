//! Flattening: the default scene's hierarchy becomes flat arrays of render nodes and
//! render primitives, diffed against the previous state into dirty flags.

pub mod dirty;
mod local;
pub(crate) mod parse;
pub(crate) mod prefetch;
pub mod registry;
pub mod render;
mod transform;
mod traverse;
pub(crate) mod view;

pub use dirty::{DirtyFlags, DirtySet, ALL_DIRTY_FRACTION};
pub use local::{local_affine, node_matrix, Trs};
pub use parse::{material_class, CLASS_NO_CULL, CLASS_OPAQUE};
pub(crate) use prefetch::prefetch;
pub use registry::RenderNodeRegistry;
pub use render::{
    Affine, CameraInstance, LightInstance, PrimitiveKey, RenderNode, RenderPrimitive, NONE,
};
pub(crate) use traverse::GroupOutput;
