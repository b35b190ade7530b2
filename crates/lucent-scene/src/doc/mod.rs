//! Lucent's glTF 2.0 document: serde types that mirror the specification's schema.
//!
//! Every optional property is an `Option` (or an array that is absent when empty), so
//! nothing the file did not say is written back; numbers are `f64`, as JSON reads them;
//! `extensions`, `extras` and properties the schema does not name are kept verbatim as
//! JSON values. Extensions Lucent understands are decoded from those values where they are
//! used ([`crate::extensions`]). Methods give the specification's defaults.

mod animation;
mod buffers;
mod index;
pub mod material;
mod mesh;
mod node;
pub mod number;

pub use animation::{Animation, AnimationSampler, Channel, Interpolation, Target, TargetPath};
pub use buffers::{
    Accessor, AccessorType, Buffer, BufferView, ComponentType, Sparse, SparseIndices, SparseValues,
};
pub use index::Index;
pub use material::{
    AlphaMode, Image, Material, PbrMetallicRoughness, Sampler, Texture, TextureInfo,
};
pub use mesh::{Attributes, Mesh, Mode, Primitive};
pub use node::{Camera, CameraType, Node, Orthographic, Perspective, Skin};

use serde::{Deserialize, Serialize};
pub use serde_json::{Map, Value};

/// An `extensions` object: extension name → its JSON payload.
pub type Extensions = Map<String, Value>;

fn is_empty<T>(v: &[T]) -> bool {
    v.is_empty()
}

/// The root of a glTF document.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Root {
    #[serde(default, skip_serializing_if = "is_empty")]
    pub extensions_used: Vec<String>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub extensions_required: Vec<String>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub accessors: Vec<Accessor>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub animations: Vec<Animation>,
    pub asset: Asset,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub buffers: Vec<Buffer>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub buffer_views: Vec<BufferView>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub cameras: Vec<Camera>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub images: Vec<Image>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub materials: Vec<Material>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub meshes: Vec<Mesh>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub nodes: Vec<Node>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub samplers: Vec<Sampler>,
    pub scene: Option<Index<Scene>>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub scenes: Vec<Scene>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub skins: Vec<Skin>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub textures: Vec<Texture>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    /// Properties the schema does not name, kept as they were.
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// `asset`: the glTF version and who wrote the file.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Asset {
    pub copyright: Option<String>,
    pub generator: Option<String>,
    pub version: String,
    pub min_version: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl Default for Asset {
    fn default() -> Self {
        Asset {
            copyright: None,
            generator: None,
            version: "2.0".into(),
            min_version: None,
            extensions: None,
            extras: None,
            unknown: Map::new(),
        }
    }
}

/// A scene: the root nodes of one hierarchy. `nodes` is optional in glTF (an empty scene).
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    #[serde(default, skip_serializing_if = "is_empty")]
    pub nodes: Vec<Index<Node>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// Reads a property that is present, whatever its value: `"extras": null` stays `null`
/// instead of becoming absent.
pub(crate) fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Value>, D::Error> {
    Value::deserialize(d).map(Some)
}

/// The payload of extension `name` in an `extensions` object, if present.
pub fn extension<'a>(extensions: &'a Option<Extensions>, name: &str) -> Option<&'a Value> {
    extensions.as_ref()?.get(name)
}

/// The payload of extension `name`, created as `{}` when absent (or not an object).
pub fn extension_mut<'a>(
    extensions: &'a mut Option<Extensions>,
    name: &str,
) -> &'a mut Map<String, Value> {
    let entry = extensions
        .get_or_insert_with(Map::new)
        .entry(name.to_owned())
        .or_insert_with(|| Value::Object(Map::new()));
    if !entry.is_object() {
        *entry = Value::Object(Map::new());
    }
    entry.as_object_mut().expect("just made an object")
}

/// Removes extension `name`; drops the `extensions` object when it becomes empty.
pub fn remove_extension(extensions: &mut Option<Extensions>, name: &str) -> Option<Value> {
    let map = extensions.as_mut()?;
    let removed = map.shift_remove(name);
    if map.is_empty() {
        *extensions = None;
    }
    removed
}

/// JSON equality by value: numbers compare as numbers (`1` equals `1.0`), objects ignore
/// key order. This is the equality a saved document keeps with the one that was read.
pub fn same_json(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            match (x.as_u64(), y.as_u64(), x.as_i64(), y.as_i64()) {
                (Some(p), Some(q), _, _) => p == q,
                (_, _, Some(p), Some(q)) => p == q,
                _ => x.as_f64() == y.as_f64(),
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_json(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_json(v, w)))
        }
        _ => a == b,
    }
}

#[cfg(test)]
mod tests;
