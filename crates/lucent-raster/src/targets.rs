//! Offscreen render targets: the colour pass (RGBA16F, optionally 4x multisampled and resolved,
//! D32 depth), the copy of the opaque scene that transmissive surfaces see (RGBA16F, every mip)
//! and the non-multisampled AOV pass (integer ids, normal, albedo, view depth).

use lucent_vk::{
    cmd_image_transitions, full_mip_count, vk, Access, Context, Image, ImageDesc, ImageTransition,
};

use crate::error::Result;

/// Linear radiance + coverage. RGBA16F: blendable and filterable on every device.
pub(crate) const COLOR_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub(crate) const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// AOV attachments in shader output order (aov.frag): id, material, primitive, normal,
/// albedo, view depth.
pub(crate) const AOV_FORMATS: [vk::Format; 6] = [
    vk::Format::R32_UINT,
    vk::Format::R32_UINT,
    vk::Format::R32_UINT,
    vk::Format::R32G32B32A32_SFLOAT,
    vk::Format::R32G32B32A32_SFLOAT,
    vk::Format::R32_SFLOAT,
];

/// Clear values of the AOVs: NO_HIT ids, zero normal/albedo, +inf depth.
pub(crate) fn aov_clear_values() -> [vk::ClearValue; 6] {
    let uint = vk::ClearValue {
        color: vk::ClearColorValue {
            uint32: [u32::MAX; 4],
        },
    };
    let zero = vk::ClearValue {
        color: vk::ClearColorValue { float32: [0.0; 4] },
    };
    let inf = vk::ClearValue {
        color: vk::ClearColorValue {
            float32: [f32::INFINITY; 4],
        },
    };
    [uint, uint, uint, zero, zero, inf]
}

pub(crate) const WRITE_COLOR: Access = Access::new(
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::COLOR_ATTACHMENT_READ.as_raw(),
    ),
);
pub(crate) const WRITE_DEPTH: Access = Access::new(
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
    ),
);
/// An execution dependency on everything before (previous frames' readback copies), no
/// memory to make available: old contents are discarded.
pub(crate) const AFTER_ALL: Access = Access::new(
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::NONE,
);

/// The images of one (width, height, samples) configuration.
pub(crate) struct Targets {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// Single-sample colour: the resolve target with MSAA, else rendered directly.
    pub color: Image,
    pub msaa_color: Option<Image>,
    /// Depth of the colour pass (same sample count).
    pub depth: Image,
    pub aovs: Vec<Image>,
    pub aov_depth: Image,
    /// The resolved colour of the opaque draws, with its mip chain (rougher transmission reads
    /// coarser mips); in `SHADER_READ_ONLY_OPTIMAL` during the colour pass.
    pub scene_copy: Image,
}

fn attachment(ctx: &Context, name: &str, w: u32, h: u32, format: vk::Format) -> Result<Image> {
    Ok(Image::create(
        ctx,
        &ImageDesc::new(
            name,
            w,
            h,
            format,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ),
    )?)
}

impl Targets {
    pub fn new(ctx: &Context, width: u32, height: u32, samples: u32) -> Result<Self> {
        let mut made: Vec<Image> = Vec::new();
        let mut raw: Vec<Image> = Vec::new();
        let r = Self::create_all(ctx, width, height, samples, &mut made, &mut raw);
        if r.is_err() {
            made.into_iter().chain(raw).for_each(|i| i.destroy(ctx));
        }
        r
    }

