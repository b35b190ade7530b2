//! The rasterizer's raw Vulkan calls, gathered here: lucent-vk has no graphics pipelines,
//! dynamic rendering, draw commands or multisampled images, so these few wrappers call `ash`
//! directly. Everything else goes through lucent-vk's safe types.
//!
//! Contract of [`Recorder`]: it is only built inside a `Context::submit_and_wait` closure,
//! whose command buffer is in the recording state, and every handle passed to it is owned by
//! the renderer (or the `GpuScene`) and outlives the submission, which is waited for before
//! anything is destroyed.

use lucent_vk::{vk, Context};

use crate::error::{vk_err, RasterError, Result};

/// A 2D attachment image with its own dedicated memory, for what `lucent_vk::Image` cannot
/// make: multisampled colour and depth targets. They are never read back.
#[derive(Debug)]
pub(crate) struct RawImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    memory: vk::DeviceMemory,
}

fn memory_type(ctx: &Context, bits: u32, wanted: vk::MemoryPropertyFlags) -> Option<u32> {
    // SAFETY: a query on the context's live physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_memory_properties(ctx.physical_device())
    };
    (0..props.memory_type_count).find(|&i| {
        bits & (1 << i) != 0
            && props.memory_types[i as usize]
                .property_flags
                .contains(wanted)
    })
}

impl RawImage {
    /// An optimal-tiling attachment of `samples` samples, initial layout `UNDEFINED`.
    pub fn create(
        ctx: &Context,
        name: &str,
        (width, height): (u32, u32),
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        samples: vk::SampleCountFlags,
    ) -> Result<Self> {
        let d = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; the image is destroyed on every error path below.
        let image = unsafe { d.create_image(&info, None) }.map_err(vk_err("vkCreateImage"))?;
        // SAFETY: `image` is a live image of this device.
        let req = unsafe { d.get_image_memory_requirements(image) };
        let Some(type_index) = memory_type(
            ctx,
            req.memory_type_bits,
            vk::MemoryPropertyFlags::DEVICE_LOCAL,
        )
        .or_else(|| memory_type(ctx, req.memory_type_bits, vk::MemoryPropertyFlags::empty())) else {
            // SAFETY: never bound nor used.
            unsafe { d.destroy_image(image, None) };
            return Err(RasterError::Settings(format!(
                "no memory type for the {name} attachment"
            )));
        };
        let alloc = vk::MemoryAllocateInfo::default()
            .allocation_size(req.size)
            .memory_type_index(type_index);
        // SAFETY: size and type come from the image's requirements.
        let memory = match unsafe { d.allocate_memory(&alloc, None) } {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: never bound nor used.
                unsafe { d.destroy_image(image, None) };
                return Err(vk_err("vkAllocateMemory")(e));
            }
        };
        let aspect = lucent_vk::format_aspect(format);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(vk::ImageSubresourceRange {
                aspect_mask: aspect,
                base_mip_level: 0,
                level_count: 1,
                base_array_layer: 0,
                layer_count: 1,
            });
        // SAFETY: the memory was allocated for this image's requirements; the view matches
        // the image's format and its only subresource.
        let view = unsafe {
            d.bind_image_memory(image, memory, 0)
                .and_then(|()| d.create_image_view(&view_info, None))
        };
        match view {
            Ok(view) => {
                ctx.set_object_name(image, name);
                Ok(Self {
                    image,
                    view,
                    memory,
                })
            }
            Err(e) => {
                // SAFETY: no view exists and the image was never used.
                unsafe {
                    d.destroy_image(image, None);
                    d.free_memory(memory, None);
                }
                Err(vk_err("vkBindImageMemory/vkCreateImageView")(e))
            }
        }
    }

    /// Destroy view, image and memory. The GPU must be done with them.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller waited for every submission that used the image.
        unsafe {
            ctx.device().destroy_image_view(self.view, None);
            ctx.device().destroy_image(self.image, None);
            ctx.device().free_memory(self.memory, None);
        }
    }
}

/// What distinguishes the rasterizer's graphics pipelines.
#[derive(Debug, Clone)]
pub(crate) struct GraphicsDesc<'a> {
    pub vert: vk::ShaderModule,
    pub frag: vk::ShaderModule,
    pub topology: vk::PrimitiveTopology,
    pub color_formats: &'a [vk::Format],
    pub depth_format: vk::Format,
    pub samples: vk::SampleCountFlags,
    /// Alpha blending on attachment 0 (colour: src alpha; coverage: one).
    pub blend: bool,
    pub depth_test: bool,
    pub depth_write: bool,
}

/// States every pipeline leaves dynamic, so they survive pipeline switches within a pass:
/// viewport/scissor per pass, cull mode and front face per draw (double-sided materials and
/// mirrored render nodes).
const DYNAMIC: [vk::DynamicState; 4] = [
    vk::DynamicState::VIEWPORT,
    vk::DynamicState::SCISSOR,
    vk::DynamicState::CULL_MODE,
    vk::DynamicState::FRONT_FACE,
];

