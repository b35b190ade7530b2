//! Pipelines and descriptors: one set layout (frame uniforms, the scene's texture array, the
//! environment maps), the colour-pass pipelines per sample count (background, opaque/mask and
//! blend per topology) and the AOV pipelines per topology. Created once and cached.

use std::collections::HashMap;

use lucent_render::TextureBinding;
use lucent_vk::{
    spirv_words, vk, write_descriptor_set, Buffer, Context, DescriptorBinding, DescriptorPool,
    DescriptorSetLayout, DescriptorWrite, PipelineLayout, ShaderModule,
};

use crate::error::{RasterError, Result};
use crate::raw::{self, GraphicsDesc};
use crate::shaders;
use crate::targets::{AOV_FORMATS, COLOR_FORMAT, DEPTH_FORMAT};

/// Capacity of the texture descriptor array (partially bound; a fixed size keeps one pipeline
/// layout for every scene).
pub const MAX_TEXTURES: usize = 1024;

const TOPOLOGIES: [vk::PrimitiveTopology; 3] = [
    vk::PrimitiveTopology::POINT_LIST,
    vk::PrimitiveTopology::LINE_LIST,
    vk::PrimitiveTopology::TRIANGLE_LIST,
];

/// Colour-pass pipelines of one sample count; `opaque`/`blend` are indexed by the render
/// primitive's topology (0 points, 1 lines, 2 triangles).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ColorPipelines {
    pub background: vk::Pipeline,
    pub opaque: [vk::Pipeline; 3],
    pub blend: [vk::Pipeline; 3],
}

struct Modules {
    mesh_vert: ShaderModule,
    shade_frag: ShaderModule,
    aov_frag: ShaderModule,
    background_vert: ShaderModule,
    background_frag: ShaderModule,
}

impl Modules {
    fn destroy(self, ctx: &Context) {
        self.mesh_vert.destroy(ctx);
        self.shade_frag.destroy(ctx);
        self.aov_frag.destroy(ctx);
        self.background_vert.destroy(ctx);
        self.background_frag.destroy(ctx);
    }
}

fn module(ctx: &Context, bytes: &[u8]) -> Result<ShaderModule> {
    Ok(ShaderModule::create(ctx, &spirv_words(bytes)?)?)
}

/// Everything pipeline-shaped the renderer owns.
pub(crate) struct Pipelines {
    pub set_layout: DescriptorSetLayout,
    pub layout: PipelineLayout,
    modules: Modules,
    pub aov: [vk::Pipeline; 3],
    color: HashMap<u32, ColorPipelines>,
}

