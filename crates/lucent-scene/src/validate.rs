//! Checks of what flattening, saving and the renderers rely on, run on every model before
//! a [`crate::Scene`] derives anything from it: the glTF version, every index in range
//! (also inside the extensions Lucent decodes), accessor bounds, primitive consistency,
//! well-formed extension payloads, and a node graph that is a forest.

use crate::accessor;
use crate::codecs;
use crate::doc::{self, AccessorType, ComponentType, Root};
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::flatten::NONE;
use crate::model::Model;

/// The newest glTF version this crate reads (`asset.minVersion` may not exceed it).
pub const SUPPORTED_VERSION: (u32, u32) = (2, 0);

pub fn validate_model(model: &Model) -> Result<()> {
    let doc = &model.doc;
    check_asset(doc)?;
    for (index, acc) in doc.accessors.iter().enumerate() {
        // An accessor of a type this crate does not know is refused where it is read.
        if acc.type_.dims().is_some() {
            accessor::layout(model, index)?;
        }
    }
    check_references(doc)?;
    check_buffer_views(doc)?;
    check_nodes(doc)?;
    check_materials(doc)?;
    check_animations(doc)?;
    check_scenes(doc)?;
    check_primitives(model)?;
    check_instancing(model)?;
    Ok(())
}

/// `major.minor`, as `asset.version` and `asset.minVersion` write it.
fn parse_version(text: &str) -> Option<(u32, u32)> {
    let (major, minor) = text.split_once('.')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(major) || !digits(minor) {
        return None;
    }
    Some((major.parse().ok()?, minor.parse().ok()?))
}

pub(crate) fn check_asset(doc: &Root) -> Result<()> {
    let asset_err = |problem: String| SceneError::Asset(problem);
    let version = parse_version(&doc.asset.version).ok_or_else(|| {
        asset_err(format!(
            "version {:?} is not of the form major.minor",
            doc.asset.version
        ))
    })?;
    if version.0 != SUPPORTED_VERSION.0 {
        return Err(asset_err(format!(
            "glTF version {} is not supported (only 2.x)",
            doc.asset.version
        )));
    }
    if let Some(min) = &doc.asset.min_version {
        let parsed = parse_version(min).ok_or_else(|| {
            asset_err(format!("minVersion {min:?} is not of the form major.minor"))
        })?;
        if parsed > SUPPORTED_VERSION {
            return Err(asset_err(format!(
                "minVersion {min} is newer than the supported glTF {}.{}",
                SUPPORTED_VERSION.0, SUPPORTED_VERSION.1
            )));
        }
        if parsed > version {
            return Err(asset_err(format!(
                "minVersion {min} is above version {}",
                doc.asset.version
            )));
        }
    }
    Ok(())
}

fn in_range(len: usize, value: usize, what: &str, owner: &'static str, index: usize) -> Result<()> {
    if value >= len {
        return Err(SceneError::Reference {
            what: owner,
            index,
            problem: format!("refers to {what} {value}, but there are {len}"),
        });
    }
    Ok(())
}

