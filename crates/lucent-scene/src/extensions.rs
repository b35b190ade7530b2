//! The extensions Lucent understands, decoded from the JSON payloads the document keeps
//! verbatim. Each extension's shape is defined here once; everything else asks these
//! functions. Validation ([`crate::validate`]) decodes every payload once at load, so a
//! payload that reaches a renderer is known to be well formed.

use serde::de::DeserializeOwned;
use serde::Deserialize;

use crate::doc::{self, Extensions, Material, Node, Primitive, Root, TextureInfo, Value};

/// Extensions a file may list in `extensionsRequired` and still be loaded: those Lucent
/// decodes and both renderers render. Any other extension is kept verbatim on
/// save and, when only used, ignored; when required, the file is refused, because accepting
/// it would present a wrong picture as a right one.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    KHR_TEXTURE_TRANSFORM,
    KHR_LIGHTS_PUNCTUAL,
    KHR_NODE_VISIBILITY,
    KHR_MATERIALS_EMISSIVE_STRENGTH,
    KHR_MATERIALS_IOR,
    KHR_MATERIALS_SPECULAR,
    KHR_MATERIALS_TRANSMISSION,
    KHR_MATERIALS_UNLIT,
    KHR_MATERIALS_VARIANTS,
    KHR_MATERIALS_CLEARCOAT,
    KHR_MATERIALS_SHEEN,
    KHR_MATERIALS_IRIDESCENCE,
    KHR_MATERIALS_ANISOTROPY,
    KHR_MATERIALS_VOLUME,
    KHR_MATERIALS_DISPERSION,
    KHR_MATERIALS_DIFFUSE_TRANSMISSION,
    KHR_MATERIALS_PBR_SPECULAR_GLOSSINESS,
    EXT_MESH_GPU_INSTANCING,
    crate::codecs::webp::EXT_TEXTURE_WEBP,
    crate::codecs::basisu::KHR_TEXTURE_BASISU,
    crate::codecs::meshopt::EXT_MESHOPT_COMPRESSION,
    crate::codecs::draco::KHR_DRACO_MESH_COMPRESSION,
];

pub const EXT_MESH_GPU_INSTANCING: &str = "EXT_mesh_gpu_instancing";
pub const KHR_NODE_VISIBILITY: &str = "KHR_node_visibility";
pub const KHR_LIGHTS_PUNCTUAL: &str = "KHR_lights_punctual";
pub const KHR_MATERIALS_VARIANTS: &str = "KHR_materials_variants";
pub const KHR_TEXTURE_TRANSFORM: &str = "KHR_texture_transform";
pub const KHR_ANIMATION_POINTER: &str = "KHR_animation_pointer";
pub const KHR_MATERIALS_EMISSIVE_STRENGTH: &str = "KHR_materials_emissive_strength";
pub const KHR_MATERIALS_IOR: &str = "KHR_materials_ior";
pub const KHR_MATERIALS_TRANSMISSION: &str = "KHR_materials_transmission";
pub const KHR_MATERIALS_UNLIT: &str = "KHR_materials_unlit";
pub const KHR_MATERIALS_VOLUME: &str = "KHR_materials_volume";
pub const KHR_MATERIALS_DISPERSION: &str = "KHR_materials_dispersion";
pub const KHR_MATERIALS_DIFFUSE_TRANSMISSION: &str = "KHR_materials_diffuse_transmission";
pub const KHR_MATERIALS_SPECULAR: &str = "KHR_materials_specular";
pub const KHR_MATERIALS_CLEARCOAT: &str = "KHR_materials_clearcoat";
pub const KHR_MATERIALS_SHEEN: &str = "KHR_materials_sheen";
pub const KHR_MATERIALS_IRIDESCENCE: &str = "KHR_materials_iridescence";
pub const KHR_MATERIALS_ANISOTROPY: &str = "KHR_materials_anisotropy";
pub const KHR_MATERIALS_PBR_SPECULAR_GLOSSINESS: &str = "KHR_materials_pbrSpecularGlossiness";

/// Decodes extension `name` of an `extensions` object: `None` when absent, `Some(Err)`
/// when present but malformed.
pub fn decode<T: DeserializeOwned>(
    extensions: &Option<Extensions>,
    name: &str,
) -> Option<Result<T, serde_json::Error>> {
    doc::extension(extensions, name).map(|v| T::deserialize(v))
}

/// Like [`decode`], for payloads validation has already checked: malformed reads as absent.
fn decoded<T: DeserializeOwned>(extensions: &Option<Extensions>, name: &str) -> Option<T> {
    decode(extensions, name).and_then(Result::ok)
}

