//! `#[repr(C)]` mirrors of the GPU structs in `shaders/scene_types.glsl` (std430).
//!
//! Padding is explicit so every byte is initialised (`bytemuck::Pod`), and `const` asserts pin
//! sizes and offsets; `tests/layout.rs` checks the same numbers against SPIR-V reflection of a
//! shader that declares the GLSL structs.

use std::mem::{offset_of, size_of};

use bytemuck::{Pod, Zeroable};
use glam::Mat4;
use lucent_scene::{Affine, RenderNode, Scene};

/// `materialID` of render nodes without a material: shaders use the default material stored
/// after the file's materials (at index `materialCount`). The scene's `NONE` as the GPU's
/// `int` holds it: -1.
pub const NO_MATERIAL: i32 = lucent_scene::NONE as i32;

/// One render node as the shaders see it (`renderNodes[gl_InstanceID]`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GltfRenderNode {
    /// Column-major object-to-world matrix.
    pub object_to_world: [f32; 16],
    /// Column-major inverse (zero when the world matrix is singular, e.g. scale 0).
    pub world_to_object: [f32; 16],
    /// Material index, or [`NO_MATERIAL`].
    pub material_id: i32,
    /// Render primitive (and BLAS) index.
    pub render_prim_id: i32,
    /// std430 rounds the struct up to its 16-byte alignment (mat4).
    pub _pad: [i32; 2],
}

const _: () = assert!(size_of::<GltfRenderNode>() == 144);
const _: () = assert!(offset_of!(GltfRenderNode, world_to_object) == 64);
const _: () = assert!(offset_of!(GltfRenderNode, material_id) == 128);
const _: () = assert!(offset_of!(GltfRenderNode, render_prim_id) == 132);

impl GltfRenderNode {
    /// The GPU entry of a CPU render node. Deterministic, so the validator can recompute it.
    pub fn from_render_node(rn: &RenderNode) -> Self {
        let world = rn.world.to_mat4();
        Self {
            object_to_world: world.to_cols_array(),
            world_to_object: inverse_or_zero(&rn.world),
            material_id: rn.material().map_or(NO_MATERIAL, |m| m as i32),
            render_prim_id: rn.render_prim as i32,
            _pad: [0; 2],
        }
    }
}

/// The primitive-table entry render node `i` reads (its SSBO `renderPrimID` and TLAS
/// `instanceCustomIndex`): for a deformed node its deformation's own entry, which follows the
/// render primitives (`render-primitive count + deformation index`), else its render primitive.
pub fn primitive_entry(scene: &Scene, render_node: usize) -> u32 {
    match scene.deformation_of(render_node as u32) {
        Some(d) => scene.render_primitives().len() as u32 + d,
        None => scene
            .render_nodes()
            .get(render_node)
            .map_or(0, |rn| rn.render_prim),
    }
}

impl GltfRenderNode {
    /// The GPU entries of every render node of `scene`, in order, converted in parallel (a
    /// full upload of a million nodes spends most of its time here: an inverse per node).
    pub fn all_for_scene(scene: &Scene) -> Vec<Self> {
        use rayon::prelude::*;
        scene
            .render_nodes()
            .par_iter()
            .enumerate()
            .map(|(i, rn)| Self::entry(scene, i, rn))
            .collect()
    }

    /// The GPU entry of render node `i` of `scene`: [`GltfRenderNode::from_render_node`] with
    /// the primitive entry of [`primitive_entry`] (a deformed node reads its deformed vertices).
    pub fn for_scene(scene: &Scene, i: usize) -> Option<Self> {
        Some(Self::entry(scene, i, scene.render_nodes().get(i)?))
    }

    fn entry(scene: &Scene, i: usize, rn: &RenderNode) -> Self {
        Self {
            render_prim_id: primitive_entry(scene, i) as i32,
            ..Self::from_render_node(rn)
        }
    }
}