fn check_references(doc: &Root) -> Result<()> {
    let lights = extensions::decode_lights(doc).map_err(|problem| SceneError::Extension {
        name: extensions::KHR_LIGHTS_PUNCTUAL,
        problem,
    })?;
    extensions::decode_variants(doc).map_err(|problem| SceneError::Extension {
        name: extensions::KHR_MATERIALS_VARIANTS,
        problem,
    })?;
    for (i, node) in doc.nodes.iter().enumerate() {
        let node_err = |problem: String| SceneError::Node { index: i, problem };
        if let Some(m) = node.mesh {
            if m.value() >= doc.meshes.len() {
                return Err(node_err(format!("mesh {m} does not exist")));
            }
        }
        if let Some(s) = node.skin {
            if s.value() >= doc.skins.len() {
                return Err(node_err(format!("skin {s} does not exist")));
            }
        }
        if let Some(c) = node.camera {
            if c.value() >= doc.cameras.len() {
                return Err(node_err(format!("camera {c} does not exist")));
            }
        }
        if let Some(payload) = doc::extension(&node.extensions, extensions::KHR_LIGHTS_PUNCTUAL) {
            match extensions::node_light(node) {
                Some(l) if l < lights.len() => {}
                Some(l) => return Err(node_err(format!("light {l} does not exist"))),
                None => {
                    return Err(node_err(format!(
                        "malformed KHR_lights_punctual: {payload}"
                    )))
                }
            }
        }
        for c in &node.children {
            if c.value() >= doc.nodes.len() {
                return Err(node_err(format!("child {c} does not exist")));
            }
            if c.value() == i {
                return Err(node_err("is its own child".into()));
            }
        }
    }
    for (i, skin) in doc.skins.iter().enumerate() {
        for j in &skin.joints {
            in_range(doc.nodes.len(), j.value(), "joint node", "skin", i)?;
        }
        if let Some(s) = skin.skeleton {
            in_range(doc.nodes.len(), s.value(), "skeleton node", "skin", i)?;
        }
        if let Some(a) = skin.inverse_bind_matrices {
            in_range(doc.accessors.len(), a.value(), "accessor", "skin", i)?;
        }
    }
    for (i, texture) in doc.textures.iter().enumerate() {
        if let Some(s) = texture.sampler {
            in_range(doc.samplers.len(), s.value(), "sampler", "texture", i)?;
        }
        if let Some(s) = texture.source {
            in_range(doc.images.len(), s.value(), "image", "texture", i)?;
        }
        check_texture_extensions(doc, texture, i)?;
    }
    for (i, image) in doc.images.iter().enumerate() {
        if let Some(v) = image.buffer_view {
            in_range(doc.buffer_views.len(), v.value(), "buffer view", "image", i)?;
        }
    }
    for (i, view) in doc.buffer_views.iter().enumerate() {
        in_range(
            doc.buffers.len(),
            view.buffer.value(),
            "buffer",
            "buffer view",
            i,
        )?;
    }
    for (i, sampler) in doc.samplers.iter().enumerate() {
        check_sampler(sampler).map_err(|problem| SceneError::Reference {
            what: "sampler",
            index: i,
            problem,
        })?;
    }
    if let Some(s) = doc.scene {
        if s.value() >= doc.scenes.len() {
            return Err(SceneError::NoSuchScene(s.value()));
        }
    }
    Ok(())
}

/// Every buffer view lies inside its buffer's declared length, with a stride glTF allows
/// (none on index data).
fn check_buffer_views(doc: &Root) -> Result<()> {
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    for (i, view) in doc.buffer_views.iter().enumerate() {
        let view_err = |problem: String| SceneError::BufferView { index: i, problem };
        let declared = doc.buffers[view.buffer.value()].byte_length;
        let end = view.offset().checked_add(view.byte_length);
        if end.is_none_or(|e| e > declared) {
            return Err(view_err(format!(
                "bytes {}..{} exceed buffer {} of {declared} bytes",
                view.offset(),
                view.offset().saturating_add(view.byte_length),
                view.buffer
            )));
        }
        if let Some(stride) = view.byte_stride {
            if !(4..=252).contains(&stride) || stride % 4 != 0 {
                return Err(view_err(format!(
                    "byteStride {stride} is not a multiple of 4 in 4..=252"
                )));
            }
            if u64::from(stride) > view.byte_length {
                return Err(view_err(format!(
                    "byteStride {stride} exceeds byteLength {}",
                    view.byte_length
                )));
            }
            if view.target == Some(ELEMENT_ARRAY_BUFFER) {
                return Err(view_err("index data may not have a byteStride".into()));
            }
        }
    }
    Ok(())
}

/// A node's local transform is a matrix or TRS properties, not both.
fn check_nodes(doc: &Root) -> Result<()> {
    for (i, node) in doc.nodes.iter().enumerate() {
        let trs = node.translation.is_some() || node.rotation.is_some() || node.scale.is_some();
        if node.matrix.is_some() && trs {
            return Err(SceneError::Node {
                index: i,
                problem: "has both a matrix and TRS properties".into(),
            });
        }
    }
    Ok(())
}

/// Sampler filters and wraps must be the GL values glTF allows.
fn check_sampler(s: &doc::Sampler) -> std::result::Result<(), String> {
    use doc::material::*;
    let check = |name: &str, value: Option<u32>, allowed: &[u32]| match value {
        Some(v) if !allowed.contains(&v) => Err(format!("{name} {v} is not allowed")),
        _ => Ok(()),
    };
    check("magFilter", s.mag_filter, &[NEAREST, LINEAR])?;
    check(
        "minFilter",
        s.min_filter,
        &[NEAREST, LINEAR, 9984, 9985, 9986, 9987],
    )?;
    check("wrapS", s.wrap_s, &[REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT])?;
    check("wrapT", s.wrap_t, &[REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT])
}