/// Create a graphics pipeline for dynamic rendering.
pub(crate) fn create_graphics_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    desc: &GraphicsDesc<'_>,
) -> Result<vk::Pipeline> {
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
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(desc.samples);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(desc.depth_test)
        .depth_write_enable(desc.depth_write)
        .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
    let attachments: Vec<vk::PipelineColorBlendAttachmentState> = desc
        .color_formats
        .iter()
        .enumerate()
        .map(|(i, _)| {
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
        .collect();
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&DYNAMIC);
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(desc.color_formats)
        .depth_attachment_format(desc.depth_format);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering)];
    // SAFETY: every struct referenced by `info` lives across the call; modules and layout are
    // live; dynamicRendering is enabled by the context (no render pass needed).
    let r = unsafe {
        ctx.device()
            .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
    };
    match r {
        Ok(p) => Ok(p[0]),
        Err((_, e)) => Err(vk_err("vkCreateGraphicsPipelines")(e)),
    }
}

/// Destroy a pipeline the GPU is done with.
pub(crate) fn destroy_pipeline(ctx: &Context, pipeline: vk::Pipeline) {
    // SAFETY: the caller waited for every submission that used it.
    unsafe { ctx.device().destroy_pipeline(pipeline, None) };
}

/// Records the rasterizer's commands into a command buffer (see the module contract).
pub(crate) struct Recorder<'a> {
    ctx: &'a Context,
    cmd: vk::CommandBuffer,
}

impl<'a> Recorder<'a> {
    /// Wrap the command buffer handed to a `submit_and_wait` closure.
    pub fn new(ctx: &'a Context, cmd: vk::CommandBuffer) -> Self {
        Self { ctx, cmd }
    }

    pub fn begin_rendering(&self, info: &vk::RenderingInfo<'_>) {
        // SAFETY: recording (module contract); attachments are live and in the layouts the
        // info names (the caller transitioned them).
        unsafe { self.ctx.device().cmd_begin_rendering(self.cmd, info) };
    }

    pub fn end_rendering(&self) {
        // SAFETY: closes the rendering begun by `begin_rendering`.
        unsafe { self.ctx.device().cmd_end_rendering(self.cmd) };
    }

    /// Full-target viewport (y down, depth 0..1) and scissor.
    pub fn set_viewport(&self, width: u32, height: u32) {
        let viewport = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: width as f32,
            height: height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let scissor = [vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D { width, height },
        }];
        // SAFETY: recording; every pipeline declares viewport and scissor dynamic.
        unsafe {
            self.ctx.device().cmd_set_viewport(self.cmd, 0, &viewport);
            self.ctx.device().cmd_set_scissor(self.cmd, 0, &scissor);
        }
    }

    pub fn bind_pipeline(&self, pipeline: vk::Pipeline) {
        // SAFETY: recording; the pipeline is live.
        unsafe {
            self.ctx
                .device()
                .cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, pipeline)
        };
    }

    pub fn bind_set(&self, layout: vk::PipelineLayout, set: vk::DescriptorSet) {
        // SAFETY: recording; the set was allocated with the layout's only set layout and all
        // its statically used descriptors are written.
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

    /// Cull mode and front face (extended dynamic state, core in Vulkan 1.3).
    pub fn set_raster_state(&self, cull: vk::CullModeFlags, front: vk::FrontFace) {
        // SAFETY: recording; every pipeline declares both states dynamic.
        unsafe {
            self.ctx.device().cmd_set_cull_mode(self.cmd, cull);
            self.ctx.device().cmd_set_front_face(self.cmd, front);
        }
    }

    pub fn bind_index_buffer(&self, buffer: vk::Buffer, offset: u64) {
        // SAFETY: recording; the buffer has INDEX_BUFFER usage and `offset` is 4-aligned
        // (geometry streams are 16-byte aligned).
        unsafe {
            self.ctx
                .device()
                .cmd_bind_index_buffer(self.cmd, buffer, offset, vk::IndexType::UINT32)
        };
    }

    /// One instance, `first_instance` = render node index (`gl_InstanceIndex` in the shader).
    pub fn draw_indexed(&self, index_count: u32, first_instance: u32) {
        // SAFETY: recording inside a rendering scope with a graphics pipeline, the set and an
        // index buffer holding at least `index_count` indices bound.
        unsafe {
            self.ctx
                .device()
                .cmd_draw_indexed(self.cmd, index_count, 1, 0, 0, first_instance)
        };
    }

    pub fn draw(&self, vertex_count: u32) {
        // SAFETY: recording inside a rendering scope with a graphics pipeline and set bound.
        unsafe { self.ctx.device().cmd_draw(self.cmd, vertex_count, 1, 0, 0) };
    }
}

/// Sample counts usable for both colour and depth attachments.
pub(crate) fn framebuffer_sample_counts(ctx: &Context) -> vk::SampleCountFlags {
    // SAFETY: a query on the context's live physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_properties(ctx.physical_device())
    };
    props.limits.framebuffer_color_sample_counts & props.limits.framebuffer_depth_sample_counts
}
