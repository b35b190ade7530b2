//! The rasterizer's own samplers (the scene's textures come with theirs).

use lucent_vk::{vk, AddressMode, Context, Filter, MipmapMode, Sampler, SamplerDesc};

use crate::error::Result;

/// Every sampler the renderer binds besides the scene's.
pub(crate) struct Samplers {
    /// Environment maps: u wraps around, v clamps at the poles.
    pub env: Sampler,
    /// The split-sum LUT: clamped, no mips.
    pub lut: Sampler,
    /// Shadow maps: bilinear depth comparisons (each of the lookup's 3x3 taps is a 2x2 filter).
    pub shadow: Sampler,
    /// The opaque scene copy: clamped, trilinear (roughness picks the mip).
    pub scene_copy: Sampler,
}

fn clamped(filter: MipmapMode) -> SamplerDesc {
    SamplerDesc {
        mipmap_mode: filter,
        address_u: AddressMode::ClampToEdge,
        address_v: AddressMode::ClampToEdge,
        address_w: AddressMode::ClampToEdge,
        ..SamplerDesc::default()
    }
}

impl Samplers {
    pub fn new(ctx: &Context) -> Result<Self> {
        let descs = [
            SamplerDesc {
                mag_filter: Filter::Linear,
                min_filter: Filter::Linear,
                address_v: AddressMode::ClampToEdge,
                address_w: AddressMode::ClampToEdge,
                ..SamplerDesc::default()
            },
            clamped(MipmapMode::Nearest),
            SamplerDesc {
                max_lod: Some(0.0),
                compare: Some(vk::CompareOp::LESS_OR_EQUAL),
                ..clamped(MipmapMode::Nearest)
            },
            clamped(MipmapMode::Linear),
        ];
        let mut made = Vec::with_capacity(descs.len());
        for d in &descs {
            match Sampler::create(ctx, d) {
                Ok(s) => made.push(s),
                Err(e) => {
                    made.into_iter().for_each(|s| s.destroy(ctx));
                    return Err(e.into());
                }
            }
        }
        let mut made = made.into_iter();
        let mut next = || made.next().expect("one per desc");
        Ok(Self {
            env: next(),
            lut: next(),
            shadow: next(),
            scene_copy: next(),
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for s in [self.env, self.lut, self.shadow, self.scene_copy] {
            s.destroy(ctx);
        }
    }
}
