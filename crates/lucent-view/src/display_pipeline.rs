//! The display pass's graphics pipeline: one full-viewport triangle in subpass 0 of the
//! swapchain's render pass, viewport and scissor dynamic.

use lucent_vk::{vk, Context, ShaderModule, VkError};

use crate::error::ViewError;

const DISPLAY_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.vert.spv"));
const DISPLAY_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.frag.spv"));

pub(crate) fn create_pipeline(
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
