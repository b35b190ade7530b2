//! The material SSBO: one [`GltfMaterial`] per glTF material plus glTF's default material at
//! the end, and the textures they sample.

use lucent_scene::json::{self, validation::Checked};
use lucent_scene::Model;
use lucent_vk::{Context, StagingUploader};
use serde::Deserialize;

use crate::buffers::GpuArray;
use crate::error::Result;
use crate::gpu_types::{alpha_mode, material_flags, GltfMaterial, GltfTextureInfo};
use crate::textures::Textures;

/// `KHR_texture_transform` as found in the untyped extension maps of normal and occlusion
/// textures (gltf-json types it only for plain texture infos).
#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
struct TextureTransform {
    offset: Option<[f32; 2]>,
    rotation: Option<f32>,
    scale: Option<[f32; 2]>,
    tex_coord: Option<u32>,
}

const KHR_TEXTURE_TRANSFORM: &str = "KHR_texture_transform";

fn untyped_transform(
    others: Option<&serde_json::Map<String, serde_json::Value>>,
) -> Option<TextureTransform> {
    let v = others?.get(KHR_TEXTURE_TRANSFORM)?;
    TextureTransform::deserialize(v).ok()
}

fn info_transform(info: &json::texture::Info) -> Option<TextureTransform> {
    let t = info.extensions.as_ref()?.texture_transform.as_ref()?;
    Some(TextureTransform {
        offset: Some(t.offset.0),
        rotation: Some(t.rotation.0),
        scale: Some(t.scale.0),
        tex_coord: t.tex_coord,
    })
}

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
        rotation: t.rotation.unwrap_or(0.0),
        _pad: 0.0,
        offset: t.offset.unwrap_or([0.0, 0.0]),
        scale: t.scale.unwrap_or([1.0, 1.0]),
    }
}

/// Every (texture, sRGB) pair the materials sample, sorted: base colour and emissive read
/// sRGB, the others linear data.
pub fn texture_uses(doc: &json::Root) -> Vec<(u32, bool)> {
    let mut uses = Vec::new();
    for m in &doc.materials {
        let pbr = &m.pbr_metallic_roughness;
        if let Some(t) = &pbr.base_color_texture {
            uses.push((t.index.value() as u32, true));
        }
        if let Some(t) = &m.emissive_texture {
            uses.push((t.index.value() as u32, true));
        }
        if let Some(t) = &pbr.metallic_roughness_texture {
            uses.push((t.index.value() as u32, false));
        }
        if let Some(t) = &m.normal_texture {
            uses.push((t.index.value() as u32, false));
        }
        if let Some(t) = &m.occlusion_texture {
            uses.push((t.index.value() as u32, false));
        }
    }
    uses.sort_unstable();
    uses.dedup();
    uses
}

/// The GPU form of a glTF material; `slot(texture, srgb)` is the descriptor-array index of a
/// (texture, colour space) pair (-1 when absent).
pub fn gpu_material(m: &json::Material, slot: &dyn Fn(u32, bool) -> i32) -> GltfMaterial {
    let pbr = &m.pbr_metallic_roughness;
    let ext = m.extensions.as_ref();
    let mut flags = 0;
    if ext.is_some_and(|e| e.unlit.is_some()) {
        flags |= material_flags::UNLIT;
    }
    if ext.is_some_and(|e| e.transmission.is_some()) {
        flags |= material_flags::TRANSMISSION;
    }
    if ext.is_some_and(|e| e.volume.is_some()) {
        flags |= material_flags::VOLUME;
    }
    let info = |i: &Option<json::texture::Info>, srgb: bool| {
        i.as_ref().map_or(GltfTextureInfo::NONE, |t| {
            texture_info(
                slot,
                t.index.value() as u32,
                t.tex_coord,
                srgb,
                info_transform(t),
            )
        })
    };
    // Normal and occlusion slots have types of their own (with scale/strength), but the same
    // index, UV set and untyped extensions; both are linear data.
    let linear = |index: u32, tex_coord: u32, others| {
        texture_info(slot, index, tex_coord, false, untyped_transform(others))
    };
    GltfMaterial {
        base_color_factor: pbr.base_color_factor.0,
        emissive_factor: m.emissive_factor.0,
        emissive_strength: ext
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| s.emissive_strength.0),
        metallic_factor: pbr.metallic_factor.0,
        roughness_factor: pbr.roughness_factor.0,
        normal_scale: m.normal_texture.as_ref().map_or(1.0, |n| n.scale),
        occlusion_strength: m.occlusion_texture.as_ref().map_or(1.0, |o| o.strength.0),
        alpha_cutoff: m.alpha_cutoff.map_or(0.5, |c| c.0),
        alpha_mode: match m.alpha_mode {
            Checked::Valid(json::material::AlphaMode::Mask) => alpha_mode::MASK,
            Checked::Valid(json::material::AlphaMode::Blend) => alpha_mode::BLEND,
            _ => alpha_mode::OPAQUE,
        },
        double_sided: m.double_sided as i32,
        flags,
        base_color_texture: info(&pbr.base_color_texture, true),
        metallic_roughness_texture: info(&pbr.metallic_roughness_texture, false),
        normal_texture: m
            .normal_texture
            .as_ref()
            .map_or(GltfTextureInfo::NONE, |t| {
                linear(
                    t.index.value() as u32,
                    t.tex_coord,
                    t.extensions.as_ref().map(|e| &e.others),
                )
            }),
        occlusion_texture: m
            .occlusion_texture
            .as_ref()
            .map_or(GltfTextureInfo::NONE, |t| {
                linear(
                    t.index.value() as u32,
                    t.tex_coord,
                    t.extensions.as_ref().map(|e| &e.others),
                )
            }),
        emissive_texture: info(&m.emissive_texture, true),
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
    pub(crate) fn new(ctx: &Context, up: &mut StagingUploader, model: &Model) -> Result<Self> {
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
        me.mirror = me.expected(model);
        me.array.write(ctx, up, 0, &me.mirror)?;
        Ok(me)
    }

    /// The GPU entries the model calls for now.
    pub(crate) fn expected(&self, model: &Model) -> Vec<GltfMaterial> {
        model
            .doc
            .materials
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
        model: &Model,
        changed: &[u32],
    ) -> Result<MaterialSyncResult> {
        let mut result = MaterialSyncResult::default();
        let uses = texture_uses(&model.doc);
        if uses != self.textures.uses() {
            // Images may be bound by pending uploads' descriptors: every submission waited, so
            // the old set can go now.
            up.flush(ctx)?;
            let fresh = Textures::build(ctx, up, model, &uses)?;
            std::mem::replace(&mut self.textures, fresh).destroy(ctx);
            result.textures_rebuilt = true;
        }
        let expected = self.expected(model);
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
