//! Typed errors of the crate.

use ash::vk;

/// Everything that can go wrong in `lucent-vk`.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// `libvulkan.so.1` (or the platform's loader) could not be loaded.
    #[error("could not load the Vulkan loader: {0}")]
    Loading(#[from] ash::LoadingError),
    /// A Vulkan call returned an error code.
    #[error("{call} failed: {result}")]
    Vulkan {
        /// The Vulkan function (or step) that failed.
        call: &'static str,
        /// The result code it returned.
        result: vk::Result,
    },
    /// Validation was requested but `VK_LAYER_KHRONOS_validation` is not installed.
    #[error(
        "validation was requested (config flag or LUCENT_VALIDATE=1) but the layer \
         VK_LAYER_KHRONOS_validation is not available; install the Khronos validation layers \
         (Debian: vulkan-validationlayers) or turn validation off"
    )]
    ValidationLayerMissing,
    /// Validation was requested but `VK_EXT_debug_utils` is not available.
    #[error("validation was requested but the instance extension VK_EXT_debug_utils is missing")]
    DebugUtilsMissing,
    /// No physical device at all.
    #[error("no Vulkan physical device found")]
    NoDevice,
    /// The selector did not match any device.
    #[error("no Vulkan device matches {0}")]
    NoMatchingDevice(String),
    /// The chosen device lacks something this crate needs.
    #[error("device '{device}' is unsuitable: {reason}")]
    UnsuitableDevice {
        /// The device name.
        device: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// A ray-tracing call was made on a context without ray tracing.
    #[error("ray tracing is not available on this context: {0}")]
    RayTracingUnavailable(String),
    /// GPU memory allocation failed.
    #[error("GPU memory allocation failed: {0}")]
    Allocation(#[from] gpu_allocator::AllocationError),
    /// A host access to a buffer that is not host visible.
    #[error("buffer '{0}' is not host visible (use MemLocation::CpuToGpu or GpuToCpu)")]
    NotHostVisible(String),
    /// An access outside a buffer's range.
    #[error("range {offset}..{end} is outside buffer '{name}' of size {size}")]
    OutOfBounds {
        /// Buffer name.
        name: String,
        /// Start of the range.
        offset: u64,
        /// End of the range.
        end: u64,
        /// Buffer size.
        size: u64,
    },
    /// A format this crate cannot compute texel sizes for.
    #[error("unsupported format for this operation: {0:?}")]
    UnsupportedFormat(vk::Format),
    /// Invalid arguments (sizes mismatched, empty inputs, ...).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// Presenting to a window is not possible (no surface extension, queue cannot present, ...).
    #[error("cannot present to the window: {0}")]
    SurfaceUnsupported(String),
    /// SPIR-V words were malformed.
    #[error("invalid SPIR-V: {0}")]
    InvalidSpirv(&'static str),
}

/// Crate result type.
pub type VkResult<T> = Result<T, VkError>;

/// Helper to attach the failing call name to a `vk::Result`.
pub(crate) trait VkCall<T> {
    fn vk(self, call: &'static str) -> VkResult<T>;
}

impl<T> VkCall<T> for Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> VkResult<T> {
        self.map_err(|result| VkError::Vulkan { call, result })
    }
}
