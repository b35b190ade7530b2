//! The viewport on screen without a trip through the CPU: the renderer's linear colour target
//! is blitted (on the GPU) into an image this module owns, its id AOV copied beside it, and a
//! full-viewport triangle in the swapchain's render pass tone-maps the colour under the UI and
//! outlines the selection from the ids (`shaders/display.frag`).

use lucent_render::output::ToneMapper;
use lucent_vk::{
    vk, write_descriptor_set, Access, Buffer, Context, DescriptorBinding, DescriptorPool,
    DescriptorSetLayout, DescriptorWrite, GraphicsPipeline, GraphicsRecorder, Image, ImageDesc,
    PipelineLayout, Sampler, SamplerDesc, StagingUploader,
};

use crate::display_copy::{record_blit, record_id_buffer_copy, record_id_image_copy};
use crate::display_pipeline::create_pipeline;
use crate::error::ViewError;

/// What the display image holds: half floats keep the radiance's range for tone mapping.
const DISPLAY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// `Push` of display.frag.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    mapper: u32,
    exposure: f32,
    /// Render nodes `selected[0] .. selected[1]` are outlined, `hovered` brightened.
    selected: [u32; 2],
    hovered: [u32; 2],
    /// Texels of the id image per pixel (the id is the first component of the first).
    id_stride: u32,
    _pad: u32,
}

/// Any earlier command (the last frame's sampling of the image), nothing to make visible.
pub(crate) const AFTER_ALL: Access = Access::new(
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::NONE,
);
pub(crate) const FRAGMENT_READ: Access = Access::new(
    vk::PipelineStageFlags2::FRAGMENT_SHADER,
    vk::AccessFlags2::SHADER_SAMPLED_READ,
);

/// Where the frame's render-node ids are.
pub(crate) enum Ids<'a> {
    /// An R32_UINT image in `layout` (the rasterizer's id AOV).
    Image(&'a Image, vk::ImageLayout),
    /// A buffer of `width`×`height` records of `stride` 16-byte texels, the id first (the
    /// path tracer's AOV buffer).
    Buffer {
        buffer: &'a Buffer,
        width: u32,
        height: u32,
        stride: u32,
    },
}

/// What the display pass highlights: render-node ranges.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Highlight {
    pub selected: Option<(u32, u32)>,
    pub hovered: Option<(u32, u32)>,
}

/// The display pass: its pipeline, the images it samples and the descriptor pointing at them.
pub(crate) struct Display {
    set_layout: DescriptorSetLayout,
    pool: DescriptorPool,
    set: vk::DescriptorSet,
    layout: PipelineLayout,
    pipeline: GraphicsPipeline,
    sampler: Sampler,
    id_sampler: Sampler,
    image: Option<Image>,
    ids: Option<Image>,
    id_stride: u32,
    /// An 8-bit image from the CPU (an AOV view), uploaded here before it is shown.
    upload: Option<Image>,
    /// The display image holds finished screen values (an AOV view): no exposure, tone
    /// mapping or sRGB encoding.
    display_referred: bool,
}

