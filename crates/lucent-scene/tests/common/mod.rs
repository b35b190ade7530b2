//! Helpers shared by the scene crate's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The shared test corpus (`../shared/corpus` beside the checkout), or `LUCENT_CORPUS`.
pub fn corpus_dir() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("LUCENT_CORPUS") {
        let p = PathBuf::from(p);
        return p.join("manifest.json").exists().then_some(p);
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus");
    p.join("manifest.json").exists().then_some(p)
}

/// Models copied into the repository (licenses allow it; see tests/data/ATTRIBUTION.md).
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

pub struct CorpusModel {
    pub name: String,
    pub path: PathBuf,
    pub expect_ok: bool,
    pub render_nodes: usize,
    pub entry: serde_json::Value,
}

pub fn corpus_models() -> Option<Vec<CorpusModel>> {
    let dir = corpus_dir()?;
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    let models = manifest["models"].as_object().unwrap();
    Some(
        models
            .iter()
            .map(|(name, m)| CorpusModel {
                name: name.clone(),
                path: dir.join(m["path"].as_str().unwrap()),
                expect_ok: m["expect_load"] == "ok",
                render_nodes: m["render_nodes"].as_u64().unwrap() as usize,
                entry: m.clone(),
            })
            .collect(),
    )
}
/// Index of the node named `name` (panics when there is none).
pub fn node_index(model: &lucent_scene::Model, name: &str) -> usize {
    model
        .doc
        .nodes
        .iter()
        .position(|n| n.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no node {name:?}"))
}

/// The demo car plus `extra` copies of its body as scene roots: enough render nodes that a
/// few changed ones stay under the all-dirty share.
pub fn car_with_extra_bodies(extra: usize) -> lucent_scene::Model {
    let mut model = lucent_scene::demo::car_model();
    let body = node_index(&model, "Body");
    for k in 0..extra {
        let mut copy = model.doc.nodes[body].clone();
        copy.name = Some(format!("Extra{k}"));
        model.doc.nodes.push(copy);
        let idx = model.doc.nodes.len() as u32 - 1;
        model.doc.scenes[0]
            .nodes
            .push(lucent_scene::doc::Index::new(idx));
    }
    model
}

pub mod validator;
