//! Extensions the scene crate understands, and typed views of the untyped ones that
//! `gltf-json` keeps in `extensions.others` maps.

use gltf::json;
use serde::Deserialize;

/// Extensions a file may list in `extensionsRequired` and still be loaded. Material
/// extensions beyond the metallic-roughness core degrade gracefully in the renderers and
/// are always preserved on save.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_lights_punctual",
    "KHR_node_visibility",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "EXT_mesh_gpu_instancing",
];

pub const EXT_MESH_GPU_INSTANCING: &str = "EXT_mesh_gpu_instancing";
pub const KHR_NODE_VISIBILITY: &str = "KHR_node_visibility";

/// `EXT_mesh_gpu_instancing` on a node: accessors of per-instance TRS.
#[derive(Debug, Clone, Deserialize, PartialEq, Eq)]
pub struct GpuInstancing {
    #[serde(default)]
    pub attributes: GpuInstancingAttributes,
}

#[derive(Debug, Clone, Default, Deserialize, PartialEq, Eq)]
pub struct GpuInstancingAttributes {
    #[serde(rename = "TRANSLATION")]
    pub translation: Option<u32>,
    #[serde(rename = "ROTATION")]
    pub rotation: Option<u32>,
    #[serde(rename = "SCALE")]
    pub scale: Option<u32>,
}

/// The node's `EXT_mesh_gpu_instancing` extension, if present and well formed.
#[inline]
pub fn gpu_instancing(node: &json::Node) -> Option<Result<GpuInstancing, serde_json::Error>> {
    let value = node
        .extensions
        .as_ref()?
        .others
        .get(EXT_MESH_GPU_INSTANCING)?;
    Some(GpuInstancing::deserialize(value))
}

/// `KHR_node_visibility`: the node's own `visible` flag (default true).
#[inline]
pub fn node_visible(node: &json::Node) -> bool {
    node.extensions
        .as_ref()
        .and_then(|e| e.others.get(KHR_NODE_VISIBILITY))
        .and_then(|v| v.get("visible"))
        .and_then(|v| v.as_bool())
        .unwrap_or(true)
}

/// Sets `KHR_node_visibility.visible` on a node, keeping any other fields of the extension.
pub fn set_node_visible(node: &mut json::Node, visible: bool) {
    let ext = node.extensions.get_or_insert_with(Default::default);
    let entry = ext
        .others
        .entry(KHR_NODE_VISIBILITY.to_owned())
        .or_insert_with(|| serde_json::Value::Object(Default::default()));
    if let serde_json::Value::Object(map) = entry {
        map.insert("visible".to_owned(), serde_json::Value::Bool(visible));
    } else {
        *entry = serde_json::json!({ "visible": visible });
    }
}

/// The light a node carries through `KHR_lights_punctual`.
#[inline]
pub fn node_light(node: &json::Node) -> Option<usize> {
    node.extensions
        .as_ref()?
        .khr_lights_punctual
        .as_ref()
        .map(|l| l.light.value())
}
