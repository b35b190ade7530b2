//! Graphics pipelines for dynamic rendering and a recorder of draw commands: what a
//! rasterizer needs beyond compute and ray tracing.
//!
//! Contract of [`GraphicsRecorder`]: it is only built inside a `Context::submit_and_wait`
//! closure (or over another command buffer in the recording state), and every handle passed
//! to it outlives the submission, which is waited for before anything is destroyed.

use crate::context::Context;
use crate::error::{VkError, VkResult};
use crate::memory::Image;
use crate::sync::{cmd_image_transitions, Access, ImageTransition};
use ash::vk;

/// What distinguishes one graphics pipeline from another. Vertex input is empty (shaders
/// pull vertices through device addresses); viewport, scissor, cull mode and front face are
/// dynamic.
#[derive(Debug, Clone)]
pub struct GraphicsDesc<'a> {
    /// Vertex shader (entry point `main`).
    pub vert: vk::ShaderModule,
    /// Fragment shader (entry point `main`).
    pub frag: vk::ShaderModule,
    /// Primitive topology.
    pub topology: vk::PrimitiveTopology,
    /// Formats of the colour attachments, in order (may be empty); with a render pass, one
    /// entry per colour attachment of its subpass.
    pub color_formats: &'a [vk::Format],
    /// Format of the depth attachment (ignored with a render pass).
    pub depth_format: vk::Format,
    /// A render pass and subpass to draw in, instead of dynamic rendering (a swapchain pass
    /// that other code records into too).
    pub render_pass: Option<(vk::RenderPass, u32)>,
    /// Rasterization samples.
    pub samples: vk::SampleCountFlags,
    /// Alpha blending on attachment 0 (colour: src alpha; coverage: one).
    pub blend: bool,
    /// Depth test (`LESS_OR_EQUAL`).
    pub depth_test: bool,
    /// Depth writes.
    pub depth_write: bool,
    /// Depth bias (constant factor, slope factor), for shadow maps.
    pub depth_bias: Option<(f32, f32)>,
}

/// States every pipeline leaves dynamic, so they survive pipeline switches within a pass:
/// viewport/scissor per pass, cull mode and front face per draw.
const DYNAMIC: [vk::DynamicState; 4] = [
    vk::DynamicState::VIEWPORT,
    vk::DynamicState::SCISSOR,
    vk::DynamicState::CULL_MODE,
    vk::DynamicState::FRONT_FACE,
];

fn blend_attachments(desc: &GraphicsDesc<'_>) -> Vec<vk::PipelineColorBlendAttachmentState> {
    (0..desc.color_formats.len())
        .map(|i| {
            let a = vk::PipelineColorBlendAttachmentState::default()
                .color_write_mask(vk::ColorComponentFlags::RGBA);
            if desc.blend && i == 0 {
                a.blend_enable(true)
                    .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
                    .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                    .color_blend_op(vk::BlendOp::ADD)
                    .src_alpha_blend_factor(vk::BlendFactor::ONE)
                    .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                    .alpha_blend_op(vk::BlendOp::ADD)
            } else {
                a
            }
        })
        .collect()
}

/// A graphics pipeline for dynamic rendering (no render pass).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GraphicsPipeline {
    raw: vk::Pipeline,
}

impl GraphicsPipeline {
    /// Create a pipeline with `layout` from `desc`.
    pub fn create(
        ctx: &Context,
        layout: vk::PipelineLayout,
        desc: &GraphicsDesc<'_>,
    ) -> VkResult<Self> {
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(desc.vert)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(desc.frag)
                .name(c"main"),
        ];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(desc.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let (bias_constant, bias_slope) = desc.depth_bias.unwrap_or((0.0, 0.0));
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .depth_bias_enable(desc.depth_bias.is_some())
            .depth_bias_constant_factor(bias_constant)
            .depth_bias_slope_factor(bias_slope)
            .line_width(1.0);
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(desc.samples);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_test)
            .depth_write_enable(desc.depth_write)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let attachments = blend_attachments(desc);
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&DYNAMIC);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout);
        let info = [match desc.render_pass {
            Some((pass, subpass)) => info.render_pass(pass).subpass(subpass),
            None => info.push_next(&mut rendering),
        }];
        // SAFETY: every struct referenced by `info` lives across the call; modules, layout and
        // render pass (if any) are live; without one, dynamicRendering is enabled by the context.
        let r = unsafe {
            ctx.device()
                .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
        };
        match r {
            Ok(p) => Ok(Self { raw: p[0] }),
            Err((_, result)) => Err(VkError::Vulkan {
                call: "vkCreateGraphicsPipelines",
                result,
            }),
        }
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::Pipeline {
        self.raw
    }

    /// Destroy a pipeline the GPU is done with.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller waited for every submission that used it.
        unsafe { ctx.device().destroy_pipeline(self.raw, None) };
    }
}

