//! The material SSBO: one [`GltfMaterial`] per glTF material plus glTF's default material at
//! the end, and the textures they sample.

use lucent_scene::doc;
use lucent_scene::extensions::{self, TextureTransform};
use lucent_scene::Scene;
use lucent_vk::{Context, StagingUploader};

use crate::buffers::GpuArray;
use crate::error::Result;
use crate::gpu_types::{alpha_mode, material_flags, GltfMaterial, GltfTextureInfo};
use crate::textures::Textures;

fn texture_info(
    slot: &dyn Fn(u32, bool) -> i32,
    index: u32,
    tex_coord: u32,
    srgb: bool,
    transform: Option<TextureTransform>,
) -> GltfTextureInfo {
    let t = transform.unwrap_or_default();
    GltfTextureInfo {
        index: slot(index, srgb),
        tex_coord: t.tex_coord.unwrap_or(tex_coord) as i32,
        rotation: t.rotation.unwrap_or(0.0) as f32,
        _pad: 0.0,
        offset: doc::number::f32s(t.offset.unwrap_or([0.0, 0.0])),
        scale: doc::number::f32s(t.scale.unwrap_or([1.0, 1.0])),
    }
}

/// Every (texture, sRGB) pair the materials sample, sorted: base colour and emissive read
/// sRGB, the others linear data.
pub fn texture_uses(doc: &doc::Root) -> Vec<(u32, bool)> {
    let mut uses = Vec::new();
    for m in &doc.materials {
        for (slot, t) in m.core_textures() {
            if let Some(t) = t {
                let srgb = matches!(slot, "baseColorTexture" | "emissiveTexture");
                uses.push((t.index.get(), srgb));
            }
        }
    }
    uses.sort_unstable();
    uses.dedup();
    uses
}

/// The GPU form of a glTF material; `slot(texture, srgb)` is the descriptor-array index of a
/// (texture, colour space) pair (-1 when absent).
pub fn gpu_material(m: &doc::Material, slot: &dyn Fn(u32, bool) -> i32) -> GltfMaterial {
    let pbr = m.pbr();
    let ext = extensions::material_extensions(m);
    let mut flags = 0;
    if ext.unlit {
        flags |= material_flags::UNLIT;
    }
    if ext.transmission.is_some() {
        flags |= material_flags::TRANSMISSION;
    }
    if ext.volume.is_some() {
        flags |= material_flags::VOLUME;
    }
    let info = |i: Option<&doc::TextureInfo>, srgb: bool| {
        i.map_or(GltfTextureInfo::NONE, |t| {
            texture_info(
                slot,
                t.index.get(),
                t.tex_coord(),
                srgb,
                extensions::texture_transform(t),
            )
        })
    };
    GltfMaterial {
        base_color_factor: doc::number::f32s(pbr.base_color_factor()),
        emissive_factor: doc::number::f32s(m.emissive_factor()),
        emissive_strength: ext.emissive_strength.unwrap_or(1.0) as f32,
        metallic_factor: pbr.metallic_factor() as f32,
        roughness_factor: pbr.roughness_factor() as f32,
        normal_scale: m.normal_texture.as_ref().map_or(1.0, |n| n.scale() as f32),
        occlusion_strength: m
            .occlusion_texture
            .as_ref()
            .map_or(1.0, |o| o.strength() as f32),
        alpha_cutoff: m.alpha_cutoff() as f32,
        alpha_mode: match m.alpha_mode() {
            doc::AlphaMode::Mask => alpha_mode::MASK,
            doc::AlphaMode::Blend => alpha_mode::BLEND,
            doc::AlphaMode::Opaque => alpha_mode::OPAQUE,
        },
        double_sided: m.double_sided() as i32,
        flags,
        base_color_texture: info(pbr.base_color_texture.as_ref(), true),
        metallic_roughness_texture: info(pbr.metallic_roughness_texture.as_ref(), false),
        normal_texture: info(m.normal_texture.as_ref(), false),
        occlusion_texture: info(m.occlusion_texture.as_ref(), false),
        emissive_texture: info(m.emissive_texture.as_ref(), true),
    }
}

