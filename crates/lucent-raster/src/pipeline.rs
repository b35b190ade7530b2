//! Pipelines and descriptors: one set layout (frame uniforms, the scene's texture array, the
//! environment maps, the shadow block and maps), the colour-pass pipelines per sample count
//! (background, opaque/mask and blend per topology), the AOV pipelines per topology and the
//! shadow pipeline (triangles, depth only, layer as push constant). Created once and cached.

use std::collections::HashMap;

use lucent_render::TextureBinding;
use lucent_vk::{
    spirv_words, vk, write_descriptor_set, Buffer, Context, DescriptorBinding, DescriptorPool,
    DescriptorSetLayout, DescriptorWrite, GraphicsDesc, GraphicsPipeline, PipelineLayout,
    ShaderModule,
};

use crate::error::{RasterError, Result};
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
    pub background: GraphicsPipeline,
    pub opaque: [GraphicsPipeline; 3],
    pub blend: [GraphicsPipeline; 3],
}

struct Modules {
    mesh_vert: ShaderModule,
    shade_frag: ShaderModule,
    aov_frag: ShaderModule,
    background_vert: ShaderModule,
    background_frag: ShaderModule,
    shadow_vert: ShaderModule,
    shadow_frag: ShaderModule,
}

impl Modules {
    fn destroy(self, ctx: &Context) {
        for m in [
            self.mesh_vert,
            self.shade_frag,
            self.aov_frag,
            self.background_vert,
            self.background_frag,
            self.shadow_vert,
            self.shadow_frag,
        ] {
            m.destroy(ctx);
        }
    }
}

/// Push constants of the shadow pass (vertex stage): the layer being rendered.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ShadowPush {
    pub layer: u32,
    pub _pad: [u32; 3],
}

/// Stages that see [`ShadowPush`].
pub(crate) const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::VERTEX;

/// Depth bias of the shadow pass (constant, slope), on top of the lookup's normal offset.
const SHADOW_DEPTH_BIAS: (f32, f32) = (1.0, 1.5);

/// Create every pipeline of `descs`, or none.
fn create_all(
    ctx: &Context,
    layout: &PipelineLayout,
    descs: &[GraphicsDesc<'_>],
) -> Result<Vec<GraphicsPipeline>> {
    let mut made = Vec::with_capacity(descs.len());
    for d in descs {
        match GraphicsPipeline::create(ctx, layout.raw(), d) {
            Ok(p) => made.push(p),
            Err(e) => {
                made.into_iter().for_each(|p| p.destroy(ctx));
                return Err(e.into());
            }
        }
    }
    Ok(made)
}

fn module(ctx: &Context, bytes: &[u8]) -> Result<ShaderModule> {
    Ok(ShaderModule::create(ctx, &spirv_words(bytes)?)?)
}

/// Everything pipeline-shaped the renderer owns.
pub(crate) struct Pipelines {
    pub set_layout: DescriptorSetLayout,
    pub layout: PipelineLayout,
    modules: Modules,
    pub aov: [GraphicsPipeline; 3],
    /// Depth-only, triangles (points and lines cast no shadow).
    pub shadow: GraphicsPipeline,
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
                DescriptorBinding::new(
                    5,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    vk::ShaderStageFlags::VERTEX | frag,
                ),
                DescriptorBinding::new(6, sampler, frag),
                DescriptorBinding::new(7, sampler, frag),
            ],
        )?;
        let push = std::mem::size_of::<ShadowPush>() as u32;
        let layout = match PipelineLayout::create(ctx, &[&set_layout], push, PUSH_STAGES) {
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
                shadow_vert: module(ctx, shaders::SHADOW_VERT)?,
                shadow_frag: module(ctx, shaders::SHADOW_FRAG)?,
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
        let mut descs: Vec<GraphicsDesc> = TOPOLOGIES
            .iter()
            .map(|topology| GraphicsDesc {
                vert: modules.mesh_vert.raw(),
                frag: modules.aov_frag.raw(),
                topology: *topology,
                color_formats: &AOV_FORMATS,
                depth_format: DEPTH_FORMAT,
                samples: vk::SampleCountFlags::TYPE_1,
                blend: false,
                depth_test: true,
                depth_write: true,
                depth_bias: None,
                render_pass: None,
            })
            .collect();
        descs.push(GraphicsDesc {
            vert: modules.shadow_vert.raw(),
            frag: modules.shadow_frag.raw(),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            color_formats: &[],
            depth_format: DEPTH_FORMAT,
            samples: vk::SampleCountFlags::TYPE_1,
            blend: false,
            depth_test: true,
            depth_write: true,
            depth_bias: Some(SHADOW_DEPTH_BIAS),
            render_pass: None,
        });
        let made = match create_all(ctx, &layout, &descs) {
            Ok(m) => m,
            Err(e) => {
                modules.destroy(ctx);
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                return Err(e);
            }
        };
        Ok(Self {
            set_layout,
            layout,
            modules,
            aov: [made[0], made[1], made[2]],
            shadow: made[3],
            color: HashMap::new(),
        })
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
            depth_bias: None,
            render_pass: None,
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
        let made = create_all(ctx, &self.layout, &descs)?;
        Ok(ColorPipelines {
            background: made[0],
            opaque: [made[1], made[2], made[3]],
            blend: [made[4], made[5], made[6]],
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for p in self.aov.into_iter().chain([self.shadow]) {
            p.destroy(ctx);
        }
        for (_, c) in self.color {
            for p in std::iter::once(c.background).chain(c.opaque).chain(c.blend) {
                p.destroy(ctx);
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
    /// (array view, comparison sampler) of the shadow maps (rebuilt when more layers are
    /// needed or the size changes).
    pub shadow_map: (vk::ImageView, vk::Sampler),
    /// (view, sampler) of the targets' opaque scene copy (re-made with the targets).
    pub scene_copy: (vk::ImageView, vk::Sampler),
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
        shadow_uniforms: &Buffer,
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
        let mut writes = vec![
            DescriptorWrite::UniformBuffer {
                binding: 0,
                buffer: uniforms,
            },
            DescriptorWrite::UniformBuffer {
                binding: 5,
                buffer: shadow_uniforms,
            },
            DescriptorWrite::SampledImage {
                binding: 6,
                element: 0,
                view: key.shadow_map.0,
                sampler: key.shadow_map.1,
                layout: read,
            },
            DescriptorWrite::SampledImage {
                binding: 7,
                element: 0,
                view: key.scene_copy.0,
                sampler: key.scene_copy.1,
                layout: read,
            },
        ];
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
