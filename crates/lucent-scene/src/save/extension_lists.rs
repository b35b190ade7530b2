//! Keeping `extensionsUsed` and `extensionsRequired` true to the document being written.
//! Edits can remove the last use of an extension (or add a new one); a file that lists an
//! extension it does not use, or uses one it does not list, fails validation.

use std::collections::BTreeSet;

use crate::doc::{self, ComponentType};
use serde_json::Value;

use super::SaveError;
use crate::extensions::gpu_instancing;

/// Has no `extensions` object anywhere: it is implied by quantized attribute types.
const KHR_MESH_QUANTIZATION: &str = "KHR_mesh_quantization";

/// Brings `extensionsUsed` and `extensionsRequired` in line with the extensions whose
/// `extensions` objects appear in the document: new ones are appended (sorted), and a
/// listed one is dropped when edits removed its last use — that is, when it appeared in
/// `loaded` (the extensions present when the file was read) and appears no more. A listed
/// extension that had no object already at load is kept, so an unedited file is written
/// as it was read. `KHR_mesh_quantization` stays while any mesh attribute is not plain float.
pub fn update_extension_lists(
    doc: &mut doc::Root,
    loaded: &BTreeSet<String>,
) -> Result<(), SaveError> {
    let mut present = extension_names(doc)?;
    let listed_quantization = doc
        .extensions_used
        .iter()
        .any(|e| e == KHR_MESH_QUANTIZATION);
    if listed_quantization && uses_quantized_attributes(doc) {
        present.insert(KHR_MESH_QUANTIZATION.to_owned());
    }
    let kept = |e: &String| present.contains(e) || !loaded.contains(e);
    doc.extensions_used = ordered_used(&doc.extensions_used, &present, kept);
    let used = &doc.extensions_used;
    doc.extensions_required = dedup(&doc.extensions_required, |e| used.contains(e));
    Ok(())
}

/// The names of every `extensions` object in the document, at any depth.
pub fn extension_names(doc: &doc::Root) -> Result<BTreeSet<String>, serde_json::Error> {
    let mut present = BTreeSet::new();
    collect_extension_names(&serde_json::to_value(doc)?, &mut present);
    Ok(present)
}

/// Adds the key of every `extensions` object at any depth. `extras` are skipped: they are
/// application data, and an "extensions" key there means nothing to glTF.
fn collect_extension_names(value: &Value, out: &mut BTreeSet<String>) {
    match value {
        Value::Object(map) => {
            for (key, child) in map {
                match (key.as_str(), child) {
                    ("extras", _) => {}
                    ("extensions", Value::Object(extensions)) => {
                        for (name, payload) in extensions {
                            out.insert(name.clone());
                            // Extension payloads nest textureInfo objects with their own
                            // extensions (clearcoatTexture + KHR_texture_transform).
                            collect_extension_names(payload, out);
                        }
                    }
                    _ => collect_extension_names(child, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| collect_extension_names(v, out)),
        _ => {}
    }
}

/// The previously listed extensions that are kept, then the new ones (sorted).
fn ordered_used(
    listed: &[String],
    present: &BTreeSet<String>,
    kept: impl Fn(&String) -> bool,
) -> Vec<String> {
    let mut used = dedup(listed, kept);
    for name in present {
        if !used.contains(name) {
            used.push(name.clone());
        }
    }
    used
}

/// The entries of `list` that pass `keep`, each once, in their first order.
fn dedup(list: &[String], keep: impl Fn(&String) -> bool) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(list.len());
    for e in list {
        if keep(e) && !out.contains(e) {
            out.push(e.clone());
        }
    }
    out
}

/// Whether a vertex attribute, morph target or GPU-instancing attribute is stored in a
/// non-float component type (what KHR_mesh_quantization permits).
fn uses_quantized_attributes(doc: &doc::Root) -> bool {
    let quantized = |index: usize| {
        doc.accessors
            .get(index)
            .is_some_and(|a| a.component_type != ComponentType::F32)
    };
    let primitives = doc.meshes.iter().flat_map(|m| &m.primitives);
    let mut accessors = primitives.flat_map(|p| {
        let base = p.attributes.values().map(|a| a.value());
        let targets = p.targets.iter().flat_map(|t| t.values().map(|a| a.value()));
        base.chain(targets).collect::<Vec<_>>()
    });
    accessors.any(quantized)
        || doc
            .nodes
            .iter()
            .any(|n| instancing_quantized(n, &quantized))
}

fn instancing_quantized(node: &doc::Node, quantized: &impl Fn(usize) -> bool) -> bool {
    let Some(Ok(instancing)) = gpu_instancing(node) else {
        return false;
    };
    let a = instancing.attributes;
    [a.translation, a.rotation, a.scale]
        .into_iter()
        .flatten()
        .any(|i| quantized(i as usize))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(json: &str) -> doc::Root {
        serde_json::from_str(json).expect("test document parses")
    }

    #[test]
    fn unused_extensions_are_dropped_and_new_ones_appended() {
        let mut d = doc(r#"{"asset":{"version":"2.0"},
            "extensionsUsed":["KHR_materials_unlit","EXT_b","KHR_texture_transform"],
            "extensionsRequired":["EXT_b","KHR_texture_transform"],
            "materials":[{"extensions":{"KHR_materials_unlit":{}, "EXT_z":{}, "EXT_a":{
                "tex":{"index":0,"extensions":{"KHR_texture_transform":{}}}}},
                "extras":{"extensions":{"NOT_AN_EXTENSION":{}}}}]}"#);
        // EXT_b was used when the file was read and is gone now; EXT_listed never was.
        let loaded: BTreeSet<String> = ["EXT_b".to_owned()].into();
        d.extensions_used.push("EXT_listed".into());
        update_extension_lists(&mut d, &loaded).expect("serializes");
        assert_eq!(
            d.extensions_used,
            [
                "KHR_materials_unlit",
                "KHR_texture_transform",
                "EXT_listed",
                "EXT_a",
                "EXT_z"
            ]
        );
        assert_eq!(d.extensions_required, ["KHR_texture_transform"]);
    }

    #[test]
    fn mesh_quantization_stays_while_attributes_are_quantized() {
        let json = r#"{"asset":{"version":"2.0"},
            "extensionsUsed":["KHR_mesh_quantization"],
            "extensionsRequired":["KHR_mesh_quantization"],
            "accessors":[{"componentType":COMPONENT,"type":"VEC3","count":1}],
            "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#;
        let mut quantized = doc(&json.replace("COMPONENT", "5122"));
        let loaded = BTreeSet::new();
        update_extension_lists(&mut quantized, &loaded).expect("serializes");
        assert_eq!(quantized.extensions_required, ["KHR_mesh_quantization"]);
        let mut float = doc(&json.replace("COMPONENT", "5126"));
        let loaded: BTreeSet<String> = ["KHR_mesh_quantization".to_owned()].into();
        update_extension_lists(&mut float, &loaded).expect("serializes");
        assert!(float.extensions_used.is_empty() && float.extensions_required.is_empty());
    }
}
