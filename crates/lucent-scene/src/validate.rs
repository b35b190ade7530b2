//! Checks of what flattening and the renderers rely on, run once at load: every index in
//! range, accessor bounds, primitive consistency, and a node graph that is a forest.

use gltf::json::{self, validation::Checked};

use crate::accessor;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::model::Model;

pub const NO_PARENT: u32 = u32::MAX;

pub fn validate_model(model: &Model) -> Result<()> {
    let doc = &model.doc;
    for index in 0..doc.accessors.len() {
        accessor::layout(model, index)?;
    }
    check_references(doc)?;
    node_parents(doc)?;
    check_scenes(doc)?;
    check_primitives(model)?;
    check_instancing(model)?;
    Ok(())
}

fn reference(what: &'static str, index: usize, problem: String) -> SceneError {
    SceneError::Reference {
        what,
        index,
        problem,
    }
}

fn in_range(
    len: usize,
    value: usize,
    what: &'static str,
    owner: &'static str,
    index: usize,
) -> Result<()> {
    if value >= len {
        return Err(reference(
            owner,
            index,
            format!("refers to {what} {value}, but there are {len}"),
        ));
    }
    Ok(())
}

fn check_references(doc: &json::Root) -> Result<()> {
    let lights = doc
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .map_or(0, |l| l.lights.len());
    for (i, node) in doc.nodes.iter().enumerate() {
        let node_err = |problem: String| SceneError::Node { index: i, problem };
        if let Some(m) = node.mesh {
            if m.value() >= doc.meshes.len() {
                return Err(node_err(format!("mesh {} does not exist", m.value())));
            }
        }
        if let Some(s) = node.skin {
            if s.value() >= doc.skins.len() {
                return Err(node_err(format!("skin {} does not exist", s.value())));
            }
        }
        if let Some(c) = node.camera {
            if c.value() >= doc.cameras.len() {
                return Err(node_err(format!("camera {} does not exist", c.value())));
            }
        }
        if let Some(l) = extensions::node_light(node) {
            if l >= lights {
                return Err(node_err(format!("light {l} does not exist")));
            }
        }
        for c in node.children.iter().flatten() {
            if c.value() >= doc.nodes.len() {
                return Err(node_err(format!("child {} does not exist", c.value())));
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
        in_range(
            doc.images.len(),
            texture.source.value(),
            "image",
            "texture",
            i,
        )?;
    }
    for (i, image) in doc.images.iter().enumerate() {
        if let Some(v) = image.buffer_view {
            in_range(doc.buffer_views.len(), v.value(), "buffer view", "image", i)?;
        }
    }
    for (i, m) in doc.materials.iter().enumerate() {
        let pbr = &m.pbr_metallic_roughness;
        let textures = [
            pbr.base_color_texture.as_ref().map(|t| t.index.value()),
            pbr.metallic_roughness_texture
                .as_ref()
                .map(|t| t.index.value()),
            m.normal_texture.as_ref().map(|t| t.index.value()),
            m.occlusion_texture.as_ref().map(|t| t.index.value()),
            m.emissive_texture.as_ref().map(|t| t.index.value()),
        ];
        for t in textures.into_iter().flatten() {
            in_range(doc.textures.len(), t, "texture", "material", i)?;
        }
    }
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
            in_range(
                doc.nodes.len(),
                c.target.node.value(),
                "node",
                "animation",
                i,
            )?;
        }
    }
    if let Some(s) = doc.scene {
        if s.value() >= doc.scenes.len() {
            return Err(SceneError::NoSuchScene(s.value()));
        }
    }
    Ok(())
}