// --- EXT_mesh_gpu_instancing -------------------------------------------------------------

/// `EXT_mesh_gpu_instancing` on a node: accessors of per-instance TRS.
#[derive(Debug, Clone, Deserialize, PartialEq, Eq)]
pub struct GpuInstancing {
    #[serde(default)]
    pub attributes: GpuInstancingAttributes,
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq, Eq)]
pub struct GpuInstancingAttributes {
    #[serde(
        rename = "TRANSLATION",
        default,
        deserialize_with = "doc::number::opt_u32"
    )]
    pub translation: Option<u32>,
    #[serde(
        rename = "ROTATION",
        default,
        deserialize_with = "doc::number::opt_u32"
    )]
    pub rotation: Option<u32>,
    #[serde(rename = "SCALE", default, deserialize_with = "doc::number::opt_u32")]
    pub scale: Option<u32>,
}

/// The node's `EXT_mesh_gpu_instancing` extension, if present (and whether well formed).
#[inline]
pub fn gpu_instancing(node: &Node) -> Option<Result<GpuInstancing, serde_json::Error>> {
    decode(&node.extensions, EXT_MESH_GPU_INSTANCING)
}

// --- KHR_node_visibility -----------------------------------------------------------------

/// `KHR_node_visibility`: the node's own `visible` flag (default true).
#[inline]
pub fn node_visible(node: &Node) -> bool {
    doc::extension(&node.extensions, KHR_NODE_VISIBILITY)
        .and_then(|v| v.get("visible"))
        .and_then(Value::as_bool)
        .unwrap_or(true)
}

/// Sets `KHR_node_visibility.visible` on a node, keeping any other fields of the extension.
pub fn set_node_visible(node: &mut Node, visible: bool) {
    doc::extension_mut(&mut node.extensions, KHR_NODE_VISIBILITY)
        .insert("visible".to_owned(), Value::Bool(visible));
}

// --- KHR_lights_punctual -----------------------------------------------------------------

/// The kind of a punctual light. A type the extension does not define (allowed by its
/// schema) is `Other`: such a light is kept in the file and emits nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightType {
    Directional,
    #[default]
    Point,
    Spot,
    #[serde(other)]
    Other,
}

/// One `KHR_lights_punctual` light definition.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct Light {
    pub name: Option<String>,
    #[serde(rename = "type")]
    pub type_: LightType,
    pub color: Option<[f64; 3]>,
    pub intensity: Option<f64>,
    pub range: Option<f64>,
    pub spot: Option<Spot>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Spot {
    pub inner_cone_angle: Option<f64>,
    pub outer_cone_angle: Option<f64>,
}

impl Light {
    pub fn color(&self) -> [f64; 3] {
        self.color.unwrap_or([1.0; 3])
    }
    pub fn intensity(&self) -> f64 {
        self.intensity.unwrap_or(1.0)
    }
    /// Inner and outer cone angles of a spot light (defaults 0 and π/4).
    pub fn cone(&self) -> (f64, f64) {
        let s = self.spot.clone().unwrap_or_default();
        (
            s.inner_cone_angle.unwrap_or(0.0),
            s.outer_cone_angle.unwrap_or(std::f64::consts::FRAC_PI_4),
        )
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
struct LightsRoot {
    lights: Vec<Light>,
}

/// The document's light definitions (empty without the extension), or what is wrong with
/// them: malformed JSON, a spot light without `spot`, cone angles out of order.
pub fn decode_lights(root: &Root) -> Result<Vec<Light>, String> {
    let lights = decode::<LightsRoot>(&root.extensions, KHR_LIGHTS_PUNCTUAL)
        .transpose()
        .map_err(|e| e.to_string())?
        .map(|l| l.lights)
        .unwrap_or_default();
    for (i, l) in lights.iter().enumerate() {
        if l.type_ == LightType::Spot && l.spot.is_none() {
            return Err(format!("light {i}: a spot light without spot"));
        }
        let (inner, outer) = l.cone();
        if l.spot.is_some()
            && !(0.0 <= inner && inner < outer && outer <= std::f64::consts::FRAC_PI_2)
        {
            return Err(format!(
                "light {i}: cone angles {inner} and {outer} are not 0 <= inner < outer <= pi/2"
            ));
        }
    }
    Ok(lights)
}

/// The document's light definitions (validated at load).
pub fn lights(root: &Root) -> Vec<Light> {
    decode_lights(root).unwrap_or_default()
}

/// The number of light definitions, without decoding them.
pub fn light_count(root: &Root) -> usize {
    doc::extension(&root.extensions, KHR_LIGHTS_PUNCTUAL)
        .and_then(|v| v.get("lights"))
        .and_then(Value::as_array)
        .map_or(0, Vec::len)
}

/// The raw JSON of light definition `index`, for change detection and copies.
pub fn light_json(root: &Root, index: usize) -> Option<&Value> {
    doc::extension(&root.extensions, KHR_LIGHTS_PUNCTUAL)?
        .get("lights")?
        .as_array()?
        .get(index)
}

/// The light array itself, created when absent (for edits that append lights).
pub fn lights_json_mut(root: &mut Root) -> &mut Vec<Value> {
    root_array_mut(root, KHR_LIGHTS_PUNCTUAL, "lights")
}

/// The array `key` of root extension `name`, both created when absent.
fn root_array_mut<'a>(root: &'a mut Root, name: &str, key: &str) -> &'a mut Vec<Value> {
    let array = doc::extension_mut(&mut root.extensions, name)
        .entry(key.to_owned())
        .or_insert_with(|| Value::Array(Vec::new()));
    if !array.is_array() {
        *array = Value::Array(Vec::new());
    }
    array.as_array_mut().expect("just made an array")
}

