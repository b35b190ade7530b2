//! Progressive path tracing for an interactive viewport: each call adds a few samples to the
//! running mean in the accumulation image and reads nothing back; the window presents the
//! image itself and reads back only the id texel a click needs.

use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{vk, Context, Image};

use super::{GpuAov, PathTracer};
use crate::error::Result;
use crate::settings::PathTraceSettings;

impl PathTracer {
    /// Adds `count` samples per pixel to the accumulation, as samples `first ..
    /// first + count` of the sequence `settings` describes (`first == 0` starts over; later
    /// calls must continue where the previous one stopped, with the same settings apart from
    /// `spp`, which is ignored). One dispatch, waited for; nothing is read back: the running
    /// mean is in [`PathTracer::accumulation`] (RGBA32F, `GENERAL` layout).
    pub fn trace_progressive(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &PathTraceSettings,
        first: u32,
        count: u32,
    ) -> Result<()> {
        let settings = PathTraceSettings {
            spp: first.saturating_add(count).max(1),
            ..settings.clone()
        };
        settings.validate()?;
        gpu.check_mirrors(scene)?;
        self.bind_scene(ctx, gpu, &settings)?;
        self.trace_batch(ctx, first, count, settings.width, settings.height)
    }

    /// The accumulation image (linear radiance, running mean; `TRANSFER_SRC` usage) and its
    /// layout, once something was traced.
    pub fn accumulation(&self) -> Option<(&Image, vk::ImageLayout)> {
        self.targets
            .as_ref()
            .map(|t| (&t.accum, vk::ImageLayout::GENERAL))
    }

    /// The AOV buffer (`TRANSFER_SRC` usage), its width and height, and the size of one
    /// pixel's record in 16-byte units: each record starts with the render-node id (`NO_HIT`
    /// for a miss) of the pixel-centre sample.
    pub fn aov_buffer(&self) -> Option<(&lucent_vk::Buffer, u32, u32, u32)> {
        const _: () = assert!(std::mem::size_of::<GpuAov>().is_multiple_of(16));
        let stride = (std::mem::size_of::<GpuAov>() / 16) as u32;
        self.targets
            .as_ref()
            .map(|t| (&t.aov, t.width, t.height, stride))
    }

    /// The id AOV (render-node index, `NO_HIT` for a miss) of pixel (`x`, `y`) from the
    /// pixel-centre sample of the current accumulation; `None` outside the image or before
    /// anything was traced.
    pub fn read_id(&self, ctx: &Context, x: u32, y: u32) -> Result<Option<u32>> {
        let Some(t) = self.targets.as_ref() else {
            return Ok(None);
        };
        if x >= t.width || y >= t.height {
            return Ok(None);
        }
        let stride = std::mem::size_of::<GpuAov>() as u64;
        let offset = (y as u64 * t.width as u64 + x as u64) * stride;
        let bytes = ctx.read_buffer(&t.aov, offset, 4)?;
        Ok(Some(u32::from_le_bytes([
            bytes[0], bytes[1], bytes[2], bytes[3],
        ])))
    }
}
