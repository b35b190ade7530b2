//! Textures of the materials: decoded by the scene crate (`lucent_scene::codecs::texture`:
//! PNG, JPEG, `EXT_texture_webp`, `KHR_texture_basisu`, fallbacks), uploaded as RGBA8 (sRGB
//! for base colour and emissive, UNORM otherwise) with a full mip chain blitted on the GPU,
//! and the samplers of the file.
//!
//! The descriptor array the shaders index is [`Textures::bindings`]: one entry per distinct
//! (glTF texture, colour space) a material uses. A missing or undecodable image becomes a 1×1
//! white texture and a warning, never an error: a broken texture must not stop the scene.

use std::collections::HashMap;

use lucent_scene::codecs::{self, texture::Rgba8};
use lucent_scene::doc::{self, material as gl};
use lucent_scene::Model;
use lucent_vk::{
    cmd_image_transitions, full_mip_count, vk, Access, AddressMode, Context, Filter, Image,
    ImageDesc, ImageTransition, MipmapMode, Sampler, SamplerDesc, StagingUploader,
};

use crate::error::Result;

/// One entry of the texture descriptor array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureBinding {
    /// View over all mips, in `SHADER_READ_ONLY_OPTIMAL`.
    pub view: vk::ImageView,
    /// The texture's sampler.
    pub sampler: vk::Sampler,
}

/// The pixels texture `texture` shows, or `None` (white) with a warning; a warning too for
/// each image it names that was passed over (a WebP or KTX2 that does not decode).
fn decode(model: &Model, texture: u32, warnings: &mut Vec<String>) -> Option<Rgba8> {
    let mut warn = |msg: String| {
        tracing::warn!("{msg}");
        warnings.push(msg);
    };
    let Some(tex) = model.doc.textures.get(texture as usize) else {
        warn(format!("texture {texture} does not exist: using white"));
        return None;
    };
    match codecs::texture::decode_texture(model, tex) {
        Ok((rgba, passed)) => {
            for p in passed {
                warn(format!(
                    "texture {texture} shows image {} instead of {p}",
                    rgba.image
                ));
            }
            Some(rgba)
        }
        Err(e) => {
            warn(format!(
                "texture {texture} could not be decoded ({e}): using white"
            ));
            None
        }
    }
}

/// Layout of every texture image once uploaded.
pub const TEXTURE_LAYOUT: vk::ImageLayout = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;

/// Images, samplers and the descriptor array.
pub struct Textures {
    images: Vec<Image>,
    samplers: Vec<Sampler>,
    bindings: Vec<TextureBinding>,
    slot_of: HashMap<(u32, bool), i32>,
    uses: Vec<(u32, bool)>,
    warnings: Vec<String>,
    bytes: u64,
}

fn address(mode: Option<u32>) -> AddressMode {
    match mode {
        Some(gl::CLAMP_TO_EDGE) => AddressMode::ClampToEdge,
        Some(gl::MIRRORED_REPEAT) => AddressMode::MirroredRepeat,
        _ => AddressMode::Repeat,
    }
}

/// A Vulkan sampler description from a glTF sampler. Plain NEAREST/LINEAR minification means
/// "no mipmapping" in glTF, so those clamp to mip 0.
fn sampler_desc(s: &doc::Sampler) -> SamplerDesc {
    // GL's NEAREST_MIPMAP_NEAREST, LINEAR_MIPMAP_NEAREST and NEAREST_MIPMAP_LINEAR.
    const NEAREST_MIPMAP_NEAREST: u32 = 9984;
    const LINEAR_MIPMAP_NEAREST: u32 = 9985;
    const NEAREST_MIPMAP_LINEAR: u32 = 9986;
    let mag = match s.mag_filter {
        Some(gl::NEAREST) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min, mip, max_lod) = match s.min_filter {
        Some(gl::NEAREST) => (Filter::Nearest, MipmapMode::Nearest, Some(0.0)),
        Some(gl::LINEAR) => (Filter::Linear, MipmapMode::Nearest, Some(0.0)),
        Some(NEAREST_MIPMAP_NEAREST) => (Filter::Nearest, MipmapMode::Nearest, None),
        Some(LINEAR_MIPMAP_NEAREST) => (Filter::Linear, MipmapMode::Nearest, None),
        Some(NEAREST_MIPMAP_LINEAR) => (Filter::Nearest, MipmapMode::Linear, None),
        _ => (Filter::Linear, MipmapMode::Linear, None),
    };
    SamplerDesc {
        mag_filter: mag,
        min_filter: min,
        mipmap_mode: mip,
        address_u: address(s.wrap_s),
        address_v: address(s.wrap_t),
        address_w: AddressMode::Repeat,
        max_anisotropy: (min == Filter::Linear && max_lod.is_none()).then_some(8.0),
        max_lod,
        compare: None,
    }
}

