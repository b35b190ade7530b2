//! The display pass's graphics pipeline: one full-viewport triangle in subpass 0 of the
//! swapchain's render pass (which egui records into too), through lucent-vk.

use lucent_vk::{vk, Context, GraphicsDesc, GraphicsPipeline, ShaderModule};

use crate::error::ViewError;

const DISPLAY_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.vert.spv"));
const DISPLAY_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/display.frag.spv"));

pub(crate) fn create_pipeline(
    ctx: &Context,
    render_pass: vk::RenderPass,
    color_format: vk::Format,
    layout: vk::PipelineLayout,
) -> Result<GraphicsPipeline, ViewError> {
    let vert = ShaderModule::create(ctx, &lucent_vk::spirv_words(DISPLAY_VERT)?)?;
    let frag = match ShaderModule::create(ctx, &lucent_vk::spirv_words(DISPLAY_FRAG)?) {
        Ok(f) => f,
        Err(e) => {
            vert.destroy(ctx);
            return Err(e.into());
        }
    };
    let made = GraphicsPipeline::create(
        ctx,
        layout,
        &GraphicsDesc {
            vert: vert.raw(),
            frag: frag.raw(),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            color_formats: &[color_format],
            depth_format: vk::Format::UNDEFINED,
            samples: vk::SampleCountFlags::TYPE_1,
            blend: false,
            depth_test: false,
            depth_write: false,
            depth_bias: None,
            render_pass: Some((render_pass, 0)),
        },
    );
    vert.destroy(ctx);
    frag.destroy(ctx);
    Ok(made?)
}
