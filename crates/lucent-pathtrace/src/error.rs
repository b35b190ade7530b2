//! Typed errors of the path tracer.

use lucent_render::RenderError;
use lucent_vk::VkError;

/// Everything that can go wrong while path tracing.
#[derive(Debug, thiserror::Error)]
pub enum PathTraceError {
    /// The Vulkan context has no ray-tracing pipeline support; the path tracer cannot run.
    #[error("the path tracer needs hardware ray tracing, which this device/context lacks: {0}")]
    RayTracingUnavailable(String),
    /// The GPU scene has no top-level acceleration structure (built without ray tracing).
    #[error("the GPU scene has no TLAS (was it built on a context without ray tracing?)")]
    NoTlas,
    /// Settings that cannot be rendered (zero size, zero samples, ...).
    #[error("invalid path-trace settings: {0}")]
    InvalidSettings(String),
    /// The environment image is malformed.
    #[error("invalid environment map: {0}")]
    InvalidEnvironment(String),
    /// A Vulkan-level failure.
    #[error(transparent)]
    Vulkan(#[from] VkError),
    /// A failure of the scene mirror.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Crate result type.
pub type Result<T, E = PathTraceError> = std::result::Result<T, E>;