/// Inverse of an affine world matrix; zero for singular ones, where no inverse exists and
/// NaNs would poison every shader that touches the entry.
fn inverse_or_zero(a: &Affine) -> [f32; 16] {
    let affine = a.to_affine3a();
    let det = affine.matrix3.determinant();
    if det == 0.0 || !det.is_finite() {
        return [0.0; 16];
    }
    let inv = Mat4::from(affine.inverse()).to_cols_array();
    if inv.iter().all(|v| v.is_finite()) {
        inv
    } else {
        [0.0; 16]
    }
}

/// A material slot's texture and `KHR_texture_transform`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GltfTextureInfo {
    /// Index into [`crate::GpuScene::textures`], -1 for none.
    pub index: i32,
    /// UV set.
    pub tex_coord: i32,
    /// Rotation in radians (counter-clockwise in UV space).
    pub rotation: f32,
    /// Keeps `offset` at its std430 (8-byte) position.
    pub _pad: f32,
    /// UV offset.
    pub offset: [f32; 2],
    /// UV scale.
    pub scale: [f32; 2],
}

const _: () = assert!(size_of::<GltfTextureInfo>() == 32);
const _: () = assert!(offset_of!(GltfTextureInfo, offset) == 16);
const _: () = assert!(offset_of!(GltfTextureInfo, scale) == 24);

impl GltfTextureInfo {
    /// No texture in this slot.
    pub const NONE: Self = Self {
        index: -1,
        tex_coord: 0,
        rotation: 0.0,
        _pad: 0.0,
        offset: [0.0, 0.0],
        scale: [1.0, 1.0],
    };
}

/// Alpha modes as stored in [`GltfMaterial::alpha_mode`].
pub mod alpha_mode {
    /// `OPAQUE`.
    pub const OPAQUE: i32 = 0;
    /// `MASK`.
    pub const MASK: i32 = 1;
    /// `BLEND`.
    pub const BLEND: i32 = 2;
}

/// Bits of [`GltfMaterial::flags`].
pub mod material_flags {
    /// `KHR_materials_unlit`.
    pub const UNLIT: i32 = 1;
    /// `KHR_materials_transmission`.
    pub const TRANSMISSION: i32 = 2;
    /// `KHR_materials_volume`.
    pub const VOLUME: i32 = 4;
    /// `KHR_materials_pbrSpecularGlossiness`: `roughness_factor` holds the glossiness and the
    /// metallic-roughness slot the specular-glossiness texture, whose alpha is glossiness.
    pub const SPECULAR_GLOSSINESS: i32 = 8;
}

