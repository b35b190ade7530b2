//! The ray-tracing pipeline: descriptor layout, pipeline (raygen, two misses, two hit groups),
//! shader binding table, and the one descriptor set.
//!
//! Bindings (set 0, every ray-tracing stage; `shaders/common.glsl`):
//! 0 TLAS, 1 accumulation image (rgba32f storage), 2 AOV buffer, 3 globals (uniform),
//! 4 scene table, 5 material textures (array), 6 environment map, 7 environment CDF.
//!
//! Hit group 0 (path rays): closest hit + alpha any-hit; hit group 1 (shadow rays): the alpha
//! any-hit only. Miss 0 flags a path-ray miss, miss 1 marks a shadow ray unoccluded.

use lucent_vk::{
    spirv_words, vk, Context, DescriptorBinding, DescriptorPool, DescriptorSetLayout, HitGroup,
    PipelineLayout, RtPipeline, RtPipelineDesc, ShaderBindingTable,
};

use crate::error::Result;

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

pub(crate) const B_TLAS: u32 = 0;
pub(crate) const B_ACCUM: u32 = 1;
pub(crate) const B_AOV: u32 = 2;
pub(crate) const B_GLOBALS: u32 = 3;
pub(crate) const B_SCENE: u32 = 4;
pub(crate) const B_TEXTURES: u32 = 5;
pub(crate) const B_ENV_MAP: u32 = 6;
pub(crate) const B_ENV_CDF: u32 = 7;

/// Push constants: first sample index and sample count of a dispatch.
pub(crate) const PUSH_SIZE: u32 = 8;

/// Smallest texture-array size; the array grows (pipeline re-created) by powers of two.
const MIN_TEXTURE_CAPACITY: u32 = 64;

/// Texture-array capacity for `count` textures.
pub(crate) fn texture_capacity(count: usize) -> u32 {
    (count as u32).max(MIN_TEXTURE_CAPACITY).next_power_of_two()
}

pub(crate) fn stages() -> vk::ShaderStageFlags {
    vk::ShaderStageFlags::RAYGEN_KHR
        | vk::ShaderStageFlags::CLOSEST_HIT_KHR
        | vk::ShaderStageFlags::ANY_HIT_KHR
        | vk::ShaderStageFlags::MISS_KHR
}

/// Everything that depends only on the texture capacity.
pub(crate) struct TracePipeline {
    pub texture_capacity: u32,
    pub set_layout: DescriptorSetLayout,
    pub layout: PipelineLayout,
    pub pipeline: RtPipeline,
    pub sbt: ShaderBindingTable,
    pub pool: DescriptorPool,
    pub set: vk::DescriptorSet,
}

impl TracePipeline {
    pub fn new(ctx: &Context, texture_capacity: u32) -> Result<Self> {
        let s = stages();
        use vk::DescriptorType as T;
        let bindings = [
            DescriptorBinding::new(B_TLAS, T::ACCELERATION_STRUCTURE_KHR, s),
            DescriptorBinding::new(B_ACCUM, T::STORAGE_IMAGE, s),
            DescriptorBinding::new(B_AOV, T::STORAGE_BUFFER, s),
            DescriptorBinding::new(B_GLOBALS, T::UNIFORM_BUFFER, s),
            DescriptorBinding::new(B_SCENE, T::STORAGE_BUFFER, s),
            DescriptorBinding::array(B_TEXTURES, T::COMBINED_IMAGE_SAMPLER, texture_capacity, s),
            DescriptorBinding::new(B_ENV_MAP, T::COMBINED_IMAGE_SAMPLER, s),
            DescriptorBinding::new(B_ENV_CDF, T::STORAGE_BUFFER, s),
        ];
        let set_layout = DescriptorSetLayout::create(ctx, &bindings)?;
        let layout = match PipelineLayout::create(
            ctx,
            &[&set_layout],
            PUSH_SIZE,
            vk::ShaderStageFlags::RAYGEN_KHR,
        ) {
            Ok(l) => l,
            Err(e) => {
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        let built = Self::build(ctx, &set_layout, &layout);
        match built {
            Ok((pipeline, sbt, pool, set)) => Ok(Self {
                texture_capacity,
                set_layout,
                layout,
                pipeline,
                sbt,
                pool,
                set,
            }),
            Err(e) => {
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                Err(e)
            }
        }
    }

    fn build(
        ctx: &Context,
        set_layout: &DescriptorSetLayout,
        layout: &PipelineLayout,
    ) -> Result<(
        RtPipeline,
        ShaderBindingTable,
        DescriptorPool,
        vk::DescriptorSet,
    )> {
        let rgen = spirv_words(spirv!("pathtrace.rgen"))?;
        let rchit = spirv_words(spirv!("closest.rchit"))?;
        let rahit = spirv_words(spirv!("alpha.rahit"))?;
        let shadow_ahit = spirv_words(spirv!("shadow.rahit"))?;
        let miss = spirv_words(spirv!("miss.rmiss"))?;
        let shadow_miss = spirv_words(spirv!("shadow.rmiss"))?;
        let misses: [&[u32]; 2] = [&miss, &shadow_miss];
        let hit_groups = [
            HitGroup {
                closest_hit: Some(&rchit),
                any_hit: Some(&rahit),
            },
            HitGroup {
                closest_hit: None,
                any_hit: Some(&shadow_ahit),
            },
        ];
        let pipeline = RtPipeline::create(
            ctx,
            layout,
            &RtPipelineDesc {
                raygen: &rgen,
                misses: &misses,
                hit_groups: &hit_groups,
                max_recursion_depth: 1,
            },
        )?;
        let sbt = match ShaderBindingTable::create(ctx, &pipeline) {
            Ok(s) => s,
            Err(e) => {
                pipeline.destroy(ctx);
                return Err(e.into());
            }
        };
        let pool = match DescriptorPool::for_layouts(ctx, &[set_layout], 1) {
            Ok(p) => p,
            Err(e) => {
                sbt.destroy(ctx);
                pipeline.destroy(ctx);
                return Err(e.into());
            }
        };
        match pool.allocate(ctx, set_layout) {
            Ok(set) => Ok((pipeline, sbt, pool, set)),
            Err(e) => {
                pool.destroy(ctx);
                sbt.destroy(ctx);
                pipeline.destroy(ctx);
                Err(e.into())
            }
        }
    }

    pub fn destroy(self, ctx: &Context) {
        self.pool.destroy(ctx);
        self.sbt.destroy(ctx);
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.set_layout.destroy(ctx);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn texture_capacity_grows_in_powers_of_two() {
        assert_eq!(super::texture_capacity(0), 64);
        assert_eq!(super::texture_capacity(64), 64);
        assert_eq!(super::texture_capacity(65), 128);
    }
}