impl Textures {
    /// Upload the textures in `uses` ((glTF texture, sRGB) pairs, see
    /// [`crate::materials::texture_uses`]) and create the samplers.
    pub fn build(
        ctx: &Context,
        up: &mut StagingUploader,
        model: &Model,
        uses: &[(u32, bool)],
    ) -> Result<Self> {
        let mut me = Self {
            images: Vec::new(),
            samplers: Vec::new(),
            bindings: Vec::new(),
            slot_of: HashMap::new(),
            uses: uses.to_vec(),
            warnings: Vec::new(),
            bytes: 0,
        };
        if let Err(e) = me.fill(ctx, up, model, uses) {
            me.destroy(ctx);
            return Err(e);
        }
        Ok(me)
    }

    fn fill(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        model: &Model,
        uses: &[(u32, bool)],
    ) -> Result<()> {
        let doc = &model.doc;
        for s in &doc.samplers {
            self.samplers.push(Sampler::create(ctx, &sampler_desc(s))?);
        }
        let default_sampler = self.samplers.len();
        self.samplers
            .push(Sampler::create(ctx, &SamplerDesc::default())?);
        if uses.is_empty() {
            return Ok(());
        }

        // Image 0: the white fallback.
        let white = Image::create(
            ctx,
            &ImageDesc::new(
                "white fallback",
                1,
                1,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            ),
        )?;
        up.write_image(ctx, &white, 0, &[255; 4], TEXTURE_LAYOUT)?;
        self.images.push(white);
        self.bytes += 4;

        let mut decoded: HashMap<u32, Option<Rgba8>> = HashMap::new();
        let mut image_of: HashMap<(usize, bool), usize> = HashMap::new();
        let mut to_mip: Vec<usize> = Vec::new();
        for &(texture, srgb) in uses {
            let tex = doc.textures.get(texture as usize);
            let sampler = tex
                .and_then(|t| t.sampler)
                .map_or(default_sampler, |s| s.value().min(default_sampler));
            let pixels = decoded
                .entry(texture)
                .or_insert_with(|| decode(model, texture, &mut self.warnings));
            let image_index = match pixels {
                None => 0,
                Some(rgba) => match image_of.get(&(rgba.image, srgb)) {
                    Some(&i) => i,
                    None => {
                        let i = self.upload(ctx, up, rgba, srgb)?;
                        to_mip.push(i);
                        image_of.insert((rgba.image, srgb), i);
                        i
                    }
                },
            };
            self.slot_of
                .insert((texture, srgb), self.bindings.len() as i32);
            self.bindings.push(TextureBinding {
                view: self.images[image_index].view(),
                sampler: self.samplers[sampler].raw(),
            });
        }
        up.flush(ctx)?;
        generate_mips(ctx, &self.images, &to_mip)?;
        Ok(())
    }

    /// Creates the image for decoded pixels and queues mip 0, which waits as a blit source
    /// (the chain is made after the flush); returns its index.
    fn upload(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        rgba: &Rgba8,
        srgb: bool,
    ) -> Result<usize> {
        let format = if srgb {
            vk::Format::R8G8B8A8_SRGB
        } else {
            vk::Format::R8G8B8A8_UNORM
        };
        let (w, h) = (rgba.width, rgba.height);
        let name = format!(
            "texture image {}{}",
            rgba.image,
            if srgb { " srgb" } else { "" }
        );
        let image = Image::create(
            ctx,
            &ImageDesc::new(
                &name,
                w,
                h,
                format,
                vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_DST
                    | vk::ImageUsageFlags::TRANSFER_SRC,
            )
            .with_mips(full_mip_count(w, h)),
        )?;
        self.images.push(image);
        let at = self.images.len() - 1;
        up.write_image(
            ctx,
            &self.images[at],
            0,
            &rgba.pixels,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        )?;
        self.bytes += rgba.pixels.len() as u64;
        Ok(at)
    }

    /// Descriptor-array index of (texture, colour space), -1 when not uploaded.
    pub fn slot(&self, texture: u32, srgb: bool) -> i32 {
        self.slot_of.get(&(texture, srgb)).copied().unwrap_or(-1)
    }

    /// The descriptor array (materials' texture indices point into it).
    pub fn bindings(&self) -> &[TextureBinding] {
        &self.bindings
    }

