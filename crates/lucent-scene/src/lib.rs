//! Lucent's scene crate: the glTF model as the one source of truth, its validation, and
//! its flattening into render nodes and render primitives with dirty flags. It has no GPU
//! dependency; the GPU crates consume what it derives.
//!
//! Data flows one way: [`Model`] → [`Scene::parse_scene`] → render nodes → GPU.

pub mod accessor;
pub mod anim;
pub mod builder;
pub mod codecs;
pub mod deform;
pub mod demo;
pub mod doc;
pub mod editor;
pub mod error;
pub mod extensions;
pub mod flatten;
pub mod geometry;
pub mod load;
pub mod model;
pub mod save;
mod scene;
pub mod synthetic;
pub mod triangle_order;
pub mod uri;
pub mod validate;

pub use deform::{deform_reference, DeformInputs, Deformation, DeformedVertices, MorphTarget};
pub use error::{Result, SceneError};
pub use flatten::{
    Affine, CameraInstance, DirtyFlags, DirtySet, LightInstance, RenderNode, RenderNodeRegistry,
    RenderPrimitive, Trs, ALL_DIRTY_FRACTION, NONE,
};
pub use load::{load, load_from_slice, LoadOptions};
pub use model::{Container, ImageBytes, Model};
pub use scene::{FlattenOptions, Scene};
