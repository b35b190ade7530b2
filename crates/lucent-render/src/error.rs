//! Typed errors of the crate.

use lucent_scene::SceneError;
use lucent_vk::VkError;

/// Everything that can go wrong while mirroring a scene on the GPU.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A Vulkan-level failure (allocation, submission, AS build...).
    #[error(transparent)]
    Vulkan(#[from] VkError),
    /// Decoding a primitive's geometry failed.
    #[error("render primitive {prim}: {source}")]
    Geometry {
        /// The render primitive.
        prim: usize,
        /// What the scene crate reported.
        #[source]
        source: SceneError,
    },
    /// A scene-level failure (e.g. re-flattening in the benchmark).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A value does not fit the GPU format (e.g. more than 2^24 render primitives).
    #[error("scene does not fit the GPU layout: {0}")]
    Limit(String),
    /// A deformation's inputs do not fit its geometry.
    #[error("deformation of render primitive {prim}: {message}")]
    Deform {
        /// The source render primitive.
        prim: u32,
        /// What does not fit.
        message: String,
    },
    /// The last sync failed: the mirror must not be rendered until a sync succeeds.
    #[error("the GPU mirror is out of sync (the last update failed: {0}); update it again before rendering")]
    OutOfSync(String),
}

/// Crate result type.
pub type Result<T, E = RenderError> = std::result::Result<T, E>;