/// The light a node carries through `KHR_lights_punctual`, if any.
#[inline]
pub fn node_light(node: &Node) -> Option<usize> {
    doc::extension(&node.extensions, KHR_LIGHTS_PUNCTUAL)?
        .get("light")?
        .as_u64()
        .map(|l| l as usize)
}

/// Points a node's light reference at `light` (or removes it).
pub fn set_node_light(node: &mut Node, light: Option<usize>) {
    match light {
        Some(l) => {
            doc::extension_mut(&mut node.extensions, KHR_LIGHTS_PUNCTUAL)
                .insert("light".to_owned(), Value::from(l));
        }
        None => {
            doc::remove_extension(&mut node.extensions, KHR_LIGHTS_PUNCTUAL);
        }
    }
}

// --- KHR_materials_variants --------------------------------------------------------------

#[derive(Debug, Clone, Deserialize)]
struct VariantsRoot {
    variants: Vec<VariantName>,
}

#[derive(Debug, Clone, Deserialize)]
struct VariantName {
    #[allow(dead_code)] // decoded to check its type; read through `variant_names`
    name: String,
}

/// Checks the document's variant list: present with `variants`, each named.
pub fn decode_variants(root: &Root) -> Result<usize, String> {
    decode::<VariantsRoot>(&root.extensions, KHR_MATERIALS_VARIANTS)
        .transpose()
        .map(|v| v.map_or(0, |v| v.variants.len()))
        .map_err(|e| e.to_string())
}

