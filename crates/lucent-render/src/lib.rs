//! Lucent's GPU mirror of a scene.
//!
//! [`GpuScene`] owns everything the rasterizer and the path tracer read: the vertex/index data
//! of every render primitive (packed in a few large buffers) and the primitive table, the
//! render-node SSBO (`GltfRenderNode`, entry `i` = TLAS instance `i`), materials and textures,
//! lights, a small scene table of device addresses and, on ray-tracing devices, one BLAS per
//! render primitive (`blas[renderPrimID]`) and the TLAS.
//!
//! Data flows one way: the scene's dirty flags drive [`GpuScene::update_scene_changes`], which
//! uploads only what changed; [`GpuScene::validate`] reads the GPU state back and compares it
//! with the CPU scene.

#![warn(missing_docs)]

pub mod accel;
pub mod bench;
mod buffers;
mod deform;
pub mod error;
mod gpu_scene;
pub mod gpu_types;
pub mod lights;
pub mod materials;
pub mod output;
mod probe;
pub mod sheen;
mod sync;
pub mod textures;
mod validate;
pub mod vertex;
pub mod view;

pub use accel::{material_instance_flags, TlasOp, INSTANCE_MASK};
pub use bench::{
    bench_deform, bench_gpu, DeformBenchReport, DeformFrame, GpuBenchReport, RefitQuality,
};
pub use error::{RenderError, Result};
pub use gpu_scene::{GpuScene, GpuSceneOptions, DEFAULT_BLAS_REFITS};
pub use gpu_types::{
    primitive_entry, GltfLight, GltfMaterial, GltfRenderNode, GltfRenderPrimitive, GltfSceneTable,
    GltfTextureInfo, NO_MATERIAL,
};
pub use sync::SyncReport;
pub use textures::{TextureBinding, TEXTURE_LAYOUT};
pub use validate::{
    Mismatch, MismatchKind, DEFORM_DIRECTION_TOLERANCE, DEFORM_POSITION_TOLERANCE, MATRIX_TOLERANCE,
};

/// The GLSL declarations of every GPU struct (`#include` it, or write it next to your shaders).
pub const SCENE_TYPES_GLSL: &str = include_str!("../shaders/scene_types.glsl");
