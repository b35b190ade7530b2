//! The material SSBO: one [`GltfMaterial`] per glTF material plus glTF's default material at
//! the end, and the textures they sample.

use lucent_scene::doc;
use lucent_scene::extensions::{self, MaterialExtensions, TextureTransform};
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

/// Colour textures (sRGB); every other slot holds linear data.
fn is_srgb_slot(slot: &str) -> bool {
    matches!(
        slot,
        "baseColorTexture"
            | "emissiveTexture"
            | "specularColorTexture"
            | "sheenColorTexture"
            | "diffuseTransmissionColorTexture"
    )
}

/// Every (texture, sRGB) pair the materials sample, sorted. Read off [`gpu_material`] itself
/// (each slot it asks for), so the textures loaded and the slots the GPU material points at
/// cannot disagree.
pub fn texture_uses(doc: &doc::Root) -> Vec<(u32, bool)> {
    let uses = std::cell::RefCell::new(Vec::new());
    for m in &doc.materials {
        gpu_material(m, &|texture, srgb| {
            uses.borrow_mut().push((texture, srgb));
            -1
        });
    }
    let mut uses = uses.into_inner();
    uses.sort_unstable();
    uses.dedup();
    uses
}

/// The texture slots of the material extensions the renderers read, by their glTF names.
fn extension_textures(ext: &MaterialExtensions) -> [(&'static str, Option<&doc::TextureInfo>); 14] {
    let spec = ext.specular.as_ref();
    let coat = ext.clearcoat.as_ref();
    let sheen = ext.sheen.as_ref();
    let film = ext.iridescence.as_ref();
    let diffuse = ext.diffuse_transmission.as_ref();
    [
        (
            "specularTexture",
            spec.and_then(|e| e.specular_texture.as_ref()),
        ),
        (
            "specularColorTexture",
            spec.and_then(|e| e.specular_color_texture.as_ref()),
        ),
        (
            "transmissionTexture",
            ext.transmission
                .as_ref()
                .and_then(|e| e.transmission_texture.as_ref()),
        ),
        (
            "clearcoatTexture",
            coat.and_then(|e| e.clearcoat_texture.as_ref()),
        ),
        (
            "clearcoatRoughnessTexture",
            coat.and_then(|e| e.clearcoat_roughness_texture.as_ref()),
        ),
        (
            "clearcoatNormalTexture",
            coat.and_then(|e| e.clearcoat_normal_texture.as_ref()),
        ),
        (
            "sheenColorTexture",
            sheen.and_then(|e| e.sheen_color_texture.as_ref()),
        ),
        (
            "sheenRoughnessTexture",
            sheen.and_then(|e| e.sheen_roughness_texture.as_ref()),
        ),
        (
            "iridescenceTexture",
            film.and_then(|e| e.iridescence_texture.as_ref()),
        ),
        (
            "iridescenceThicknessTexture",
            film.and_then(|e| e.iridescence_thickness_texture.as_ref()),
        ),
        (
            "anisotropyTexture",
            ext.anisotropy
                .as_ref()
                .and_then(|e| e.anisotropy_texture.as_ref()),
        ),
        (
            "thicknessTexture",
            ext.volume
                .as_ref()
                .and_then(|e| e.thickness_texture.as_ref()),
        ),
        (
            "diffuseTransmissionTexture",
            diffuse.and_then(|e| e.diffuse_transmission_texture.as_ref()),
        ),
        (
            "diffuseTransmissionColorTexture",
            diffuse.and_then(|e| e.diffuse_transmission_color_texture.as_ref()),
        ),
    ]
}

/// glTF's default index of refraction (F0 = 0.04).
pub const DEFAULT_IOR: f32 = 1.5;

/// `KHR_materials_ior`: 0 is allowed by the spec (meaning "no refraction") and anything below
/// 1 is treated as 1, which makes F0 zero rather than negative nonsense.
fn effective_ior(ior: Option<f64>) -> f32 {
    let ior = ior.map_or(DEFAULT_IOR, |i| i as f32);
    if ior.is_finite() {
        ior.max(1.0)
    } else {
        DEFAULT_IOR
    }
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
    let mut g = GltfMaterial {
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
        ior: effective_ior(ext.ior),
        ..GltfMaterial::default()
    };
    layer_extensions(&mut g, &ext);
    let [spec, spec_color, transmission, coat, coat_roughness, coat_normal, sheen_color, sheen_roughness, film, film_thickness, anisotropy, thickness, diffuse, diffuse_color] =
        extension_textures(&ext).map(|(name, t)| info(t, is_srgb_slot(name)));
    g.specular_texture = spec;
    g.specular_color_texture = spec_color;
    g.transmission_texture = transmission;
    g.clearcoat_texture = coat;
    g.clearcoat_roughness_texture = coat_roughness;
    g.clearcoat_normal_texture = coat_normal;
    g.sheen_color_texture = sheen_color;
    g.sheen_roughness_texture = sheen_roughness;
    g.iridescence_texture = film;
    g.iridescence_thickness_texture = film_thickness;
    g.anisotropy_texture = anisotropy;
    g.thickness_texture = thickness;
    g.diffuse_transmission_texture = diffuse;
    g.diffuse_transmission_color_texture = diffuse_color;
    if let Some(sg) = &ext.specular_glossiness {
        specular_glossiness(&mut g, sg, &info);
    }
    g
}

/// `KHR_materials_pbrSpecularGlossiness` in the metallic-roughness model: a dielectric whose
/// `KHR_materials_specular` colour makes F0 the specular colour (the model's F0 is 0.04 times
/// that colour), F90 1, and whose diffuse lobe is scaled by 1 - max(F) — the same BRDF. The
/// specular-glossiness texture is read twice: RGB as the sRGB specular colour, A (linear) as
/// glossiness through the metallic-roughness slot.
fn specular_glossiness(
    g: &mut GltfMaterial,
    sg: &extensions::SpecularGlossiness,
    info: &dyn Fn(Option<&doc::TextureInfo>, bool) -> GltfTextureInfo,
) {
    const CORE_F0: f32 = 0.04;
    g.flags |= material_flags::SPECULAR_GLOSSINESS;
    g.base_color_factor = doc::number::f32s(sg.diffuse_factor.unwrap_or([1.0; 4]));
    g.base_color_texture = info(sg.diffuse_texture.as_ref(), true);
    g.metallic_factor = 0.0;
    g.roughness_factor = sg.glossiness_factor.unwrap_or(1.0) as f32;
    g.metallic_roughness_texture = info(sg.specular_glossiness_texture.as_ref(), false);
    g.ior = DEFAULT_IOR;
    g.specular_factor = 1.0;
    g.specular_color_factor =
        doc::number::f32s(sg.specular_factor.unwrap_or([1.0; 3])).map(|f| f / CORE_F0);
    g.specular_texture = GltfTextureInfo::NONE;
    g.specular_color_texture = info(sg.specular_glossiness_texture.as_ref(), true);
}

/// The factors of the layered extensions (specular, transmission, clearcoat, sheen,
/// iridescence, anisotropy, volume, dispersion, diffuse transmission), with the specification's defaults for absent properties.
fn layer_extensions(g: &mut GltfMaterial, ext: &MaterialExtensions) {
    let f = |v: Option<f64>, default: f32| v.map_or(default, |v| v as f32);
    if let Some(s) = &ext.specular {
        g.specular_factor = f(s.specular_factor, 1.0);
        g.specular_color_factor = doc::number::f32s(s.specular_color_factor.unwrap_or([1.0; 3]));
    }
    if let Some(t) = &ext.transmission {
        g.transmission_factor = f(t.transmission_factor, 0.0).clamp(0.0, 1.0);
    }
    if let Some(c) = &ext.clearcoat {
        g.clearcoat_factor = f(c.clearcoat_factor, 0.0).clamp(0.0, 1.0);
        g.clearcoat_roughness_factor = f(c.clearcoat_roughness_factor, 0.0).clamp(0.0, 1.0);
        g.clearcoat_normal_scale = c
            .clearcoat_normal_texture
            .as_ref()
            .map_or(1.0, |n| n.scale() as f32);
    }
    if let Some(s) = &ext.sheen {
        g.sheen_color_factor = doc::number::f32s(s.sheen_color_factor.unwrap_or([0.0; 3]));
        g.sheen_roughness_factor = f(s.sheen_roughness_factor, 0.0).clamp(0.0, 1.0);
    }
    if let Some(i) = &ext.iridescence {
        g.iridescence_factor = f(i.iridescence_factor, 0.0).clamp(0.0, 1.0);
        g.iridescence_ior = f(i.iridescence_ior, 1.3);
        g.iridescence_thickness_min = f(i.iridescence_thickness_minimum, 100.0);
        g.iridescence_thickness_max = f(i.iridescence_thickness_maximum, 400.0);
    }
    if let Some(v) = &ext.volume {
        g.thickness_factor = f(v.thickness_factor, 0.0).max(0.0);
        g.attenuation_color = doc::number::f32s(v.attenuation_color.unwrap_or([1.0; 3]));
        // Absent (or not positive and finite) means infinitely far: no absorption.
        g.attenuation_distance = v
            .attenuation_distance
            .filter(|d| d.is_finite() && *d > 0.0)
            .map_or(0.0, |d| d as f32);
    }
    if let Some(a) = &ext.anisotropy {
        g.anisotropy_strength = f(a.anisotropy_strength, 0.0).clamp(0.0, 1.0);
        g.anisotropy_rotation = f(a.anisotropy_rotation, 0.0);
    }
    // The spec's dispersion is not negative; a file that says so is read as none.
    g.dispersion = f(ext.dispersion, 0.0).max(0.0);
    if let Some(d) = &ext.diffuse_transmission {
        g.diffuse_transmission_factor = f(d.diffuse_transmission_factor, 0.0).clamp(0.0, 1.0);
        g.diffuse_transmission_color_factor =
            doc::number::f32s(d.diffuse_transmission_color_factor.unwrap_or([1.0; 3]));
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

    /// What the SSBO holds: the file's materials, then glTF's default one.
    pub fn mirror(&self) -> &[GltfMaterial] {
        &self.mirror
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