/// Metallic-roughness material.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GltfMaterial {
    /// Linear RGBA base colour factor.
    pub base_color_factor: [f32; 4],
    /// Linear RGB emissive factor.
    pub emissive_factor: [f32; 3],
    /// `KHR_materials_emissive_strength` (1 when absent).
    pub emissive_strength: f32,
    /// Metallic factor.
    pub metallic_factor: f32,
    /// Roughness factor.
    pub roughness_factor: f32,
    /// Normal texture scale.
    pub normal_scale: f32,
    /// Occlusion strength.
    pub occlusion_strength: f32,
    /// Alpha cutoff (MASK mode).
    pub alpha_cutoff: f32,
    /// See [`alpha_mode`].
    pub alpha_mode: i32,
    /// 1 when double-sided.
    pub double_sided: i32,
    /// See [`material_flags`].
    pub flags: i32,
    /// Base colour texture (sRGB).
    pub base_color_texture: GltfTextureInfo,
    /// Metallic (B) / roughness (G) texture.
    pub metallic_roughness_texture: GltfTextureInfo,
    /// Tangent-space normal texture.
    pub normal_texture: GltfTextureInfo,
    /// Occlusion (R) texture.
    pub occlusion_texture: GltfTextureInfo,
    /// Emissive texture (sRGB).
    pub emissive_texture: GltfTextureInfo,
    /// `KHR_materials_ior` (1.5 when absent; values below 1 read as 1).
    pub ior: f32,
    /// `KHR_materials_specular` strength (1 when absent).
    pub specular_factor: f32,
    /// `KHR_materials_transmission` factor (0 when absent).
    pub transmission_factor: f32,
    /// `KHR_materials_clearcoat` intensity (0: no coat).
    pub clearcoat_factor: f32,
    /// `KHR_materials_specular` colour (linear, 1 when absent).
    pub specular_color_factor: [f32; 3],
    /// `KHR_materials_clearcoat` roughness.
    pub clearcoat_roughness_factor: f32,
    /// `KHR_materials_sheen` colour (linear; black: no sheen).
    pub sheen_color_factor: [f32; 3],
    /// `KHR_materials_sheen` roughness.
    pub sheen_roughness_factor: f32,
    /// Scale of the clearcoat normal texture.
    pub clearcoat_normal_scale: f32,
    /// `KHR_materials_iridescence` intensity (0: no film).
    pub iridescence_factor: f32,
    /// Index of refraction of the film.
    pub iridescence_ior: f32,
    /// Film thickness (nm) where the thickness texture reads 0.
    pub iridescence_thickness_min: f32,
    /// Film thickness (nm) where the thickness texture reads 1 (or without a texture).
    pub iridescence_thickness_max: f32,
    /// `KHR_materials_anisotropy` strength (0: isotropic).
    pub anisotropy_strength: f32,
    /// Rotation of the anisotropy direction from the tangent, radians (counter-clockwise).
    pub anisotropy_rotation: f32,
    /// `KHR_materials_dispersion`: 20 / Abbe number (0: none; acts through a volume).
    pub dispersion: f32,
    /// Specular strength (A).
    pub specular_texture: GltfTextureInfo,
    /// Specular colour (sRGB RGB).
    pub specular_color_texture: GltfTextureInfo,
    /// Transmission (R).
    pub transmission_texture: GltfTextureInfo,
    /// Clearcoat intensity (R).
    pub clearcoat_texture: GltfTextureInfo,
    /// Clearcoat roughness (G).
    pub clearcoat_roughness_texture: GltfTextureInfo,
    /// Clearcoat tangent-space normal.
    pub clearcoat_normal_texture: GltfTextureInfo,
    /// Sheen colour (sRGB RGB).
    pub sheen_color_texture: GltfTextureInfo,
    /// Sheen roughness (A).
    pub sheen_roughness_texture: GltfTextureInfo,
    /// Iridescence intensity (R).
    pub iridescence_texture: GltfTextureInfo,
    /// Iridescence thickness (G).
    pub iridescence_thickness_texture: GltfTextureInfo,
    /// Anisotropy direction (RG, tangent space) and strength (B).
    pub anisotropy_texture: GltfTextureInfo,
    /// `KHR_materials_volume`: the colour white light turns into after `attenuation_distance`.
    pub attenuation_color: [f32; 3],
    /// Distance (world units) for `attenuation_color`; 0 stands for infinity (no absorption).
    pub attenuation_distance: f32,
    /// Thickness of the volume (its mesh's units); 0: thin-walled.
    pub thickness_factor: f32,
    /// Keeps the texture slot below on a 16-byte boundary.
    pub _pad2: [f32; 3],
    /// Thickness (G).
    pub thickness_texture: GltfTextureInfo,
    /// `KHR_materials_diffuse_transmission`: colour of the transmitted light.
    pub diffuse_transmission_color_factor: [f32; 3],
    /// Share of the diffuse lobe transmitted (0: none).
    pub diffuse_transmission_factor: f32,
    /// Diffuse transmission share (A).
    pub diffuse_transmission_texture: GltfTextureInfo,
    /// Diffuse transmission colour (sRGB RGB).
    pub diffuse_transmission_color_texture: GltfTextureInfo,
}

