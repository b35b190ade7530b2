//! Typed errors of the rasterizer.

use lucent_render::RenderError;
use lucent_vk::VkError;

/// Everything that can go wrong while rasterizing a frame.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// A Vulkan-level failure (allocation, submission, pipeline creation...).
    #[error(transparent)]
    Vulkan(#[from] VkError),
    /// A failure of the scene mirror.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Settings the renderer cannot honour (zero size, unsupported sample count...).
    #[error("invalid raster settings: {0}")]
    Settings(String),
    /// The scene needs more textures than the descriptor array holds.
    #[error("the scene uses {count} textures; the rasterizer binds at most {max}")]
    TooManyTextures {
        /// Textures of the scene.
        count: usize,
        /// Capacity of the descriptor array.
        max: usize,
    },
    /// The GPU mirror does not match the scene (sync it with `update_scene_changes`).
    #[error("the GPU scene is out of sync with the scene: {0}")]
    OutOfSync(String),
    /// The environment image is malformed.
    #[error("invalid environment: {0}")]
    Environment(String),
}

/// Crate result type.
pub type Result<T, E = RasterError> = std::result::Result<T, E>;
