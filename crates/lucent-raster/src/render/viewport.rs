//! Rendering for an interactive viewport: the frame stays on the GPU (no readback), the window
//! presents the colour target itself and reads back only the id texel a click needs.

use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{vk, Buffer, BufferDesc, Context, Image, MemLocation};

use super::{RasterRenderer, RasterSettings};
use crate::error::{RasterError, Result};

/// Layout of the colour target and the id AOV after [`RasterRenderer::render_on_gpu`].
const TARGET_LAYOUT: vk::ImageLayout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;

impl RasterRenderer {
    /// Renders one frame like [`RasterRenderer::render`] but reads nothing back: the linear
    /// radiance stays in [`RasterRenderer::color_target`] (RGBA16F) and the AOVs in their
    /// attachments, all in `TRANSFER_SRC_OPTIMAL`. The submission is waited for.
    pub fn render_on_gpu(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &RasterSettings,
    ) -> Result<()> {
        let recorded = self.prepare(ctx, gpu, scene, settings)?;
        ctx.submit_and_wait(|cmd| self.record(ctx, cmd, &recorded))?;
        Ok(())
    }

    /// The single-sample colour target of the last frame (`TRANSFER_SRC` usage) and its
    /// layout, if a frame was rendered.
    pub fn color_target(&self) -> Option<(&Image, vk::ImageLayout)> {
        self.targets.as_ref().map(|t| (&t.color, TARGET_LAYOUT))
    }

    /// The id AOV image of the last frame (R32_UINT render-node indices, `NO_HIT` for the
    /// background; `TRANSFER_SRC` usage) and its layout, if a frame was rendered.
    pub fn id_target(&self) -> Option<(&Image, vk::ImageLayout)> {
        self.targets.as_ref().map(|t| (&t.aovs[0], TARGET_LAYOUT))
    }

    /// The id AOV (render-node index, `NO_HIT` for the background) of pixel (`x`, `y`) of
    /// the last frame: a one-texel copy, waited for. `None` outside the image or before any
    /// frame.
    pub fn read_id(&self, ctx: &Context, x: u32, y: u32) -> Result<Option<u32>> {
        let Some(t) = self.targets.as_ref() else {
            return Ok(None);
        };
        if x >= t.width || y >= t.height {
            return Ok(None);
        }
        let id = &t.aovs[0];
        let host = Buffer::create(
            ctx,
            &BufferDesc::new(
                "raster id texel",
                4,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemLocation::GpuToCpu,
            ),
        )?;
        let copied = ctx.submit_and_wait(|cmd| copy_texel(ctx, cmd, id, &host, x, y));
        let read = copied
            .map_err(RasterError::from)
            .and_then(|()| Ok(host.read_pod::<u32>(0, 1)?));
        host.destroy(ctx);
        Ok(read?.first().copied())
    }
}

/// Records the copy of texel (`x`, `y`) of `image` (in [`TARGET_LAYOUT`]) into `host`, and
/// makes it visible to the host.
fn copy_texel(ctx: &Context, cmd: vk::CommandBuffer, image: &Image, host: &Buffer, x: u32, y: u32) {
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_offset(vk::Offset3D {
            x: x as i32,
            y: y as i32,
            z: 0,
        })
        .image_extent(vk::Extent3D {
            width: 1,
            height: 1,
            depth: 1,
        });
    lucent_vk::cmd_memory_barrier(
        ctx,
        cmd,
        lucent_vk::Access::ALL,
        lucent_vk::Access::TRANSFER_READ,
    );
    // SAFETY: `cmd` is recording (inside submit_and_wait); the image is in TRANSFER_SRC_OPTIMAL
    // after the last frame and the texel is inside it; the buffer holds 4 bytes.
    unsafe {
        ctx.device().cmd_copy_image_to_buffer(
            cmd,
            image.raw(),
            TARGET_LAYOUT,
            host.raw(),
            &[region],
        )
    };
    lucent_vk::cmd_buffer_barrier(
        ctx,
        cmd,
        host.raw(),
        0,
        vk::WHOLE_SIZE,
        lucent_vk::Access::TRANSFER_WRITE,
        lucent_vk::Access::HOST_READ,
    );
}