const _: () = assert!(size_of::<GltfMaterial>() == 800);
const _: () = assert!(offset_of!(GltfMaterial, attenuation_color) == 656);
const _: () = assert!(offset_of!(GltfMaterial, specular_color_factor) == 240);
const _: () = assert!(offset_of!(GltfMaterial, clearcoat_normal_scale) == 272);
const _: () = assert!(offset_of!(GltfMaterial, specular_texture) == 304);
const _: () = assert!(offset_of!(GltfMaterial, emissive_strength) == 28);
const _: () = assert!(offset_of!(GltfMaterial, alpha_mode) == 52);
const _: () = assert!(offset_of!(GltfMaterial, base_color_texture) == 64);
const _: () = assert!(offset_of!(GltfMaterial, emissive_texture) == 192);

impl Default for GltfMaterial {
    /// glTF's default material: white, fully metallic and rough, opaque, single-sided.
    fn default() -> Self {
        Self {
            base_color_factor: [1.0; 4],
            emissive_factor: [0.0; 3],
            emissive_strength: 1.0,
            metallic_factor: 1.0,
            roughness_factor: 1.0,
            normal_scale: 1.0,
            occlusion_strength: 1.0,
            alpha_cutoff: 0.5,
            alpha_mode: alpha_mode::OPAQUE,
            double_sided: 0,
            flags: 0,
            base_color_texture: GltfTextureInfo::NONE,
            metallic_roughness_texture: GltfTextureInfo::NONE,
            normal_texture: GltfTextureInfo::NONE,
            occlusion_texture: GltfTextureInfo::NONE,
            emissive_texture: GltfTextureInfo::NONE,
            ior: 1.5,
            specular_factor: 1.0,
            transmission_factor: 0.0,
            clearcoat_factor: 0.0,
            specular_color_factor: [1.0; 3],
            clearcoat_roughness_factor: 0.0,
            sheen_color_factor: [0.0; 3],
            sheen_roughness_factor: 0.0,
            clearcoat_normal_scale: 1.0,
            iridescence_factor: 0.0,
            iridescence_ior: 1.3,
            iridescence_thickness_min: 100.0,
            iridescence_thickness_max: 400.0,
            anisotropy_strength: 0.0,
            anisotropy_rotation: 0.0,
            dispersion: 0.0,
            specular_texture: GltfTextureInfo::NONE,
            specular_color_texture: GltfTextureInfo::NONE,
            transmission_texture: GltfTextureInfo::NONE,
            clearcoat_texture: GltfTextureInfo::NONE,
            clearcoat_roughness_texture: GltfTextureInfo::NONE,
            clearcoat_normal_texture: GltfTextureInfo::NONE,
            sheen_color_texture: GltfTextureInfo::NONE,
            sheen_roughness_texture: GltfTextureInfo::NONE,
            iridescence_texture: GltfTextureInfo::NONE,
            iridescence_thickness_texture: GltfTextureInfo::NONE,
            anisotropy_texture: GltfTextureInfo::NONE,
            attenuation_color: [1.0; 3],
            attenuation_distance: 0.0,
            thickness_factor: 0.0,
            _pad2: [0.0; 3],
            thickness_texture: GltfTextureInfo::NONE,
            diffuse_transmission_color_factor: [1.0; 3],
            diffuse_transmission_factor: 0.0,
            diffuse_transmission_texture: GltfTextureInfo::NONE,
            diffuse_transmission_color_texture: GltfTextureInfo::NONE,
        }
    }
}

/// Light types as stored in [`GltfLight::light_type`].
pub mod light_type {
    /// Directional.
    pub const DIRECTIONAL: i32 = 0;
    /// Point.
    pub const POINT: i32 = 1;
    /// Spot.
    pub const SPOT: i32 = 2;
}

/// A placed `KHR_lights_punctual` light.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GltfLight {
    /// World position.
    pub position: [f32; 3],
    /// Intensity (candela for point/spot, lux for directional).
    pub intensity: f32,
    /// World direction the light points to (its node's -Z), normalised.
    pub direction: [f32; 3],
    /// Range; 0 means infinite.
    pub range: f32,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// See [`light_type`].
    pub light_type: i32,
    /// Spot inner cone angle (radians).
    pub inner_cone_angle: f32,
    /// Spot outer cone angle (radians).
    pub outer_cone_angle: f32,
    /// 1 when the light's node is visible.
    pub visible: i32,
    /// Rounds the struct to 16 bytes.
    pub _pad: i32,
}

