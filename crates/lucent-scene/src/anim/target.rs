//! What a channel animates: a node property (core targets and `/nodes/N/…` pointers), or a
//! number inside a material, light or camera (`KHR_animation_pointer`). Pointers are parsed
//! by the one parser the editor uses to renumber them (`editor::pointer`).

use crate::doc::{self, Channel, Root, TargetPath, Value};
use crate::editor::pointer::{self, Kind};
use crate::extensions;

/// A node property an animation can drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum NodeProperty {
    Translation,
    Rotation,
    Scale,
    Weights,
    /// `KHR_node_visibility.visible`.
    Visible,
}

impl NodeProperty {
    pub fn name(self) -> &'static str {
        match self {
            NodeProperty::Translation => "translation",
            NodeProperty::Rotation => "rotation",
            NodeProperty::Scale => "scale",
            NodeProperty::Weights => "weights",
            NodeProperty::Visible => "visibility",
        }
    }
}

/// The document objects whose numbers a pointer can drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ObjectKind {
    Material,
    Light,
    Camera,
}

/// A resolved channel target.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    Node {
        node: usize,
        property: NodeProperty,
    },
    /// `path` is the JSON pointer inside the object (`/pbrMetallicRoughness/baseColorFactor`);
    /// `width` the floats it takes, when the property fixes it.
    Object {
        kind: ObjectKind,
        index: usize,
        path: String,
        width: Option<usize>,
    },
}

/// Resolves a channel's target against the document, or says why it cannot be animated.
pub fn resolve(doc: &Root, c: &Channel) -> Result<Target, String> {
    match (c.target.path(), c.target.node) {
        (Some(TargetPath::Pointer), _) => {
            let Some(p) = pointer::channel_pointer(c) else {
                return Err("a pointer channel without a KHR_animation_pointer pointer".into());
            };
            resolve_pointer(doc, p)
        }
        (Some(path), Some(node)) => {
            let property = match path {
                TargetPath::Translation => NodeProperty::Translation,
                TargetPath::Rotation => NodeProperty::Rotation,
                TargetPath::Scale => NodeProperty::Scale,
                _ => NodeProperty::Weights,
            };
            node_target(doc, node.value(), property)
        }
        (Some(_), None) => Err("a channel without a target node".into()),
        (None, _) => Err(format!("path {:?} is not animatable", c.target.path)),
    }
}

fn node_target(doc: &Root, node: usize, property: NodeProperty) -> Result<Target, String> {
    if node >= doc.nodes.len() {
        return Err(format!("node {node} does not exist"));
    }
    Ok(Target::Node { node, property })
}

fn resolve_pointer(doc: &Root, p: &str) -> Result<Target, String> {
    let unsupported = || format!("pointer {p:?} is not supported");
    let (kind, index, rest) = pointer::parse(p).ok_or_else(unsupported)?;
    let kind = match kind {
        Kind::Node => {
            let property = match rest {
                "/translation" => NodeProperty::Translation,
                "/rotation" => NodeProperty::Rotation,
                "/scale" => NodeProperty::Scale,
                "/weights" => NodeProperty::Weights,
                "/extensions/KHR_node_visibility/visible" => NodeProperty::Visible,
                _ => return Err(unsupported()),
            };
            return node_target(doc, index, property);
        }
        Kind::Material => ObjectKind::Material,
        Kind::Light => ObjectKind::Light,
        Kind::Camera => ObjectKind::Camera,
        // Mesh default weights would need every node without its own weights re-posed.
        Kind::Mesh => return Err(unsupported()),
    };
    let (width, has_default) = leaf(kind, rest).ok_or_else(unsupported)?;
    let json = object_json(doc, kind, index)
        .ok_or_else(|| format!("pointer {p:?}: {kind:?} {index} does not exist"))?;
    // The specification: a pointer must name a property that is present, or that has a
    // default and whose enclosing object is present.
    let (parent, key) = rest.rsplit_once('/').unwrap_or(("", rest));
    let Some(Value::Object(enclosing)) = json.pointer(parent) else {
        return Err(format!("pointer {p:?}: {parent:?} is absent"));
    };
    match enclosing.get(key) {
        None if !has_default => Err(format!("pointer {p:?}: the property is absent")),
        Some(v) if !is_numeric(v, width) => Err(format!(
            "pointer {p:?}: the property is not a number or number array"
        )),
        _ => Ok(Target::Object {
            kind,
            index,
            path: rest.to_owned(),
            width,
        }),
    }
}

fn is_numeric(v: &Value, width: Option<usize>) -> bool {
    match v {
        Value::Number(_) => width.is_none_or(|w| w == 1),
        Value::Array(a) => a.iter().all(Value::is_number) && width.is_none_or(|w| w == a.len()),
        _ => false,
    }
}

/// The authored JSON of a material, light or camera (`None` when it does not exist).
pub(crate) fn object_json(doc: &Root, kind: ObjectKind, index: usize) -> Option<Value> {
    match kind {
        ObjectKind::Material => serde_json::to_value(doc.materials.get(index)?).ok(),
        ObjectKind::Camera => serde_json::to_value(doc.cameras.get(index)?).ok(),
        ObjectKind::Light => extensions::light_json(doc, index).cloned(),
    }
}