/// The document's variant names, in order.
pub fn variant_names(root: &Root) -> Vec<Option<String>> {
    doc::extension(&root.extensions, KHR_MATERIALS_VARIANTS)
        .and_then(|v| v.get("variants"))
        .and_then(Value::as_array)
        .map(|vs| {
            vs.iter()
                .map(|v| v.get("name").and_then(Value::as_str).map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

/// The variant array itself, created when absent.
pub fn variants_json_mut(root: &mut Root) -> &mut Vec<Value> {
    root_array_mut(root, KHR_MATERIALS_VARIANTS, "variants")
}

/// One mapping of a primitive: under these variants, use this material.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct VariantMapping {
    #[serde(deserialize_with = "doc::number::u32")]
    pub material: u32,
    pub variants: Vec<doc::Index<()>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
struct PrimitiveVariants {
    #[serde(default)]
    mappings: Vec<VariantMapping>,
}

/// A primitive's variant mappings, and whether they are well formed.
pub fn decode_variant_mappings(prim: &Primitive) -> Result<Vec<VariantMapping>, serde_json::Error> {
    Ok(
        decode::<PrimitiveVariants>(&prim.extensions, KHR_MATERIALS_VARIANTS)
            .transpose()?
            .map(|p| p.mappings)
            .unwrap_or_default(),
    )
}

/// The material a primitive uses under `variant`, if one of its mappings names it.
pub fn variant_material(prim: &Primitive, variant: usize) -> Option<u32> {
    decode_variant_mappings(prim)
        .ok()?
        .into_iter()
        .find(|m| m.variants.iter().any(|v| v.value() == variant))
        .map(|m| m.material)
}

/// The mapping objects of a primitive, for edits that renumber materials.
pub fn variant_mappings_json_mut(prim: &mut Primitive) -> Option<&mut Vec<Value>> {
    prim.extensions
        .as_mut()?
        .get_mut(KHR_MATERIALS_VARIANTS)?
        .get_mut("mappings")?
        .as_array_mut()
}

// --- KHR_texture_transform ---------------------------------------------------------------

/// `KHR_texture_transform` of a texture reference.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TextureTransform {
    pub offset: Option<[f64; 2]>,
    pub rotation: Option<f64>,
    pub scale: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "doc::number::opt_u32")]
    pub tex_coord: Option<u32>,
}

pub fn texture_transform(info: &TextureInfo) -> Option<TextureTransform> {
    decoded(&info.extensions, KHR_TEXTURE_TRANSFORM)
}

/// The UV set a texture reference samples: the transform's `texCoord` overrides the
/// reference's own.
pub fn effective_tex_coord(info: &TextureInfo) -> u32 {
    texture_transform(info)
        .and_then(|t| t.tex_coord)
        .unwrap_or_else(|| info.tex_coord())
}

/// The UV set that parametrises a material's tangent frame (`None` when nothing needs one):
/// its normal texture's, else its clearcoat normal texture's, else — for anisotropy — its
/// anisotropy texture's or set 0. Generated tangents are derived from it.
pub fn normal_uv_set(m: &Material) -> Option<u32> {
    if let Some(t) = &m.normal_texture {
        return Some(effective_tex_coord(t));
    }
    let coat = decoded::<Clearcoat>(&m.extensions, KHR_MATERIALS_CLEARCOAT)
        .and_then(|c| c.clearcoat_normal_texture);
    if let Some(t) = &coat {
        return Some(effective_tex_coord(t));
    }
    decoded::<Anisotropy>(&m.extensions, KHR_MATERIALS_ANISOTROPY)
        .map(|a| a.anisotropy_texture.as_ref().map_or(0, effective_tex_coord))
}

// --- Material extensions the renderers read ----------------------------------------------

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Transmission {
    pub transmission_factor: Option<f64>,
    pub transmission_texture: Option<TextureInfo>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Volume {
    pub thickness_factor: Option<f64>,
    pub thickness_texture: Option<TextureInfo>,
    pub attenuation_distance: Option<f64>,
    pub attenuation_color: Option<[f64; 3]>,
}

/// `KHR_materials_specular`: scales the dielectric Fresnel (strength from the texture's A
/// channel, colour from its sRGB RGB).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Specular {
    pub specular_factor: Option<f64>,
    pub specular_texture: Option<TextureInfo>,
    pub specular_color_factor: Option<[f64; 3]>,
    pub specular_color_texture: Option<TextureInfo>,
}

/// `KHR_materials_clearcoat`: a dielectric coat (ior 1.5) over the base, with its own
/// roughness and normal map. Intensity from the texture's R, roughness from its G.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Clearcoat {
    pub clearcoat_factor: Option<f64>,
    pub clearcoat_texture: Option<TextureInfo>,
    pub clearcoat_roughness_factor: Option<f64>,
    pub clearcoat_roughness_texture: Option<TextureInfo>,
    pub clearcoat_normal_texture: Option<TextureInfo>,
}

/// `KHR_materials_sheen`: a Charlie-distribution sheen over the base (colour sRGB RGB,
/// roughness from the texture's A).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Sheen {
    pub sheen_color_factor: Option<[f64; 3]>,
    pub sheen_color_texture: Option<TextureInfo>,
    pub sheen_roughness_factor: Option<f64>,
    pub sheen_roughness_texture: Option<TextureInfo>,
}

/// `KHR_materials_iridescence`: a thin film (thickness in nanometres) on the base's
/// specular reflection. Intensity from the texture's R, thickness from its G.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Iridescence {
    pub iridescence_factor: Option<f64>,
    pub iridescence_texture: Option<TextureInfo>,
    pub iridescence_ior: Option<f64>,
    pub iridescence_thickness_minimum: Option<f64>,
    pub iridescence_thickness_maximum: Option<f64>,
    pub iridescence_thickness_texture: Option<TextureInfo>,
}

/// `KHR_materials_pbrSpecularGlossiness` (archived): diffuse colour, specular F0 colour and
/// glossiness. The renderers convert it exactly into the metallic-roughness model with
/// `KHR_materials_specular` (metallic 0, roughness = 1 - glossiness, F0 = specular); the
/// document keeps it as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SpecularGlossiness {
    pub diffuse_factor: Option<[f64; 4]>,
    pub diffuse_texture: Option<TextureInfo>,
    pub specular_factor: Option<[f64; 3]>,
    pub glossiness_factor: Option<f64>,
    pub specular_glossiness_texture: Option<TextureInfo>,
}