/// Records draw commands into a command buffer (see the module contract).
pub struct GraphicsRecorder<'a> {
    ctx: &'a Context,
    cmd: vk::CommandBuffer,
}

impl<'a> GraphicsRecorder<'a> {
    /// Wrap a command buffer in the recording state.
    pub fn new(ctx: &'a Context, cmd: vk::CommandBuffer) -> Self {
        Self { ctx, cmd }
    }

    /// The command buffer.
    pub fn cmd(&self) -> vk::CommandBuffer {
        self.cmd
    }

    /// `vkCmdBeginRendering`; the attachments must be in the layouts `info` names.
    pub fn begin_rendering(&self, info: &vk::RenderingInfo<'_>) {
        // SAFETY: recording (module contract); attachments are live and the caller
        // transitioned them to the layouts the info names.
        unsafe { self.ctx.device().cmd_begin_rendering(self.cmd, info) };
    }

    /// Close the rendering begun by [`GraphicsRecorder::begin_rendering`].
    pub fn end_rendering(&self) {
        // SAFETY: closes the rendering begun by `begin_rendering`.
        unsafe { self.ctx.device().cmd_end_rendering(self.cmd) };
    }

    /// Full-target viewport (y down, depth 0..1) and scissor.
    pub fn set_viewport(&self, width: u32, height: u32) {
        self.set_viewport_rect(vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D { width, height },
        });
    }

    /// Bind a graphics pipeline.
    pub fn bind_pipeline(&self, pipeline: GraphicsPipeline) {
        // SAFETY: recording; the pipeline is live.
        unsafe {
            self.ctx.device().cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.raw,
            )
        };
    }

    /// Viewport and scissor over `rect` (y down, depth 0..1), part of the target.
    pub fn set_viewport_rect(&self, rect: vk::Rect2D) {
        let viewport = [vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        // SAFETY: recording; every GraphicsPipeline declares viewport and scissor dynamic.
        unsafe {
            self.ctx.device().cmd_set_viewport(self.cmd, 0, &viewport);
            self.ctx.device().cmd_set_scissor(self.cmd, 0, &[rect]);
        }
    }

    /// Bind `set` as set 0 of `layout`.
    pub fn bind_set(&self, layout: vk::PipelineLayout, set: vk::DescriptorSet) {
        // SAFETY: recording; the set was allocated with the layout's set layout and all its
        // statically used descriptors are written.
        unsafe {
            self.ctx.device().cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                0,
                &[set],
                &[],
            )
        };
    }

    /// Push `data` at offset 0 of `layout`'s push-constant range for `stages`.
    pub fn push_constants<T: bytemuck::Pod>(
        &self,
        layout: vk::PipelineLayout,
        stages: vk::ShaderStageFlags,
        data: &T,
    ) {
        // SAFETY: recording; the caller's layout has a range of at least size_of::<T>() bytes
        // at offset 0 for `stages`.
        unsafe {
            self.ctx.device().cmd_push_constants(
                self.cmd,
                layout,
                stages,
                0,
                bytemuck::bytes_of(data),
            )
        };
    }

    /// Cull mode and front face (extended dynamic state, core in Vulkan 1.3).
    pub fn set_raster_state(&self, cull: vk::CullModeFlags, front: vk::FrontFace) {
        // SAFETY: recording; every GraphicsPipeline declares both states dynamic.
        unsafe {
            self.ctx.device().cmd_set_cull_mode(self.cmd, cull);
            self.ctx.device().cmd_set_front_face(self.cmd, front);
        }
    }

    /// Bind a u32 index stream; `offset` must be 4-aligned.
    pub fn bind_index_buffer(&self, buffer: vk::Buffer, offset: u64) {
        // SAFETY: recording; the buffer has INDEX_BUFFER usage and the caller keeps `offset`
        // 4-aligned.
        unsafe {
            self.ctx
                .device()
                .cmd_bind_index_buffer(self.cmd, buffer, offset, vk::IndexType::UINT32)
        };
    }

    /// One indexed instance whose `gl_InstanceIndex` is `first_instance`.
    pub fn draw_indexed(&self, index_count: u32, first_instance: u32) {
        // SAFETY: recording inside a rendering scope with a graphics pipeline, its set and an
        // index buffer holding at least `index_count` indices bound.
        unsafe {
            self.ctx
                .device()
                .cmd_draw_indexed(self.cmd, index_count, 1, 0, 0, first_instance)
        };
    }

    /// `count` indexed draws whose commands (`VkDrawIndexedIndirectCommand`, 20 bytes each,
    /// tightly packed) start at `offset` in `buffer`. Needs `multiDrawIndirect` for
    /// `count` > 1 and `drawIndirectFirstInstance` for commands with a first instance.
    pub fn draw_indexed_indirect(&self, buffer: vk::Buffer, offset: u64, count: u32) {
        const STRIDE: u32 = std::mem::size_of::<vk::DrawIndexedIndirectCommand>() as u32;
        // SAFETY: recording inside a rendering scope with a graphics pipeline, its set and an
        // index buffer bound; the caller's buffer has INDIRECT_BUFFER usage and holds `count`
        // commands from `offset`, whose index ranges lie inside the bound index buffer.
        unsafe {
            self.ctx
                .device()
                .cmd_draw_indexed_indirect(self.cmd, buffer, offset, count, STRIDE)
        };
    }

    /// `vertex_count` vertices of one instance, no index buffer.
    pub fn draw(&self, vertex_count: u32) {
        // SAFETY: recording inside a rendering scope with a graphics pipeline and set bound.
        unsafe { self.ctx.device().cmd_draw(self.cmd, vertex_count, 1, 0, 0) };
    }
}

