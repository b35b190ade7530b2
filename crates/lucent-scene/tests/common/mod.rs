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
pub mod validator;