/// `KHR_materials_anisotropy`: GGX stretched along a direction in the tangent plane.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Anisotropy {
    pub anisotropy_strength: Option<f64>,
    pub anisotropy_rotation: Option<f64>,
    pub anisotropy_texture: Option<TextureInfo>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct Ior {
    pub ior: Option<f64>,
}

/// `KHR_materials_diffuse_transmission`: the share of the diffuse lobe that is transmitted
/// (Lambertian, to the other side; texture A) and its colour (texture RGB, sRGB).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct DiffuseTransmission {
    pub diffuse_transmission_factor: Option<f64>,
    pub diffuse_transmission_texture: Option<TextureInfo>,
    pub diffuse_transmission_color_factor: Option<[f64; 3]>,
    pub diffuse_transmission_color_texture: Option<TextureInfo>,
}

/// `KHR_materials_dispersion`: 20 / Abbe number (0: none); it acts through a volume.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct Dispersion {
    pub dispersion: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct EmissiveStrength {
    pub emissive_strength: Option<f64>,
}

/// The material extensions the renderers read, decoded once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MaterialExtensions {
    pub unlit: bool,
    pub transmission: Option<Transmission>,
    pub volume: Option<Volume>,
    pub ior: Option<f64>,
    pub emissive_strength: Option<f64>,
    pub specular: Option<Specular>,
    pub clearcoat: Option<Clearcoat>,
    pub sheen: Option<Sheen>,
    pub iridescence: Option<Iridescence>,
    pub anisotropy: Option<Anisotropy>,
    pub dispersion: Option<f64>,
    pub diffuse_transmission: Option<DiffuseTransmission>,
    pub specular_glossiness: Option<SpecularGlossiness>,
}

/// Decodes the material extensions the renderers read; an error names the malformed one.
pub fn decode_material_extensions(m: &Material) -> Result<MaterialExtensions, String> {
    fn get<T: DeserializeOwned>(m: &Material, name: &str) -> Result<Option<T>, String> {
        decode(&m.extensions, name)
            .transpose()
            .map_err(|e| format!("malformed {name}: {e}"))
    }
    let emissive_strength = get::<EmissiveStrength>(m, KHR_MATERIALS_EMISSIVE_STRENGTH)?
        .and_then(|e| e.emissive_strength);
    if emissive_strength.is_some_and(|s| s < 0.0) {
        return Err(format!(
            "{KHR_MATERIALS_EMISSIVE_STRENGTH}: emissiveStrength is negative"
        ));
    }
    Ok(MaterialExtensions {
        unlit: doc::extension(&m.extensions, KHR_MATERIALS_UNLIT).is_some(),
        transmission: get(m, KHR_MATERIALS_TRANSMISSION)?,
        volume: get(m, KHR_MATERIALS_VOLUME)?,
        ior: get::<Ior>(m, KHR_MATERIALS_IOR)?.and_then(|i| i.ior),
        emissive_strength,
        specular: get(m, KHR_MATERIALS_SPECULAR)?,
        clearcoat: get(m, KHR_MATERIALS_CLEARCOAT)?,
        sheen: get(m, KHR_MATERIALS_SHEEN)?,
        iridescence: get(m, KHR_MATERIALS_IRIDESCENCE)?,
        anisotropy: get(m, KHR_MATERIALS_ANISOTROPY)?,
        dispersion: get::<Dispersion>(m, KHR_MATERIALS_DISPERSION)?.and_then(|d| d.dispersion),
        diffuse_transmission: get(m, KHR_MATERIALS_DIFFUSE_TRANSMISSION)?,
        specular_glossiness: get(m, KHR_MATERIALS_PBR_SPECULAR_GLOSSINESS)?,
    })
}

/// The material extensions of a validated material.
pub fn material_extensions(m: &Material) -> MaterialExtensions {
    decode_material_extensions(m).unwrap_or_default()
}

/// Every texture reference of a material: the core slots and those inside the extensions
/// Lucent reads, with a name for messages.
pub fn material_textures(m: &Material) -> Vec<(String, TextureInfo)> {
    let mut out: Vec<(String, TextureInfo)> = m
        .core_textures()
        .into_iter()
        .filter_map(|(name, t)| Some((name.to_owned(), t?.clone())))
        .collect();
    for (ext, payload) in m.extensions.iter().flatten() {
        let Value::Object(fields) = payload else {
            continue;
        };
        for (key, value) in fields {
            if key.ends_with("Texture") {
                if let Ok(info) = TextureInfo::deserialize(value) {
                    out.push((format!("{ext}.{key}"), info));
                }
            }
        }
    }
    out
}