/// The parent of every node (`NO_PARENT` for roots and orphans); errors name a node with
/// two parents or a node on a cycle. Iterative, so any depth works.
pub fn node_parents(doc: &json::Root) -> Result<Vec<u32>> {
    let n = doc.nodes.len();
    let mut parent = vec![NO_PARENT; n];
    for (i, node) in doc.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            let c = c.value();
            if c >= n {
                return Err(SceneError::Node {
                    index: i,
                    problem: format!("child {c} does not exist"),
                });
            }
            if parent[c] != NO_PARENT {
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
        while at != NO_PARENT as usize && state[at] == UNSEEN {
            state[at] = ON_PATH;
            path.push(at);
            at = parent[at] as usize;
        }
        if at != NO_PARENT as usize && state[at] == ON_PATH {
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

fn check_scenes(doc: &json::Root) -> Result<()> {
    let parents = node_parents(doc)?;
    let mut seen = vec![u32::MAX; doc.nodes.len()];
    for (s, scene) in doc.scenes.iter().enumerate() {
        for root in &scene.nodes {
            let r = root.value();
            if r >= doc.nodes.len() {
                return Err(SceneError::Scene {
                    index: s,
                    problem: format!("root node {r} does not exist"),
                });
            }
            if parents[r] != NO_PARENT {
                return Err(SceneError::Scene {
                    index: s,
                    problem: format!("root node {r} is also a child of node {}", parents[r]),
                });
            }
            if seen[r] == s as u32 {
                return Err(SceneError::Scene {
                    index: s,
                    problem: format!("lists root node {r} twice"),
                });
            }
            seen[r] = s as u32;
        }
    }
    Ok(())
}

fn check_primitives(model: &Model) -> Result<()> {
    let doc = &model.doc;
    for (m, mesh) in doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let perr = |problem: String| SceneError::Primitive {
                mesh: m,
                primitive: p,
                problem,
            };
            if matches!(prim.mode, Checked::Invalid) {
                return Err(perr("invalid mode".into()));
            }
            if let Some(mat) = prim.material {
                if mat.value() >= doc.materials.len() {
                    return Err(perr(format!("material {} does not exist", mat.value())));
                }
            }
            let mut vertex_count: Option<usize> = None;
            for (semantic, acc) in &prim.attributes {
                if matches!(semantic, Checked::Invalid) {
                    return Err(perr("has an invalid attribute semantic".into()));
                }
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
            for target in prim.targets.iter().flatten() {
                for a in [target.positions, target.normals, target.tangents]
                    .into_iter()
                    .flatten()
                {
                    if a.value() >= doc.accessors.len() {
                        return Err(perr(format!(
                            "morph target accessor {} does not exist",
                            a.value()
                        )));
                    }
                    let count = accessor::count(model, a.value());
                    if vertex_count.is_some_and(|v| v != count) {
                        return Err(perr(format!(
                            "morph target accessor {} has {count} elements",
                            a.value()
                        )));
                    }
                }
            }
            if let Some(ind) = prim.indices {
                let i = ind.value();
                if i >= doc.accessors.len() {
                    return Err(perr(format!("index accessor {i} does not exist")));
                }
                let acc = &doc.accessors[i];
                let scalar = matches!(acc.type_, Checked::Valid(json::accessor::Type::Scalar));
                let unsigned = matches!(
                    acc.component_type,
                    Checked::Valid(json::accessor::GenericComponentType(
                        json::accessor::ComponentType::U8
                            | json::accessor::ComponentType::U16
                            | json::accessor::ComponentType::U32
                    ))
                );
                if !scalar || !unsigned {
                    return Err(perr(format!(
                        "index accessor {i} is not unsigned-integer SCALAR"
                    )));
                }
                let vertices = vertex_count.unwrap_or(0);
                let indices = accessor::read_u32(model, i)?;
                if let Some((k, &bad)) = indices
                    .iter()
                    .enumerate()
                    .find(|(_, &v)| v as usize >= vertices)
                {
                    return Err(perr(format!(
                        "index {k} is {bad}, but there are {vertices} vertices"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The accessor types the renderers read for each standard attribute.
fn check_attribute_type(
    doc: &json::Root,
    semantic: &Checked<json::mesh::Semantic>,
    accessor: usize,
) -> std::result::Result<(), String> {
    use json::accessor::Type::*;
    use json::mesh::Semantic::*;
    let (name, allowed): (String, &[json::accessor::Type]) = match semantic {
        Checked::Valid(Positions) => ("POSITION".into(), &[Vec3]),
        Checked::Valid(Normals) => ("NORMAL".into(), &[Vec3]),
        Checked::Valid(Tangents) => ("TANGENT".into(), &[Vec4]),
        Checked::Valid(TexCoords(n)) => (format!("TEXCOORD_{n}"), &[Vec2]),
        Checked::Valid(Colors(n)) => (format!("COLOR_{n}"), &[Vec3, Vec4]),
        Checked::Valid(Joints(n)) => (format!("JOINTS_{n}"), &[Vec4]),
        Checked::Valid(Weights(n)) => (format!("WEIGHTS_{n}"), &[Vec4]),
        _ => return Ok(()),
    };
    match doc.accessors[accessor].type_ {
        Checked::Valid(t) if allowed.contains(&t) => Ok(()),
        Checked::Valid(t) => Err(format!(
            "{name} accessor {accessor} is {}, expected {}",
            type_name(t),
            allowed
                .iter()
                .map(|t| type_name(*t))
                .collect::<Vec<_>>()
                .join(" or ")
        )),
        Checked::Invalid => Err(format!("{name} accessor {accessor} has an invalid type")),
    }
}

fn type_name(t: json::accessor::Type) -> &'static str {
    use json::accessor::Type::*;
    match t {
        Scalar => "SCALAR",
        Vec2 => "VEC2",
        Vec3 => "VEC3",
        Vec4 => "VEC4",
        Mat2 => "MAT2",
        Mat3 => "MAT3",
        Mat4 => "MAT4",
    }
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
