//! Lucent's Vulkan foundation: headless instance/device creation with optional validation
//! (messages collected for inspection), GPU memory through `gpu-allocator`, batched staging
//! uploads, readback, acceleration structures and ray-tracing pipeline building blocks.
//!
//! This crate knows nothing about glTF or scenes: it deals in buffers, images, triangles and
//! instances.

#![warn(missing_docs)]

pub mod accel;
pub mod context;
pub mod device;
pub mod error;
pub mod graphics;
pub mod instance;
pub mod memory;
pub mod pipeline;
mod readback;
pub mod rt;
pub mod staging;
pub mod sync;
pub mod testing;
pub mod validation;
#[cfg(feature = "window")]
pub mod window;

pub use accel::{
    build_blases, cmd_dynamic_blas_builds, pack_24_8, AccelStruct, AsBuildFlags, AsLevel,
    AsScratch, BlasBuildOptions, BlasBuildStats, BlasDesc, BlasMode, DynamicBlas, DynamicBlasBuild,
    Tlas, TlasInstance, TlasMode, TriangleGeometry, AS_INPUT_USAGE,
};
pub use ash;
pub use ash::vk;
pub use context::{Context, ContextConfig};
pub use device::{
    select_device, ApiVersion, DeviceInfo, DeviceSelector, DeviceType, FeatureSupport, RtProperties,
};
pub use error::{VkError, VkResult};
pub use graphics::{framebuffer_sample_counts, GraphicsDesc, GraphicsPipeline, GraphicsRecorder};
pub use instance::{list_devices, validation_forced_by_env, VALIDATION_LAYER};
pub use memory::{
    format_aspect, format_texel_size, full_mip_count, AddressMode, Buffer, BufferDesc, Filter,
    Image, ImageDesc, MemLocation, MipmapMode, Sampler, SamplerDesc,
};
pub use pipeline::{
    spirv_words, write_descriptor_set, DescriptorBinding, DescriptorPool, DescriptorSetLayout,
    DescriptorWrite, Pipeline, PipelineLayout, ShaderModule,
};
pub use rt::{HitGroup, RtPipeline, RtPipelineDesc, SbtLayout, ShaderBindingTable};
pub use staging::{StagingUploader, UploadStats};
pub use sync::{
    cmd_buffer_barrier, cmd_image_transitions, cmd_memory_barrier, cmd_transition_image, Access,
    ImageTransition,
};
pub use validation::{MessageSink, Severity, ValidationMessage};
#[cfg(feature = "window")]
pub use window::{ui_allocator, Capture, FrameOutcome, Swapchain, SwapchainDesc};
#[cfg(feature = "window")]
pub use {gpu_allocator, raw_window_handle};

#[cfg(test)]
mod tests {
    fn assert_send_sync<T: Send + Sync>() {}

    #[test]
    fn handles_are_thread_safe() {
        assert_send_sync::<crate::Context>();
        assert_send_sync::<crate::Buffer>();
        assert_send_sync::<crate::Image>();
        assert_send_sync::<crate::AccelStruct>();
        assert_send_sync::<crate::Tlas>();
        assert_send_sync::<crate::StagingUploader>();
    }
}
