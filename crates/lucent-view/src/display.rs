//! The viewport on screen without a trip through the CPU: the renderer's linear colour target
//! is blitted (on the GPU) into an image this module owns, and a full-viewport triangle in the
//! swapchain's render pass tone-maps it under the UI (`shaders/display.frag`).

use lucent_render::output::ToneMapper;
use lucent_vk::{
    cmd_image_transitions, vk, write_descriptor_set, Access, Context, DescriptorBinding,
    DescriptorPool, DescriptorSetLayout, DescriptorWrite, Image, ImageDesc, ImageTransition,
    PipelineLayout, Sampler, SamplerDesc, ShaderModule, VkError,
};

use crate::error::ViewError;

const DISPLAY_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.vert.spv"));
const DISPLAY_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.frag.spv"));

/// What the display image holds: half floats keep the radiance's range for tone mapping.
const DISPLAY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// `Push` of display.frag.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    mapper: u32,
    exposure: f32,
}

/// Any earlier command (the last frame's sampling of the image), nothing to make visible.
const AFTER_ALL: Access = Access::new(
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::NONE,
);
const FRAGMENT_READ: Access = Access::new(
    vk::PipelineStageFlags2::FRAGMENT_SHADER,
    vk::AccessFlags2::SHADER_SAMPLED_READ,
);

/// The display pass: its pipeline, the image it samples and the descriptor pointing at it.
pub(crate) struct Display {
    set_layout: DescriptorSetLayout,
    pool: DescriptorPool,
    set: vk::DescriptorSet,
    layout: PipelineLayout,
    pipeline: vk::Pipeline,
    sampler: Sampler,
    image: Option<Image>,
}

impl Display {
    /// Builds the pipeline for subpass 0 of `render_pass` (the swapchain's).
    pub fn new(ctx: &Context, render_pass: vk::RenderPass) -> Result<Display, ViewError> {
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[DescriptorBinding::new(
                0,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                vk::ShaderStageFlags::FRAGMENT,
            )],
        )?;
        let pool = DescriptorPool::for_layouts(ctx, &[&set_layout], 1)?;
        let set = pool.allocate(ctx, &set_layout)?;
        let layout = PipelineLayout::create(
            ctx,
            &[&set_layout],
            std::mem::size_of::<Push>() as u32,
            vk::ShaderStageFlags::FRAGMENT,
        )?;
        let sampler = Sampler::create(
            ctx,
            &SamplerDesc {
                address_u: lucent_vk::AddressMode::ClampToEdge,
                address_v: lucent_vk::AddressMode::ClampToEdge,
                address_w: lucent_vk::AddressMode::ClampToEdge,
                max_lod: Some(0.0),
                ..Default::default()
            },
        )?;
        let pipeline = create_pipeline(ctx, render_pass, layout.raw())?;
        Ok(Display {
            set_layout,
            pool,
            set,
            layout,
            pipeline,
            sampler,
            image: None,
        })
    }

    /// Whether a frame has been shown (the pass has something to draw).
    pub fn has_image(&self) -> bool {
        self.image.is_some()
    }

    /// Copies `src` (in `layout`, `TRANSFER_SRC` usage; RGBA16F or RGBA32F linear radiance)
    /// into the display image, scaling it to `src`'s size. The caller has waited for the last
    /// frame (its draw sampled the old image).
    pub fn show(
        &mut self,
        ctx: &Context,
        src: &Image,
        layout: vk::ImageLayout,
    ) -> Result<(), ViewError> {
        let (w, h) = (src.width(), src.height());
        if self
            .image
            .as_ref()
            .is_none_or(|i| (i.width(), i.height()) != (w, h))
        {
            let fresh = Image::create(
                ctx,
                &ImageDesc::new(
                    "viewport display",
                    w,
                    h,
                    DISPLAY_FORMAT,
                    vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                ),
            )?;
            write_descriptor_set(
                ctx,
                self.set,
                &[DescriptorWrite::SampledImage {
                    binding: 0,
                    element: 0,
                    view: fresh.view(),
                    sampler: self.sampler.raw(),
                    layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }],
            );
            if let Some(old) = self.image.replace(fresh) {
                old.destroy(ctx);
            }
        }
        let dst = self.image.as_ref().expect("created above");
        ctx.submit_and_wait(|cmd| record_blit(ctx, cmd, src, layout, dst))?;
        Ok(())
    }

    /// Draws the display image into `rect` (physical pixels) of the current render pass.
    pub fn cmd_draw(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        rect: vk::Rect2D,
        mapper: ToneMapper,
        exposure: f32,
    ) {
        if self.image.is_none() || rect.extent.width == 0 || rect.extent.height == 0 {
            return;
        }
        let push = Push {
            mapper: match mapper {
                ToneMapper::PbrNeutral => 0,
                ToneMapper::Agx => 1,
                ToneMapper::AcesFit => 2,
            },
            exposure,
        };
        let viewport = vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = ctx.device();
        // SAFETY: `cmd` is recording inside the swapchain render pass this pipeline was made
        // for; the set points at the live display image in SHADER_READ_ONLY_OPTIMAL (`show`
        // left it there); the push block matches the layout's range.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[rect]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw(),
                0,
                &[self.set],
                &[],
            );
            d.cmd_push_constants(
                cmd,
                self.layout.raw(),
                vk::ShaderStageFlags::FRAGMENT,
                0,
                bytemuck::bytes_of(&push),
            );
            d.cmd_draw(cmd, 3, 1, 0, 0);
        }
    }

    /// Destroys everything (the GPU must be idle).
    pub fn destroy(self, ctx: &Context) {
        if let Some(i) = self.image {
            i.destroy(ctx);
        }
        // SAFETY: the device is idle (caller); the pipeline was created here.
        unsafe { ctx.device().destroy_pipeline(self.pipeline, None) };
        self.layout.destroy(ctx);
        self.pool.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.sampler.destroy(ctx);
    }
}