impl Display {
    /// Builds the pipeline for subpass 0 of `render_pass` (the swapchain's, whose colour
    /// attachment has `color_format`).
    pub fn new(
        ctx: &Context,
        render_pass: vk::RenderPass,
        color_format: vk::Format,
    ) -> Result<Display, ViewError> {
        let frag = vk::ShaderStageFlags::FRAGMENT;
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[
                DescriptorBinding::new(0, sampled, frag),
                DescriptorBinding::new(1, sampled, frag),
            ],
        )?;
        let pool = DescriptorPool::for_layouts(ctx, &[&set_layout], 1)?;
        let set = pool.allocate(ctx, &set_layout)?;
        let layout = PipelineLayout::create(
            ctx,
            &[&set_layout],
            std::mem::size_of::<Push>() as u32,
            frag,
        )?;
        let clamp = SamplerDesc {
            address_u: lucent_vk::AddressMode::ClampToEdge,
            address_v: lucent_vk::AddressMode::ClampToEdge,
            address_w: lucent_vk::AddressMode::ClampToEdge,
            max_lod: Some(0.0),
            ..Default::default()
        };
        let sampler = Sampler::create(ctx, &clamp)?;
        // Integer ids are fetched, never filtered.
        let id_sampler = Sampler::create(
            ctx,
            &SamplerDesc {
                mag_filter: lucent_vk::Filter::Nearest,
                min_filter: lucent_vk::Filter::Nearest,
                mipmap_mode: lucent_vk::MipmapMode::Nearest,
                ..clamp
            },
        )?;
        let pipeline = create_pipeline(ctx, render_pass, color_format, layout.raw())?;
        Ok(Display {
            set_layout,
            pool,
            set,
            layout,
            pipeline,
            sampler,
            id_sampler,
            image: None,
            ids: None,
            id_stride: 1,
            upload: None,
            display_referred: false,
        })
    }

    /// Copies `src` (in `layout`, `TRANSFER_SRC` usage; RGBA16F or RGBA32F linear radiance)
    /// into the display image and the frame's ids into the id image, in one submission. The
    /// caller has waited for the last frame (its draw sampled the old images).
    pub fn show(
        &mut self,
        ctx: &Context,
        src: &Image,
        layout: vk::ImageLayout,
        ids: Ids<'_>,
    ) -> Result<(), ViewError> {
        self.display_referred = false;
        self.copy_in(ctx, src, layout, ids)
    }

    /// Shows `rgba` (`size`, 8-bit RGBA screen values, rows top to bottom) as it is, with the
    /// frame's ids beside it for picking and the outline. The caller has waited for the last
    /// frame.
    pub fn show_rgba8(
        &mut self,
        ctx: &Context,
        (width, height): (u32, u32),
        rgba: &[u8],
        ids: Ids<'_>,
    ) -> Result<(), ViewError> {
        let usage = vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
        ensure(
            ctx,
            &mut self.upload,
            width,
            height,
            vk::Format::R8G8B8A8_UNORM,
            usage,
        )?;
        let upload = self.upload.take().expect("made above");
        let staged = stage(ctx, &upload, rgba);
        let shown = staged
            .and_then(|()| self.copy_in(ctx, &upload, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, ids));
        self.upload = Some(upload);
        shown?;
        self.display_referred = true;
        Ok(())
    }

    fn copy_in(
        &mut self,
        ctx: &Context,
        src: &Image,
        layout: vk::ImageLayout,
        ids: Ids<'_>,
    ) -> Result<(), ViewError> {
        let (id_w, id_h, id_format, stride) = match ids {
            Ids::Image(i, _) => (i.width(), i.height(), vk::Format::R32_UINT, 1),
            Ids::Buffer {
                width,
                height,
                stride,
                ..
            } => (
                width * stride,
                height,
                vk::Format::R32G32B32A32_UINT,
                stride,
            ),
        };
        let sampled = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        let (w, h) = (src.width(), src.height());
        let fresh_colour = ensure(ctx, &mut self.image, w, h, DISPLAY_FORMAT, sampled)?;
        let fresh_ids = ensure(ctx, &mut self.ids, id_w, id_h, id_format, sampled)?;
        self.id_stride = stride;
        if fresh_colour || fresh_ids {
            self.write_set(ctx);
        }
        let dst = self.image.as_ref().expect("made above");
        let id_dst = self.ids.as_ref().expect("made above");
        ctx.submit_and_wait(|cmd| {
            record_blit(ctx, cmd, src, layout, dst);
            match ids {
                Ids::Image(i, l) => record_id_image_copy(ctx, cmd, i, l, id_dst),
                Ids::Buffer { buffer, .. } => record_id_buffer_copy(ctx, cmd, buffer, id_dst),
            }
        })?;
        Ok(())
    }

    fn write_set(&self, ctx: &Context) {
        let (Some(image), Some(ids)) = (&self.image, &self.ids) else {
            return;
        };
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        write_descriptor_set(
            ctx,
            self.set,
            &[
                DescriptorWrite::SampledImage {
                    binding: 0,
                    element: 0,
                    view: image.view(),
                    sampler: self.sampler.raw(),
                    layout: read,
                },
                DescriptorWrite::SampledImage {
                    binding: 1,
                    element: 0,
                    view: ids.view(),
                    sampler: self.id_sampler.raw(),
                    layout: read,
                },
            ],
        );
    }

    /// Draws the display image into `rect` (physical pixels) of the current render pass.
    pub fn cmd_draw(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        rect: vk::Rect2D,
        (mapper, exposure): (ToneMapper, f32),
        highlight: Highlight,
    ) {
        if self.image.is_none() || rect.extent.width == 0 || rect.extent.height == 0 {
            return;
        }
        let range = |r: Option<(u32, u32)>| r.map_or([0, 0], |(a, b)| [a, b]);
        let push = Push {
            mapper: match mapper {
                _ if self.display_referred => 3,
                ToneMapper::PbrNeutral => 0,
                ToneMapper::Agx => 1,
                ToneMapper::AcesFit => 2,
            },
            exposure,
            selected: range(highlight.selected),
            hovered: range(highlight.hovered),
            id_stride: self.id_stride,
            _pad: 0,
        };
        // `cmd` records inside the swapchain render pass the pipeline was made for; the set
        // points at the display images in SHADER_READ_ONLY_OPTIMAL (`show` left them there).
        let rec = GraphicsRecorder::new(ctx, cmd);
        rec.bind_pipeline(self.pipeline);
        rec.set_viewport_rect(rect);
        rec.set_raster_state(vk::CullModeFlags::NONE, vk::FrontFace::COUNTER_CLOCKWISE);
        rec.bind_set(self.layout.raw(), self.set);
        rec.push_constants(self.layout.raw(), vk::ShaderStageFlags::FRAGMENT, &push);
        rec.draw(3);
    }

    /// Destroys everything (the GPU must be idle).
    pub fn destroy(self, ctx: &Context) {
        for i in [self.image, self.ids, self.upload].into_iter().flatten() {
            i.destroy(ctx);
        }
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.pool.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.sampler.destroy(ctx);
        self.id_sampler.destroy(ctx);
    }
}

/// Uploads `rgba` into `image`, left in `TRANSFER_SRC_OPTIMAL`.
fn stage(ctx: &Context, image: &Image, rgba: &[u8]) -> Result<(), ViewError> {
    let mut up = StagingUploader::new(ctx, rgba.len() as u64)?;
    let written = up
        .write_image(ctx, image, 0, rgba, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .and_then(|()| up.flush(ctx));
    up.destroy(ctx);
    Ok(written?)
}

/// Makes `slot` an image of this size, format and usage unless it is one; returns whether
/// it was made anew.
fn ensure(
    ctx: &Context,
    slot: &mut Option<Image>,
    width: u32,
    height: u32,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
) -> Result<bool, ViewError> {
    let fits = slot
        .as_ref()
        .is_some_and(|i| (i.width(), i.height(), i.format()) == (width, height, format));
    if fits {
        return Ok(false);
    }
    let fresh = Image::create(
        ctx,
        &ImageDesc::new("viewport display", width, height, format, usage),
    )?;
    if let Some(old) = slot.replace(fresh) {
        old.destroy(ctx);
    }
    Ok(true)
}