/// The image-format extensions of a texture: well formed, their `source` in range.
fn check_texture_extensions(doc: &Root, texture: &doc::Texture, i: usize) -> Result<()> {
    let sources = [
        (
            codecs::webp::EXT_TEXTURE_WEBP,
            codecs::webp::payload(texture).map(|p| p.map(|p| p.source)),
        ),
        (
            codecs::basisu::KHR_TEXTURE_BASISU,
            codecs::basisu::payload(texture).map(|p| p.map(|p| p.source)),
        ),
    ];
    for (name, source) in sources {
        let ext_err = |problem: String| SceneError::Reference {
            what: "texture",
            index: i,
            problem: format!("{name}: {problem}"),
        };
        match source {
            None | Some(Ok(None)) => {}
            Some(Err(e)) => return Err(ext_err(format!("malformed ({e})"))),
            Some(Ok(Some(s))) if s as usize >= doc.images.len() => {
                return Err(ext_err(format!(
                    "source {s} does not exist ({} images)",
                    doc.images.len()
                )))
            }
            Some(Ok(Some(_))) => {}
        }
    }
    Ok(())
}

/// Texture references (core slots and those of the extensions Lucent reads), well-formed
/// material extensions and texture transforms.
fn check_materials(doc: &Root) -> Result<()> {
    for (i, m) in doc.materials.iter().enumerate() {
        let material_err = |problem: String| SceneError::Reference {
            what: "material",
            index: i,
            problem,
        };
        extensions::decode_material_extensions(m).map_err(material_err)?;
        for (slot, info) in extensions::material_textures(m) {
            if info.index.value() >= doc.textures.len() {
                return Err(material_err(format!(
                    "{slot} refers to texture {}, but there are {}",
                    info.index,
                    doc.textures.len()
                )));
            }
            if let Some(Err(e)) = extensions::decode::<extensions::TextureTransform>(
                &info.extensions,
                extensions::KHR_TEXTURE_TRANSFORM,
            ) {
                return Err(material_err(format!(
                    "{slot}: malformed KHR_texture_transform: {e}"
                )));
            }
        }
    }
    Ok(())
}