/// The animatable leaves of each object kind (the glTF Asset Object Model's mutable
/// numbers): floats taken (`None`: any vector up to 4, extension factors) and whether the
/// property has a default.
fn leaf(kind: ObjectKind, rest: &str) -> Option<(Option<usize>, bool)> {
    let fixed = |w: usize, default: bool| Some((Some(w), default));
    match kind {
        ObjectKind::Material => match rest {
            "/pbrMetallicRoughness/baseColorFactor" => fixed(4, true),
            "/pbrMetallicRoughness/metallicFactor"
            | "/pbrMetallicRoughness/roughnessFactor"
            | "/alphaCutoff"
            | "/normalTexture/scale"
            | "/occlusionTexture/strength" => fixed(1, true),
            "/emissiveFactor" => fixed(3, true),
            _ => material_extension_leaf(rest),
        },
        ObjectKind::Light => match rest {
            "/color" => fixed(3, true),
            "/intensity" | "/spot/innerConeAngle" | "/spot/outerConeAngle" => fixed(1, true),
            "/range" => fixed(1, false),
            _ => None,
        },
        ObjectKind::Camera => match rest {
            "/perspective/yfov" | "/perspective/znear" => fixed(1, true),
            "/perspective/zfar" | "/perspective/aspectRatio" => fixed(1, false),
            "/orthographic/xmag"
            | "/orthographic/ymag"
            | "/orthographic/znear"
            | "/orthographic/zfar" => fixed(1, true),
            _ => None,
        },
    }
}

/// Texture transforms of any texture reference, and the numbers of `KHR_materials_*`
/// extensions (`/extensions/KHR_materials_ior/ior`).
fn material_extension_leaf(rest: &str) -> Option<(Option<usize>, bool)> {
    const TRANSFORM: &str = "/extensions/KHR_texture_transform/";
    if let Some((texture, field)) = rest.split_once(TRANSFORM) {
        if !texture.ends_with("Texture") {
            return None;
        }
        return match field {
            "offset" | "scale" => Some((Some(2), true)),
            "rotation" => Some((Some(1), true)),
            _ => None,
        };
    }
    let inner = rest.strip_prefix("/extensions/KHR_materials_")?;
    let (_, field) = inner.split_once('/')?;
    // Texture references and their indices are glTF ids, which are not animatable.
    let numeric = !field.contains('/') && !field.ends_with("Texture");
    numeric.then_some((None, true))
}

/// Material, light and camera targets, with their object's array, for messages.
pub(crate) fn kind_name(kind: ObjectKind) -> &'static str {
    match kind {
        ObjectKind::Material => "material",
        ObjectKind::Light => "light",
        ObjectKind::Camera => "camera",
    }
}

/// The morph-target count of a node's mesh (its first primitive's; glTF requires all
/// primitives of a mesh to have the same count), `None` without a mesh.
pub(crate) fn morph_targets(doc: &Root, node: usize) -> Option<usize> {
    let mesh = doc.nodes.get(node)?.mesh?;
    let mesh: &doc::Mesh = doc.meshes.get(mesh.value())?;
    Some(mesh.primitives.first().map_or(0, |p| p.targets.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Root {
        serde_json::from_value(serde_json::json!({
            "asset": {"version": "2.0"},
            "nodes": [{}],
            "materials": [{"pbrMetallicRoughness": {}, "emissiveFactor": [1, 0, 0],
                "normalTexture": {"index": 0, "extensions": {"KHR_texture_transform": {}}},
                "extensions": {"KHR_materials_ior": {"ior": 1.4}}}],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}}]
        }))
        .unwrap()
    }

    fn target(p: &str) -> Result<Target, String> {
        resolve_pointer(&doc(), p)
    }

    #[test]
    fn pointers_resolve_to_defined_numbers_only() {
        assert_eq!(
            target("/nodes/0/extensions/KHR_node_visibility/visible"),
            Ok(Target::Node {
                node: 0,
                property: NodeProperty::Visible
            })
        );
        assert!(target("/nodes/1/translation").is_err(), "no node 1");
        let base = target("/materials/0/pbrMetallicRoughness/baseColorFactor").unwrap();
        assert!(matches!(base, Target::Object { width: Some(4), .. }));
        assert!(
            target("/materials/0/normalTexture/extensions/KHR_texture_transform/offset").is_ok()
        );
        assert!(
            target("/materials/0/occlusionTexture/strength").is_err(),
            "the enclosing texture reference is absent"
        );
        assert!(target("/materials/0/extensions/KHR_materials_ior/ior").is_ok());
        assert!(
            target("/materials/0/normalTexture/index").is_err(),
            "ids are not animatable"
        );
        assert!(target("/cameras/0/perspective/yfov").is_ok());
        assert!(
            target("/cameras/0/perspective/zfar").is_err(),
            "zfar has no default"
        );
        assert!(target("/meshes/0/weights").is_err());
        assert!(target("/animations/0/name").is_err());
    }
}