impl Pipelines {
    pub fn new(ctx: &Context) -> Result<Self> {
        let frag = vk::ShaderStageFlags::FRAGMENT;
        let sampler = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[
                DescriptorBinding::new(
                    0,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    vk::ShaderStageFlags::VERTEX | frag,
                ),
                DescriptorBinding::array(1, sampler, MAX_TEXTURES as u32, frag),
                DescriptorBinding::new(2, sampler, frag),
                DescriptorBinding::new(3, sampler, frag),
                DescriptorBinding::new(4, sampler, frag),
            ],
        )?;
        let layout = match PipelineLayout::create(ctx, &[&set_layout], 0, frag) {
            Ok(l) => l,
            Err(e) => {
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        let modules = (|| -> Result<Modules> {
            Ok(Modules {
                mesh_vert: module(ctx, shaders::MESH_VERT)?,
                shade_frag: module(ctx, shaders::SHADE_FRAG)?,
                aov_frag: module(ctx, shaders::AOV_FRAG)?,
                background_vert: module(ctx, shaders::BACKGROUND_VERT)?,
                background_frag: module(ctx, shaders::BACKGROUND_FRAG)?,
            })
        })();
        let modules = match modules {
            Ok(m) => m,
            Err(e) => {
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                return Err(e);
            }
        };
        let mut me = Self {
            set_layout,
            layout,
            modules,
            aov: [vk::Pipeline::null(); 3],
            color: HashMap::new(),
        };
        for (i, topology) in TOPOLOGIES.iter().enumerate() {
            let desc = GraphicsDesc {
                vert: me.modules.mesh_vert.raw(),
                frag: me.modules.aov_frag.raw(),
                topology: *topology,
                color_formats: &AOV_FORMATS,
                depth_format: DEPTH_FORMAT,
                samples: vk::SampleCountFlags::TYPE_1,
                blend: false,
                depth_test: true,
                depth_write: true,
            };
            match raw::create_graphics_pipeline(ctx, me.layout.raw(), &desc) {
                Ok(p) => me.aov[i] = p,
                Err(e) => {
                    me.destroy(ctx);
                    return Err(e);
                }
            }
        }
        Ok(me)
    }

    /// The colour pipelines for `samples`, created on first use.
    pub fn color(&mut self, ctx: &Context, samples: u32) -> Result<&ColorPipelines> {
        if !self.color.contains_key(&samples) {
            let made = self.create_color(ctx, samples)?;
            self.color.insert(samples, made);
        }
        Ok(&self.color[&samples])
    }

    fn create_color(&self, ctx: &Context, samples: u32) -> Result<ColorPipelines> {
        let formats = [COLOR_FORMAT];
        let base = GraphicsDesc {
            vert: self.modules.mesh_vert.raw(),
            frag: self.modules.shade_frag.raw(),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            color_formats: &formats,
            depth_format: DEPTH_FORMAT,
            samples: vk::SampleCountFlags::from_raw(samples),
            blend: false,
            depth_test: true,
            depth_write: true,
        };
        let mut descs = vec![GraphicsDesc {
            vert: self.modules.background_vert.raw(),
            frag: self.modules.background_frag.raw(),
            depth_test: false,
            depth_write: false,
            ..base.clone()
        }];
        for blend in [false, true] {
            for topology in TOPOLOGIES {
                descs.push(GraphicsDesc {
                    topology,
                    blend,
                    // Blended surfaces test against opaque depth but do not occlude each other.
                    depth_write: !blend,
                    ..base.clone()
                });
            }
        }
        let mut made = Vec::with_capacity(descs.len());
        for d in &descs {
            match raw::create_graphics_pipeline(ctx, self.layout.raw(), d) {
                Ok(p) => made.push(p),
                Err(e) => {
                    made.into_iter().for_each(|p| raw::destroy_pipeline(ctx, p));
                    return Err(e);
                }
            }
        }
        Ok(ColorPipelines {
            background: made[0],
            opaque: [made[1], made[2], made[3]],
            blend: [made[4], made[5], made[6]],
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for p in self.aov {
            if p != vk::Pipeline::null() {
                raw::destroy_pipeline(ctx, p);
            }
        }
        for (_, c) in self.color {
            for p in std::iter::once(c.background).chain(c.opaque).chain(c.blend) {
                raw::destroy_pipeline(ctx, p);
            }
        }
        self.modules.destroy(ctx);
        self.layout.destroy(ctx);
        self.set_layout.destroy(ctx);
    }
}

/// What the descriptor set points at; the set is rebuilt when any of it changes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BindingKey {
    /// The renderer's own uniform buffer (lives as long as the renderer).
    pub uniforms: vk::Buffer,
    /// `GpuScene::texture_generation` of the texture array: never reused, unlike the handles
    /// of a destroyed mirror's textures, which the driver may give to the next mirror's.
    pub textures: u64,
    /// (view, sampler) of the background, specular and LUT images (the renderer's own; the set
    /// is dropped with them when they are rebuilt).
    pub env: [(vk::ImageView, vk::Sampler); 3],
}

/// The descriptor set of the current bindings (a fresh pool per change, so no stale
/// descriptors of destroyed textures linger in the array).
pub(crate) struct Bindings {
    pool: DescriptorPool,
    pub set: vk::DescriptorSet,
    pub key: BindingKey,
}

impl Bindings {
    pub fn new(
        ctx: &Context,
        layout: &DescriptorSetLayout,
        uniforms: &Buffer,
        textures: &[TextureBinding],
        key: BindingKey,
    ) -> Result<Self> {
        if textures.len() > MAX_TEXTURES {
            return Err(RasterError::TooManyTextures {
                count: textures.len(),
                max: MAX_TEXTURES,
            });
        }
        let pool = DescriptorPool::for_layouts(ctx, &[layout], 1)?;
        let set = match pool.allocate(ctx, layout) {
            Ok(s) => s,
            Err(e) => {
                pool.destroy(ctx);
                return Err(e.into());
            }
        };
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let mut writes = vec![DescriptorWrite::UniformBuffer {
            binding: 0,
            buffer: uniforms,
        }];
        for (i, t) in textures.iter().enumerate() {
            writes.push(DescriptorWrite::SampledImage {
                binding: 1,
                element: i as u32,
                view: t.view,
                sampler: t.sampler,
                layout: read,
            });
        }
        for (i, (view, sampler)) in key.env.iter().enumerate() {
            writes.push(DescriptorWrite::SampledImage {
                binding: 2 + i as u32,
                element: 0,
                view: *view,
                sampler: *sampler,
                layout: read,
            });
        }
        write_descriptor_set(ctx, set, &writes);
        Ok(Self { pool, set, key })
    }

    pub fn destroy(self, ctx: &Context) {
        self.pool.destroy(ctx);
    }
}
