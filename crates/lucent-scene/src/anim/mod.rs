//! Animation playback: glTF samplers evaluated into a [`Pose`] over the authored model.
//!
//! *Playing is not editing.* The model (`Scene::model().doc`) keeps its authored values;
//! saving writes them and the undo history never sees a pose. The flattening asks the pose
//! first for each node's local transform and visibility ([`Pose::local_affine`],
//! [`Pose::node_visible`]), so the transform fast path and a full flattening agree bit for
//! bit. Posed materials, lights and cameras live in a posed copy of the document that the
//! renderers read through `Scene::render_doc`.
//!
//! - `sampler`: STEP / LINEAR / CUBICSPLINE evaluation of decoded keyframes;
//! - `target`: what a channel drives (core paths and `KHR_animation_pointer` pointers);
//! - `program`: a selection compiled into samplers, writes and the pose layout;
//! - `pose`: the posed values and the lookups the flattening makes;
//! - `json`: the posed copy of the document;
//! - `apply`: `Scene::set_pose` / `clear_pose`, diffing and dirty marking;
//! - `selection`, `summary`: choosing animations and describing them.

mod apply;
mod json;
mod pose;
mod program;
pub mod sampler;
mod selection;
mod summary;
pub mod target;

pub(crate) use apply::light_defs;
pub use apply::PoseReport;
pub use pose::Pose;
pub use selection::AnimationSelection;
pub use summary::{summaries, AnimationSummary};