/// Counts of one material sync.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct MaterialSyncResult {
    pub entries: usize,
    pub bytes: u64,
    pub textures_rebuilt: bool,
}

/// Materials SSBO and textures.
pub struct Materials {
    array: GpuArray,
    textures: Textures,
    /// What the GPU holds (file materials, then the default material).
    mirror: Vec<GltfMaterial>,
}

impl Materials {
    /// Build textures and upload every material.
    pub(crate) fn new(ctx: &Context, up: &mut StagingUploader, scene: &Scene) -> Result<Self> {
        let model = scene.model();
        let textures = Textures::build(ctx, up, model, &texture_uses(&model.doc))?;
        let array = match GpuArray::new(
            ctx,
            "materials",
            std::mem::size_of::<GltfMaterial>() as u64,
            model.doc.materials.len() + 1,
        ) {
            Ok(a) => a,
            Err(e) => {
                textures.destroy(ctx);
                return Err(e);
            }
        };
        let mut me = Self {
            array,
            textures,
            mirror: Vec::new(),
        };
        me.mirror = me.expected(scene.render_doc());
        me.array.write(ctx, up, 0, &me.mirror)?;
        Ok(me)
    }

    /// The GPU entries the rendered document (posed materials included) calls for now.
    pub(crate) fn expected(&self, doc: &doc::Root) -> Vec<GltfMaterial> {
        doc.materials
            .iter()
            .map(|m| gpu_material(m, &|t, srgb| self.textures.slot(t, srgb)))
            .chain(std::iter::once(GltfMaterial::default()))
            .collect()
    }

    /// Upload changed materials: surgically for `changed`, everything when the count or the
    /// set of sampled textures changed (textures are then rebuilt, so descriptor arrays that
    /// consumers wrote from [`Textures::bindings`] must be rewritten).
    pub(crate) fn sync(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        scene: &Scene,
        changed: &[u32],
    ) -> Result<MaterialSyncResult> {
        let mut result = MaterialSyncResult::default();
        let model = scene.model();
        let uses = texture_uses(&model.doc);
        if uses != self.textures.uses() {
            // Images may be bound by pending uploads' descriptors: every submission waited, so
            // the old set can go now.
            up.flush(ctx)?;
            let fresh = Textures::build(ctx, up, model, &uses)?;
            std::mem::replace(&mut self.textures, fresh).destroy(ctx);
            result.textures_rebuilt = true;
        }
        let expected = self.expected(scene.render_doc());
        let count_changed = expected.len() != self.mirror.len();
        let recreated = self.array.resize(ctx, expected.len())?;
        if count_changed || recreated || result.textures_rebuilt {
            result.bytes += self.array.write(ctx, up, 0, &expected)?;
            result.entries = expected.len();
        } else {
            let mut list: Vec<u32> = changed.to_vec();
            list.sort_unstable();
            list.dedup();
            for m in list {
                let m = m as usize;
                if m < expected.len() {
                    result.bytes += self.array.write(ctx, up, m, &expected[m..m + 1])?;
                    result.entries += 1;
                }
            }
        }
        self.mirror = expected;
        Ok(result)
    }

    /// The textures.
    pub fn textures(&self) -> &Textures {
        &self.textures
    }

    /// The SSBO.
    pub fn buffer(&self) -> &lucent_vk::Buffer {
        self.array.buffer()
    }

    pub(crate) fn address(&self) -> u64 {
        self.array.address()
    }

    /// File materials (without the default one).
    pub fn count(&self) -> usize {
        self.mirror.len().saturating_sub(1)
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        self.array.destroy(ctx);
        self.textures.destroy(ctx);
    }
}