    fn create_all(
        ctx: &Context,
        width: u32,
        height: u32,
        samples: u32,
        made: &mut Vec<Image>,
        raw: &mut Vec<Image>,
    ) -> Result<Self> {
        let sample_flags = vk::SampleCountFlags::from_raw(samples);
        made.push(attachment(
            ctx,
            "raster colour",
            width,
            height,
            COLOR_FORMAT,
        )?);
        if samples > 1 {
            raw.push(Image::create(
                ctx,
                &ImageDesc::new(
                    "raster colour msaa",
                    width,
                    height,
                    COLOR_FORMAT,
                    // Not transient: a frame with transmission stores it between two passes.
                    vk::ImageUsageFlags::COLOR_ATTACHMENT,
                )
                .with_samples(sample_flags),
            )?);
        }
        raw.push(Image::create(
            ctx,
            &ImageDesc::new(
                "raster depth",
                width,
                height,
                DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            )
            .with_samples(sample_flags),
        )?);
        for (i, f) in AOV_FORMATS.iter().enumerate() {
            made.push(attachment(
                ctx,
                &format!("raster aov {i}"),
                width,
                height,
                *f,
            )?);
        }
        made.push(Image::create(
            ctx,
            &ImageDesc::new(
                "raster aov depth",
                width,
                height,
                DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            ),
        )?);
        made.push(Image::create(
            ctx,
            &ImageDesc::new(
                "raster opaque scene copy",
                width,
                height,
                COLOR_FORMAT,
                vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::TRANSFER_DST
                    | vk::ImageUsageFlags::SAMPLED,
            )
            .with_mips(full_mip_count(width, height)),
        )?);
        let scene_copy = made.pop().expect("pushed");
        let aov_depth = made.pop().expect("pushed");
        let aovs = made.split_off(1);
        let color = made.pop().expect("pushed");
        let depth = raw.pop().expect("pushed");
        let msaa_color = raw.pop();
        Ok(Self {
            width,
            height,
            samples,
            color,
            msaa_color,
            depth,
            aovs,
            aov_depth,
            scene_copy,
        })
    }

    /// Every image to its attachment layout, discarding old contents.
    pub fn cmd_begin_frame(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        let color_range = self.color.full_range();
        let depth_range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            ..color_range
        };
        let to = |image: vk::Image, range, layout, dst| ImageTransition {
            image,
            range,
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: layout,
            src: AFTER_ALL,
            dst,
        };
        let color_layout = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let depth_layout = vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL;
        let mut t = vec![
            to(self.color.raw(), color_range, color_layout, WRITE_COLOR),
            to(self.depth.raw(), depth_range, depth_layout, WRITE_DEPTH),
            to(self.aov_depth.raw(), depth_range, depth_layout, WRITE_DEPTH),
        ];
        if let Some(m) = &self.msaa_color {
            t.push(to(m.raw(), color_range, color_layout, WRITE_COLOR));
        }
        for a in &self.aovs {
            t.push(to(a.raw(), color_range, color_layout, WRITE_COLOR));
        }
        // Readable (if undefined) by every colour draw; a frame with transmission fills it.
        t.push(ImageTransition::whole(
            &self.scene_copy,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            AFTER_ALL,
            Access::new(
                vk::PipelineStageFlags2::FRAGMENT_SHADER,
                vk::AccessFlags2::SHADER_SAMPLED_READ,
            ),
        ));
        cmd_image_transitions(ctx, cmd, &t);
    }

    /// Colour and AOVs to `TRANSFER_SRC_OPTIMAL` for readback.
    pub fn cmd_end_frame(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        let t: Vec<ImageTransition> = std::iter::once(&self.color)
            .chain(&self.aovs)
            .map(|img| {
                ImageTransition::whole(
                    img,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    WRITE_COLOR,
                    Access::TRANSFER_READ,
                )
            })
            .collect();
        cmd_image_transitions(ctx, cmd, &t);
    }

    pub fn destroy(self, ctx: &Context) {
        self.color.destroy(ctx);
        if let Some(m) = self.msaa_color {
            m.destroy(ctx);
        }
        self.depth.destroy(ctx);
        self.aovs.into_iter().for_each(|a| a.destroy(ctx));
        self.aov_depth.destroy(ctx);
        self.scene_copy.destroy(ctx);
    }
}