const _: () = assert!(size_of::<GltfLight>() == 64);
const _: () = assert!(offset_of!(GltfLight, direction) == 16);
const _: () = assert!(offset_of!(GltfLight, color) == 32);
const _: () = assert!(offset_of!(GltfLight, inner_cone_angle) == 48);

/// Topologies as stored in [`GltfRenderPrimitive::topology`].
pub mod topology {
    /// Points.
    pub const POINTS: u32 = 0;
    /// Line list.
    pub const LINES: u32 = 1;
    /// Triangle list.
    pub const TRIANGLES: u32 = 2;
}

/// [`GltfRenderPrimitive::flags`] bit: the primitive has a BLAS.
pub const PRIM_HAS_BLAS: u32 = 1;

/// Where one render primitive's vertex and index data live (device addresses).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GltfRenderPrimitive {
    /// `vec3` positions (12-byte stride).
    pub positions: u64,
    /// `vec3` normals, 0 when absent.
    pub normals: u64,
    /// `vec4` tangents, 0 when absent.
    pub tangents: u64,
    /// `vec2` UV0, 0 when absent.
    pub uv0: u64,
    /// `vec2` UV1, 0 when absent.
    pub uv1: u64,
    /// `vec4` COLOR_0, 0 when absent.
    pub colors: u64,
    /// `u32` indices.
    pub indices: u64,
    /// Vertex count.
    pub vertex_count: u32,
    /// Index count.
    pub index_count: u32,
    /// See [`topology`].
    pub topology: u32,
    /// See [`PRIM_HAS_BLAS`].
    pub flags: u32,
}

const _: () = assert!(size_of::<GltfRenderPrimitive>() == 72);
const _: () = assert!(offset_of!(GltfRenderPrimitive, indices) == 48);
const _: () = assert!(offset_of!(GltfRenderPrimitive, vertex_count) == 56);
const _: () = assert!(offset_of!(GltfRenderPrimitive, flags) == 68);

/// Device addresses and counts of the scene's arrays.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GltfSceneTable {
    /// `GltfRenderNode[renderNodeCount]`.
    pub render_nodes: u64,
    /// `GltfMaterial[materialCount + 1]` (the last is the default material).
    pub materials: u64,
    /// `GltfLight[lightCount]`.
    pub lights: u64,
    /// `GltfRenderPrimitive[primitiveCount]`.
    pub primitives: u64,
    /// Render nodes.
    pub render_node_count: u32,
    /// Materials of the file (without the default one).
    pub material_count: u32,
    /// Lights.
    pub light_count: u32,
    /// Render primitives.
    pub primitive_count: u32,
    /// The sheen lobe's albedo table (`float[SHEEN_ALBEDO_SIZE²]`, [`crate::sheen`]), stored
    /// after the table in the same buffer.
    pub sheen_albedo: u64,
    /// Keeps the table a multiple of 16 bytes (std140 and std430 agree).
    pub _pad: [u32; 2],
}

const _: () = assert!(size_of::<GltfSceneTable>() == 64);
/// Where the constant tables start in the scene-table buffer.
pub const SCENE_TABLE_CONSTANTS_OFFSET: u64 = size_of::<GltfSceneTable>() as u64;
const _: () = assert!(offset_of!(GltfSceneTable, render_node_count) == 32);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singular_world_has_zero_inverse() {
        let mut rn: RenderNode = Zeroable::zeroed();
        rn.material = lucent_scene::flatten::NONE;
        let g = GltfRenderNode::from_render_node(&rn);
        assert_eq!(g.world_to_object, [0.0; 16]);
        assert_eq!(g.material_id, NO_MATERIAL);
        rn.world = Affine::IDENTITY;
        let g = GltfRenderNode::from_render_node(&rn);
        assert_eq!(g.world_to_object, Mat4::IDENTITY.to_cols_array());
    }
}
