//! Rewriting every index of a glTF document held as a JSON value, for merging (offsets) and
//! compacting (removal tables). The walk follows the glTF 2.0 schema and the extensions
//! Lucent knows; texture references are found generically (`…Texture: {"index": N}`).

use serde_json::Value;

/// A mapping for one kind of index: `None` means the referenced item is gone.
pub(crate) type MapFn<'a> = &'a dyn Fn(usize) -> Option<usize>;

/// How to map each kind of index.
pub(crate) struct IndexMaps<'a> {
    pub node: MapFn<'a>,
    pub mesh: MapFn<'a>,
    pub material: MapFn<'a>,
    pub accessor: MapFn<'a>,
    pub view: MapFn<'a>,
    pub buffer: MapFn<'a>,
    pub image: MapFn<'a>,
    pub texture: MapFn<'a>,
    pub sampler: MapFn<'a>,
    pub skin: MapFn<'a>,
    pub camera: MapFn<'a>,
    pub light: MapFn<'a>,
    pub variant: MapFn<'a>,
}

fn map_field(v: &mut Value, key: &str, f: MapFn<'_>) {
    if let Some(obj) = v.as_object_mut() {
        if let Some(i) = obj.get(key).and_then(Value::as_u64) {
            match f(i as usize) {
                Some(n) => {
                    obj.insert(key.to_owned(), Value::from(n));
                }
                None => {
                    obj.shift_remove(key);
                }
            }
        }
    }
}

fn map_array(v: &mut Value, key: &str, f: MapFn<'_>) {
    if let Some(Value::Array(items)) = v.get_mut(key) {
        items.retain_mut(|item| match item.as_u64().and_then(|i| f(i as usize)) {
            Some(n) => {
                *item = Value::from(n);
                true
            }
            None => false,
        });
    }
}

fn each<'v>(root: &'v mut Value, key: &str) -> impl Iterator<Item = &'v mut Value> {
    root.get_mut(key)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
}

/// Texture references anywhere below a material (core and extension slots).
fn map_textures(v: &mut Value, f: MapFn<'_>) {
    match v {
        Value::Object(obj) => {
            for (k, child) in obj.iter_mut() {
                if k.ends_with("Texture") && child.get("index").is_some() {
                    map_field(child, "index", f);
                }
                map_textures(child, f);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|i| map_textures(i, f)),
        _ => {}
    }
}

/// Rewrites every reference inside `doc` (a whole glTF document as JSON).
pub(crate) fn remap_document(doc: &mut Value, m: &IndexMaps<'_>) {
    for node in each(doc, "nodes") {
        map_array(node, "children", m.node);
        map_field(node, "mesh", m.mesh);
        map_field(node, "skin", m.skin);
        map_field(node, "camera", m.camera);
        if let Some(ext) = node.get_mut("extensions") {
            if let Some(l) = ext.get_mut("KHR_lights_punctual") {
                map_field(l, "light", m.light);
            }
            if let Some(attrs) = ext
                .get_mut("EXT_mesh_gpu_instancing")
                .and_then(|i| i.get_mut("attributes"))
            {
                let keys: Vec<String> = attrs
                    .as_object()
                    .map(|o| o.keys().cloned().collect())
                    .unwrap_or_default();
                for k in keys {
                    map_field(attrs, &k, m.accessor);
                }
            }
        }
    }
    for scene in each(doc, "scenes") {
        map_array(scene, "nodes", m.node);
    }
    for mesh in each(doc, "meshes") {
        for prim in each(mesh, "primitives") {
            if let Some(attrs) = prim.get_mut("attributes") {
                let keys: Vec<String> = attrs
                    .as_object()
                    .map(|o| o.keys().cloned().collect())
                    .unwrap_or_default();
                for k in keys {
                    map_field(attrs, &k, m.accessor);
                }
            }
            map_field(prim, "indices", m.accessor);
            map_field(prim, "material", m.material);
            if let Some(draco) = prim.pointer_mut("/extensions/KHR_draco_mesh_compression") {
                map_field(draco, "bufferView", m.view);
            }
            for target in each(prim, "targets") {
                let keys: Vec<String> = target
                    .as_object()
                    .map(|o| o.keys().cloned().collect())
                    .unwrap_or_default();
                for k in keys {
                    map_field(target, &k, m.accessor);
                }
            }
            if let Some(mappings) = prim
                .pointer_mut("/extensions/KHR_materials_variants/mappings")
                .and_then(Value::as_array_mut)
            {
                for mapping in mappings.iter_mut() {
                    map_field(mapping, "material", m.material);
                    map_array(mapping, "variants", m.variant);
                }
                mappings.retain(|mp| mp.get("material").is_some());
            }
        }
    }
    for acc in each(doc, "accessors") {
        map_field(acc, "bufferView", m.view);
        if let Some(sparse) = acc.get_mut("sparse") {
            for part in ["indices", "values"] {
                if let Some(p) = sparse.get_mut(part) {
                    map_field(p, "bufferView", m.view);
                }
            }
        }
    }
    for view in each(doc, "bufferViews") {
        map_field(view, "buffer", m.buffer);
        if let Some(c) = view.pointer_mut("/extensions/EXT_meshopt_compression") {
            map_field(c, "buffer", m.buffer);
        }
    }
    for image in each(doc, "images") {
        map_field(image, "bufferView", m.view);
    }
    for texture in each(doc, "textures") {
        map_field(texture, "source", m.image);
        map_field(texture, "sampler", m.sampler);
        if let Some(Value::Object(exts)) = texture.get_mut("extensions") {
            for (_, e) in exts.iter_mut() {
                map_field(e, "source", m.image);
            }
        }
    }
    for material in each(doc, "materials") {
        map_textures(material, m.texture);
    }
    for skin in each(doc, "skins") {
        map_array(skin, "joints", m.node);
        map_field(skin, "skeleton", m.node);
        map_field(skin, "inverseBindMatrices", m.accessor);
    }
    for anim in each(doc, "animations") {
        for s in each(anim, "samplers") {
            map_field(s, "input", m.accessor);
            map_field(s, "output", m.accessor);
        }
        for c in each(anim, "channels") {
            if let Some(t) = c.get_mut("target") {
                map_field(t, "node", m.node);
                if let Some(p) = t.pointer_mut("/extensions/KHR_animation_pointer/pointer") {
                    if let Some(s) = p.as_str().and_then(|s| remap_pointer(s, m)) {
                        *p = Value::String(s);
                    }
                }
            }
        }
    }
}

/// Rewrites the `/kind/N` index of a JSON pointer used by KHR_animation_pointer.
fn remap_pointer(pointer: &str, m: &IndexMaps<'_>) -> Option<String> {
    use super::pointer::{self, Kind};
    let (kind, index, rest) = pointer::parse(pointer)?;
    let f = match kind {
        Kind::Node => m.node,
        Kind::Mesh => m.mesh,
        Kind::Material => m.material,
        Kind::Camera => m.camera,
        Kind::Light => m.light,
    };
    let n = f(index)?;
    let prefix = &pointer[..pointer.len() - rest.len()];
    let prefix = prefix.strip_suffix(&index.to_string())?;
    Some(format!("{prefix}{n}{rest}"))
}