/// Blit `src` into `dst` (same size: a format conversion), `dst` left ready for sampling and
/// `src` back in its layout.
fn record_blit(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: &Image,
    layout: vk::ImageLayout,
    dst: &Image,
) {
    let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
    let mut before = vec![ImageTransition::whole(
        dst,
        vk::ImageLayout::UNDEFINED,
        dst_layout,
        AFTER_ALL,
        Access::TRANSFER_WRITE,
    )];
    before.push(ImageTransition::whole(
        src,
        layout,
        src_layout,
        Access::ALL,
        Access::TRANSFER_READ,
    ));
    cmd_image_transitions(ctx, cmd, &before);
    let full = |i: &Image| {
        [
            vk::Offset3D::default(),
            vk::Offset3D {
                x: i.width() as i32,
                y: i.height() as i32,
                z: 1,
            },
        ]
    };
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let region = vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets(full(src))
        .dst_subresource(layers)
        .dst_offsets(full(dst));
    // SAFETY: `cmd` is recording; both images are live, colour, single-mip, in the layouts
    // the transitions above put them in; float formats blit on every Vulkan device.
    unsafe {
        ctx.device().cmd_blit_image(
            cmd,
            src.raw(),
            src_layout,
            dst.raw(),
            dst_layout,
            &[region],
            vk::Filter::NEAREST,
        )
    };
    let mut after = vec![ImageTransition::whole(
        dst,
        dst_layout,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        Access::TRANSFER_WRITE,
        FRAGMENT_READ,
    )];
    if layout != src_layout {
        after.push(ImageTransition::whole(
            src,
            src_layout,
            layout,
            Access::TRANSFER_READ,
            Access::ALL,
        ));
    }
    cmd_image_transitions(ctx, cmd, &after);
}

fn create_pipeline(
    ctx: &Context,
    render_pass: vk::RenderPass,
    layout: vk::PipelineLayout,
) -> Result<vk::Pipeline, ViewError> {
    let vert = ShaderModule::create(ctx, &lucent_vk::spirv_words(DISPLAY_VERT)?)?;
    let frag = match ShaderModule::create(ctx, &lucent_vk::spirv_words(DISPLAY_FRAG)?) {
        Ok(f) => f,
        Err(e) => {
            vert.destroy(ctx);
            return Err(e.into());
        }
    };
    let entry = c"main";
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert.raw())
            .name(entry),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag.raw())
            .name(entry),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .render_pass(render_pass)
        .subpass(0);
    // SAFETY: every structure `info` points at lives across the call; the modules are valid
    // SPIR-V built with this crate; the render pass and layout are live.
    let made = unsafe {
        ctx.device()
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    };
    vert.destroy(ctx);
    frag.destroy(ctx);
    match made {
        Ok(p) => Ok(p[0]),
        Err((_, result)) => Err(ViewError::Vulkan(VkError::Vulkan {
            call: "vkCreateGraphicsPipelines",
            result,
        })),
    }
}