/// One mip level of `image` as a blit subresource.
fn mip_layers(image: &Image, mip: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: image.aspect(),
        mip_level: mip,
        base_array_layer: 0,
        layer_count: 1,
    }
}

fn mip_range(image: &Image, mip: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        base_mip_level: mip,
        level_count: 1,
        ..image.full_range()
    }
}

/// The far corner of a mip level, as a blit offset.
fn mip_corner(image: &Image, mip: u32) -> vk::Offset3D {
    let (w, h) = image.mip_extent(mip);
    vk::Offset3D {
        x: w as i32,
        y: h as i32,
        z: 1,
    }
}

impl GraphicsRecorder<'_> {
    /// Filter mip 0 of `src` (in `TRANSFER_SRC_OPTIMAL`, colour) into mip 0 of `dst`, then
    /// each further mip of `dst` from the one above (linear blits: a box-filtered chain), and
    /// leave all of `dst` in `SHADER_READ_ONLY_OPTIMAL` for fragment shaders. `dst` needs
    /// `TRANSFER_SRC | TRANSFER_DST | SAMPLED` usage and a format with linear blits;
    /// its old contents are discarded. Waits for `src_writes` first.
    pub fn blit_mip_chain(&self, src: &Image, src_writes: Access, dst: &Image) {
        let ctx = self.ctx;
        let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        cmd_image_transitions(
            ctx,
            self.cmd,
            &[ImageTransition::whole(
                dst,
                vk::ImageLayout::UNDEFINED,
                dst_layout,
                src_writes,
                Access::TRANSFER_WRITE,
            )],
        );
        for mip in 0..dst.mip_levels() {
            let (from, from_mip) = if mip == 0 { (src, 0) } else { (dst, mip - 1) };
            if mip > 0 {
                // The level above was just written: make it the source.
                cmd_image_transitions(
                    ctx,
                    self.cmd,
                    &[ImageTransition {
                        image: dst.raw(),
                        range: mip_range(dst, mip - 1),
                        old_layout: dst_layout,
                        new_layout: src_layout,
                        src: Access::TRANSFER_WRITE,
                        dst: Access::TRANSFER_READ,
                    }],
                );
            }
            let region = vk::ImageBlit::default()
                .src_subresource(mip_layers(from, from_mip))
                .src_offsets([vk::Offset3D::default(), mip_corner(from, from_mip)])
                .dst_subresource(mip_layers(dst, mip))
                .dst_offsets([vk::Offset3D::default(), mip_corner(dst, mip)]);
            // SAFETY: recording; `from` is in TRANSFER_SRC_OPTIMAL (the caller's src, or a level
            // transitioned above), `dst`'s level in TRANSFER_DST_OPTIMAL; both regions lie
            // inside their levels; the caller's formats support linear blits.
            unsafe {
                ctx.device().cmd_blit_image(
                    self.cmd,
                    from.raw(),
                    src_layout,
                    dst.raw(),
                    dst_layout,
                    &[region],
                    vk::Filter::LINEAR,
                )
            };
        }
        let last = dst.mip_levels() - 1;
        let sampled = Access::new(
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
        );
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let mut to_read = vec![ImageTransition {
            image: dst.raw(),
            range: mip_range(dst, last),
            old_layout: dst_layout,
            new_layout: read,
            src: Access::TRANSFER_WRITE,
            dst: sampled,
        }];
        if last > 0 {
            to_read.push(ImageTransition {
                image: dst.raw(),
                range: vk::ImageSubresourceRange {
                    base_mip_level: 0,
                    level_count: last,
                    ..dst.full_range()
                },
                old_layout: src_layout,
                new_layout: read,
                src: Access::TRANSFER_READ,
                dst: sampled,
            });
        }
        cmd_image_transitions(ctx, self.cmd, &to_read);
    }
}

/// Sample counts usable for both colour and depth attachments.
pub fn framebuffer_sample_counts(ctx: &Context) -> vk::SampleCountFlags {
    // SAFETY: a query on the context's live physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_properties(ctx.physical_device())
    };
    props.limits.framebuffer_color_sample_counts & props.limits.framebuffer_depth_sample_counts
}
