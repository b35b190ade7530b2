//! Helpers shared by the scene crate's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// Models copied into the repository (licenses allow it; see tests/data/ATTRIBUTION.md).
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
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

pub mod animations;
pub mod raw;
pub mod validator;