    /// The (texture, sRGB) pairs this set was built for.
    pub fn uses(&self) -> &[(u32, bool)] {
        &self.uses
    }

    /// Problems met (missing or undecodable images).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Bytes of mip 0 of every uploaded image.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Number of images (including the fallback).
    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Destroy images and samplers.
    pub fn destroy(self, ctx: &Context) {
        self.images.into_iter().for_each(|i| i.destroy(ctx));
        self.samplers.into_iter().for_each(|s| s.destroy(ctx));
    }
}

/// Fill mips 1.. of `images[which]` by successive linear blits from mip 0 (which is in
/// TRANSFER_SRC_OPTIMAL), then move every mip to [`TEXTURE_LAYOUT`]. Level by level across
/// all images, so each level costs two barriers however many textures there are.
fn generate_mips(ctx: &Context, images: &[Image], which: &[usize]) -> Result<()> {
    if which.is_empty() {
        return Ok(());
    }
    let max_levels = which
        .iter()
        .map(|&i| images[i].mip_levels())
        .max()
        .unwrap_or(1);
    let level_range = |img: &Image, level: u32, count: u32| vk::ImageSubresourceRange {
        aspect_mask: img.aspect(),
        base_mip_level: level,
        level_count: count,
        base_array_layer: 0,
        layer_count: 1,
    };
    ctx.submit_and_wait(|cmd| {
        for level in 1..max_levels {
            let at_level: Vec<&Image> = which
                .iter()
                .map(|&i| &images[i])
                .filter(|img| img.mip_levels() > level)
                .collect();
            let to_dst: Vec<ImageTransition> = at_level
                .iter()
                .map(|img| ImageTransition {
                    image: img.raw(),
                    range: level_range(img, level, 1),
                    old_layout: vk::ImageLayout::UNDEFINED,
                    new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    src: Access::NONE,
                    dst: Access::TRANSFER_WRITE,
                })
                .collect();
            cmd_image_transitions(ctx, cmd, &to_dst);
            for img in &at_level {
                let (sw, sh) = img.mip_extent(level - 1);
                let (dw, dh) = img.mip_extent(level);
                let layers = |mip_level| vk::ImageSubresourceLayers {
                    aspect_mask: img.aspect(),
                    mip_level,
                    base_array_layer: 0,
                    layer_count: 1,
                };
                let blit = vk::ImageBlit {
                    src_subresource: layers(level - 1),
                    src_offsets: [
                        vk::Offset3D::default(),
                        vk::Offset3D {
                            x: sw as i32,
                            y: sh as i32,
                            z: 1,
                        },
                    ],
                    dst_subresource: layers(level),
                    dst_offsets: [
                        vk::Offset3D::default(),
                        vk::Offset3D {
                            x: dw as i32,
                            y: dh as i32,
                            z: 1,
                        },
                    ],
                };
                // SAFETY: `cmd` is recording; the image is live with TRANSFER_SRC|DST usage; the
                // source mip is in TRANSFER_SRC_OPTIMAL (uploaded, or made so by the barrier
                // below in the previous level) and the destination mip was just transitioned
                // to TRANSFER_DST_OPTIMAL; both regions lie inside their mips. RGBA8 UNORM/SRGB
                // support blits with linear filtering on every Vulkan device (mandatory
                // format features).
                unsafe {
                    ctx.device().cmd_blit_image(
                        cmd,
                        img.raw(),
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        img.raw(),
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &[blit],
                        vk::Filter::LINEAR,
                    )
                };
            }
            let to_src: Vec<ImageTransition> = at_level
                .iter()
                .map(|img| ImageTransition {
                    image: img.raw(),
                    range: level_range(img, level, 1),
                    old_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    new_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    src: Access::TRANSFER_WRITE,
                    dst: Access::TRANSFER_READ,
                })
                .collect();
            cmd_image_transitions(ctx, cmd, &to_src);
        }
        let to_read: Vec<ImageTransition> = which
            .iter()
            .map(|&i| {
                let img = &images[i];
                ImageTransition {
                    image: img.raw(),
                    range: level_range(img, 0, img.mip_levels()),
                    old_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    new_layout: TEXTURE_LAYOUT,
                    src: Access::new(
                        vk::PipelineStageFlags2::ALL_TRANSFER,
                        vk::AccessFlags2::TRANSFER_READ | vk::AccessFlags2::TRANSFER_WRITE,
                    ),
                    dst: Access::ALL,
                }
            })
            .collect();
        cmd_image_transitions(ctx, cmd, &to_read);
    })?;
    Ok(())
}
