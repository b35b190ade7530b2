//! Pipeline barriers through `synchronization2`.

use ash::vk;

use crate::context::Context;
use crate::memory::Image;

/// Stage + access half of a barrier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Access {
    /// Pipeline stages.
    pub stage: vk::PipelineStageFlags2,
    /// Memory accesses.
    pub access: vk::AccessFlags2,
}

impl Access {
    /// Nothing (for first use / UNDEFINED layouts).
    pub const NONE: Access = Access::new(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    /// Transfer writes.
    pub const TRANSFER_WRITE: Access = Access::new(
        vk::PipelineStageFlags2::ALL_TRANSFER,
        vk::AccessFlags2::TRANSFER_WRITE,
    );
    /// Transfer reads.
    pub const TRANSFER_READ: Access = Access::new(
        vk::PipelineStageFlags2::ALL_TRANSFER,
        vk::AccessFlags2::TRANSFER_READ,
    );
    /// Host reads (readback after a fence).
    pub const HOST_READ: Access =
        Access::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ);
    /// Any command, any read or write: the conservative choice.
    pub const ALL: Access = Access::new(
        vk::PipelineStageFlags2::ALL_COMMANDS,
        vk::AccessFlags2::from_raw(
            vk::AccessFlags2::MEMORY_READ.as_raw() | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
        ),
    );
    /// Acceleration-structure build writes.
    pub const AS_BUILD_WRITE: Access = Access::new(
        vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags2::ACCELERATION_STRUCTURE_WRITE_KHR,
    );
    /// Acceleration-structure build reads (inputs, source structures, scratch).
    pub const AS_BUILD_READ: Access = Access::new(
        vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags2::from_raw(
            vk::AccessFlags2::ACCELERATION_STRUCTURE_READ_KHR.as_raw()
                | vk::AccessFlags2::SHADER_READ.as_raw(),
        ),
    );
    /// Acceleration-structure builds reading and writing (structures, inputs and scratch).
    pub const AS_BUILD_RW: Access = Access::new(
        vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags2::from_raw(
            vk::AccessFlags2::ACCELERATION_STRUCTURE_READ_KHR.as_raw()
                | vk::AccessFlags2::ACCELERATION_STRUCTURE_WRITE_KHR.as_raw()
                | vk::AccessFlags2::SHADER_READ.as_raw(),
        ),
    );
    /// Compute shader storage writes.
    pub const COMPUTE_WRITE: Access = Access::new(
        vk::PipelineStageFlags2::COMPUTE_SHADER,
        vk::AccessFlags2::SHADER_STORAGE_WRITE,
    );
    /// Ray-tracing shader writes.
    pub const RT_WRITE: Access = Access::new(
        vk::PipelineStageFlags2::RAY_TRACING_SHADER_KHR,
        vk::AccessFlags2::SHADER_STORAGE_WRITE,
    );

    /// Build one.
    pub const fn new(stage: vk::PipelineStageFlags2, access: vk::AccessFlags2) -> Self {
        Self { stage, access }
    }
}

/// Record a global memory barrier.
pub fn cmd_memory_barrier(ctx: &Context, cmd: vk::CommandBuffer, src: Access, dst: Access) {
    let barriers = [vk::MemoryBarrier2::default()
        .src_stage_mask(src.stage)
        .src_access_mask(src.access)
        .dst_stage_mask(dst.stage)
        .dst_access_mask(dst.access)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barriers);
    // SAFETY: `cmd` is in the recording state (caller contract); synchronization2 is enabled.
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

/// Record a buffer memory barrier over `offset..offset+size` (`vk::WHOLE_SIZE` allowed).
pub fn cmd_buffer_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    buffer: vk::Buffer,
    offset: u64,
    size: u64,
    src: Access,
    dst: Access,
) {
    let barriers = [vk::BufferMemoryBarrier2::default()
        .src_stage_mask(src.stage)
        .src_access_mask(src.access)
        .dst_stage_mask(dst.stage)
        .dst_access_mask(dst.access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .buffer(buffer)
        .offset(offset)
        .size(size)];
    let dep = vk::DependencyInfo::default().buffer_memory_barriers(&barriers);
    // SAFETY: `cmd` is recording; the buffer is a live handle of this device.
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

/// One image layout transition.
#[derive(Debug, Clone, Copy)]
pub struct ImageTransition {
    /// The image.
    pub image: vk::Image,
    /// Subresources.
    pub range: vk::ImageSubresourceRange,
    /// Old layout (`UNDEFINED` discards contents).
    pub old_layout: vk::ImageLayout,
    /// New layout.
    pub new_layout: vk::ImageLayout,
    /// What must finish before.
    pub src: Access,
    /// What waits for it.
    pub dst: Access,
}

impl ImageTransition {
    /// A transition of all of `image`'s mips.
    pub fn whole(
        image: &Image,
        old_layout: vk::ImageLayout,
        new_layout: vk::ImageLayout,
        src: Access,
        dst: Access,
    ) -> Self {
        Self {
            image: image.raw(),
            range: image.full_range(),
            old_layout,
            new_layout,
            src,
            dst,
        }
    }
}

/// Record image layout transitions in one barrier command.
pub fn cmd_image_transitions(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    transitions: &[ImageTransition],
) {
    if transitions.is_empty() {
        return;
    }
    let barriers: Vec<vk::ImageMemoryBarrier2<'_>> = transitions
        .iter()
        .map(|t| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(t.src.stage)
                .src_access_mask(t.src.access)
                .dst_stage_mask(t.dst.stage)
                .dst_access_mask(t.dst.access)
                .old_layout(t.old_layout)
                .new_layout(t.new_layout)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(t.image)
                .subresource_range(t.range)
        })
        .collect();
    let dep = vk::DependencyInfo::default().image_memory_barriers(&barriers);
    // SAFETY: `cmd` is recording; the images are live handles of this device.
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

/// Transition every mip of `image` with conservative (ALL_COMMANDS) scopes.
pub fn cmd_transition_image(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: &Image,
    old_layout: vk::ImageLayout,
    new_layout: vk::ImageLayout,
) {
    let src = if old_layout == vk::ImageLayout::UNDEFINED {
        Access::NONE
    } else {
        Access::ALL
    };
    cmd_image_transitions(
        ctx,
        cmd,
        &[ImageTransition::whole(
            image,
            old_layout,
            new_layout,
            src,
            Access::ALL,
        )],
    );
}