fn check_animations(doc: &Root) -> Result<()> {
    for (i, anim) in doc.animations.iter().enumerate() {
        for s in &anim.samplers {
            in_range(
                doc.accessors.len(),
                s.input.value(),
                "accessor",
                "animation",
                i,
            )?;
            in_range(
                doc.accessors.len(),
                s.output.value(),
                "accessor",
                "animation",
                i,
            )?;
        }
        for c in &anim.channels {
            in_range(
                anim.samplers.len(),
                c.sampler.value(),
                "sampler",
                "animation",
                i,
            )?;
            if let Some(node) = c.target.node {
                in_range(doc.nodes.len(), node.value(), "node", "animation", i)?;
            }
            // A pointer channel whose extension object is absent animates nothing (its
            // target is undefined, so it is kept and ignored); a present one must point.
            let ext = doc::extension(&c.target.extensions, extensions::KHR_ANIMATION_POINTER);
            if let (true, Some(ext)) = (c.target.path == "pointer", ext) {
                let pointer = ext.get("pointer").and_then(doc::Value::as_str);
                if !pointer.is_some_and(|p| p.starts_with('/')) {
                    return Err(SceneError::Reference {
                        what: "animation",
                        index: i,
                        problem: "a pointer channel has no KHR_animation_pointer JSON pointer"
                            .into(),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The parent of every node (`NONE` for roots and orphans); errors name a node with
/// two parents or a node on a cycle. Iterative, so any depth works.
pub fn node_parents(doc: &Root) -> Result<Vec<u32>> {
    let n = doc.nodes.len();
    let mut parent = vec![NONE; n];
    for (i, node) in doc.nodes.iter().enumerate() {
        for c in &node.children {
            let c = c.value();
            if c >= n {
                return Err(SceneError::Node {
                    index: i,
                    problem: format!("child {c} does not exist"),
                });
            }
            if parent[c] != NONE {
                return Err(SceneError::Node {
                    index: c,
                    problem: format!("has two parents (nodes {} and {i})", parent[c]),
                });
            }
            parent[c] = i as u32;
        }
    }
    // With at most one parent each, a cycle is a parent chain that comes back to itself.
    const UNSEEN: u8 = 0;
    const ON_PATH: u8 = 1;
    const DONE: u8 = 2;
    let mut state = vec![UNSEEN; n];
    let mut path = Vec::new();
    for start in 0..n {
        let mut at = start;
        while at != NONE as usize && state[at] == UNSEEN {
            state[at] = ON_PATH;
            path.push(at);
            at = parent[at] as usize;
        }
        if at != NONE as usize && state[at] == ON_PATH {
            return Err(SceneError::Node {
                index: at,
                problem: "is part of a cycle in the node hierarchy".into(),
            });
        }
        for p in path.drain(..) {
            state[p] = DONE;
        }
    }
    Ok(parent)
}

fn check_scenes(doc: &Root) -> Result<()> {
    let parents = node_parents(doc)?;
    let mut seen = vec![u32::MAX; doc.nodes.len()];
    for (s, scene) in doc.scenes.iter().enumerate() {
        for root in &scene.nodes {
            let r = root.value();
            let scene_err = |problem: String| SceneError::Scene { index: s, problem };
            if r >= doc.nodes.len() {
                return Err(scene_err(format!("root node {r} does not exist")));
            }
            if parents[r] != NONE {
                return Err(scene_err(format!(
                    "root node {r} is also a child of node {}",
                    parents[r]
                )));
            }
            if seen[r] == s as u32 {
                return Err(scene_err(format!("lists root node {r} twice")));
            }
            seen[r] = s as u32;
        }
    }
    Ok(())
}

fn check_primitives(model: &Model) -> Result<()> {
    let doc = &model.doc;
    let variant_count = extensions::variant_names(doc).len();
    for (m, mesh) in doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let perr = |problem: String| SceneError::Primitive {
                mesh: m,
                primitive: p,
                problem,
            };
            if let Some(mat) = prim.material {
                if mat.value() >= doc.materials.len() {
                    return Err(perr(format!("material {mat} does not exist")));
                }
            }
            check_variant_mappings(doc, prim, variant_count).map_err(perr)?;
            check_primitive_views(doc, prim).map_err(perr)?;
            let mut vertex_count: Option<usize> = None;
            for (semantic, acc) in &prim.attributes {
                let a = acc.value();
                if a >= doc.accessors.len() {
                    return Err(perr(format!("attribute accessor {a} does not exist")));
                }
                check_attribute_type(doc, semantic, a).map_err(perr)?;
                let count = accessor::count(model, a);
                match vertex_count {
                    None => vertex_count = Some(count),
                    Some(v) if v != count => {
                        return Err(perr(format!(
                            "attribute accessors disagree on the vertex count ({v} vs {count})"
                        )))
                    }
                    _ => {}
                }
            }
            for target in &prim.targets {
                for (semantic, a) in target {
                    let a = a.value();
                    if a >= doc.accessors.len() {
                        return Err(perr(format!(
                            "morph target {semantic} accessor {a} does not exist"
                        )));
                    }
                    let count = accessor::count(model, a);
                    if vertex_count.is_some_and(|v| v != count) {
                        return Err(perr(format!(
                            "morph target {semantic} accessor {a} has {count} elements"
                        )));
                    }
                }
            }
            // Index values are checked where their bytes exist; data that is absent on
            // purpose fails where it is read (the GPU upload), naming the buffer.
            if let Some(ind) = prim
                .indices
                .filter(|i| accessor::unavailable(model, i.value()).is_none())
            {
                check_indices(model, ind.value(), vertex_count.unwrap_or(0)).map_err(perr)?;
            }
        }
    }
    Ok(())
}

fn check_indices(model: &Model, i: usize, vertices: usize) -> std::result::Result<(), String> {
    let acc = model
        .doc
        .accessors
        .get(i)
        .ok_or_else(|| format!("index accessor {i} does not exist"))?;
    let unsigned = matches!(
        acc.component_type,
        ComponentType::U8 | ComponentType::U16 | ComponentType::U32
    );
    if acc.type_ != AccessorType::Scalar || !unsigned {
        return Err(format!("index accessor {i} is not unsigned-integer SCALAR"));
    }
    let indices = accessor::read_u32(model, i).map_err(|e| e.to_string())?;
    if let Some((k, &bad)) = indices
        .iter()
        .enumerate()
        .find(|(_, &v)| v as usize >= vertices)
    {
        return Err(format!(
            "index {k} is {bad}, but there are {vertices} vertices"
        ));
    }
    Ok(())
}

/// How a primitive's accessors sit in their buffer views: vertex attributes 4-byte aligned
/// (glTF requires it of every vertex attribute) and no stride on index data. A view shared
/// by index and vertex data, or by accessors without a stride, is well defined for Lucent's
/// own accessor reader, so it is accepted.
fn check_primitive_views(doc: &Root, prim: &doc::Primitive) -> std::result::Result<(), String> {
    let view_of = |a: doc::Index<doc::Accessor>| {
        let acc = doc.accessors.get(a.value())?;
        Some((acc, doc.buffer_views.get(acc.buffer_view?.value())?))
    };
    for (semantic, &a) in prim.attributes.iter().chain(prim.targets.iter().flatten()) {
        let Some((acc, view)) = view_of(a) else {
            continue;
        };
        if acc.byte_offset.unwrap_or(0) % 4 != 0 || view.offset() % 4 != 0 {
            return Err(format!("{semantic} accessor {a} is not 4-byte aligned"));
        }
    }
    if let Some((_, view)) = prim.indices.and_then(view_of) {
        if view.byte_stride.is_some() {
            return Err("the index accessor's buffer view has a byteStride".into());
        }
    }
    Ok(())
}

/// `KHR_materials_variants` mappings: well formed, existing materials and variants.
fn check_variant_mappings(
    doc: &Root,
    prim: &doc::Primitive,
    variant_count: usize,
) -> std::result::Result<(), String> {
    let mappings = extensions::decode_variant_mappings(prim)
        .map_err(|e| format!("malformed KHR_materials_variants: {e}"))?;
    for m in &mappings {
        if m.material as usize >= doc.materials.len() {
            return Err(format!(
                "a variant mapping refers to material {}, but there are {}",
                m.material,
                doc.materials.len()
            ));
        }
        if let Some(v) = m.variants.iter().find(|v| v.value() >= variant_count) {
            return Err(format!(
                "a variant mapping refers to variant {v}, but there are {variant_count}"
            ));
        }
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(v) = mappings
        .iter()
        .flat_map(|m| &m.variants)
        .find(|v| !seen.insert(**v))
    {
        return Err(format!("variant {v} is mapped to two materials"));
    }
    Ok(())
}

/// The accessor types the renderers read for each standard attribute.
fn check_attribute_type(
    doc: &Root,
    semantic: &str,
    accessor: usize,
) -> std::result::Result<(), String> {
    use AccessorType::*;
    let set = |prefix: &str| {
        semantic
            .strip_prefix(prefix)
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    };
    let allowed: &[AccessorType] = match semantic {
        "POSITION" | "NORMAL" => &[Vec3],
        "TANGENT" => &[Vec4],
        _ if set("TEXCOORD_") => &[Vec2],
        _ if set("COLOR_") => &[Vec3, Vec4],
        _ if set("JOINTS_") || set("WEIGHTS_") => &[Vec4],
        _ => return Ok(()),
    };
    let t = &doc.accessors[accessor].type_;
    if allowed.contains(t) {
        return Ok(());
    }
    Err(format!(
        "{semantic} accessor {accessor} is {}, expected {}",
        t.name(),
        allowed
            .iter()
            .map(|t| t.name())
            .collect::<Vec<_>>()
            .join(" or ")
    ))
}

fn check_instancing(model: &Model) -> Result<()> {
    for (i, node) in model.doc.nodes.iter().enumerate() {
        let Some(inst) = extensions::gpu_instancing(node) else {
            continue;
        };
        let node_err = |problem: String| SceneError::Node { index: i, problem };
        let inst = inst.map_err(|e| node_err(format!("malformed EXT_mesh_gpu_instancing: {e}")))?;
        let mut count = None;
        for (what, acc, comps) in [
            ("TRANSLATION", inst.attributes.translation, 3),
            ("ROTATION", inst.attributes.rotation, 4),
            ("SCALE", inst.attributes.scale, 3),
        ] {
            let Some(a) = acc.map(|a| a as usize) else {
                continue;
            };
            let l = accessor::layout(model, a)
                .map_err(|_| node_err(format!("instancing {what} accessor {a} is invalid")))?;
            if l.components != comps {
                return Err(node_err(format!(
                    "instancing {what} accessor {a} has {} components",
                    l.components
                )));
            }
            match count {
                None => count = Some(l.count),
                Some(c) if c != l.count => {
                    return Err(node_err(
                        "instancing accessors disagree on the instance count".into(),
                    ))
                }
                _ => {}
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_version;

    #[test]
    fn versions() {
        assert_eq!(parse_version("2.0"), Some((2, 0)));
        assert_eq!(parse_version("2.10"), Some((2, 10)));
        assert_eq!(parse_version("2"), None);
        assert_eq!(parse_version("2.0.1"), None);
        assert_eq!(parse_version("v2.0"), None);
    }
}
