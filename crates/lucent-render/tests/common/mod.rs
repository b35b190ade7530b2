//! Helpers shared by the integration tests: validated contexts, a clean-teardown check, the
//! corpus, a small RNG.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use lucent_vk::{Context, ContextConfig, ValidationMessage};

/// A validated context (synchronization validation too unless LUCENT_SYNC_VALIDATE=0).
pub fn context_with(ray_tracing: bool) -> Context {
    let config = lucent_vk::ContextConfig {
        ray_tracing,
        ..lucent_vk::testing::validated_config("lucent-render-tests")
    };
    lucent_vk::testing::validated_context(config)
}

/// A validated context with ray tracing (the tests need it; lavapipe has it).
pub fn context() -> Context {
    let ctx = context_with(true);
    assert!(
        ctx.ray_tracing(),
        "ray tracing unavailable: {:?}",
        ctx.ray_tracing_unavailable_reason()
    );
    ctx
}

pub use lucent_vk::testing::assert_clean_so_far;

pub use lucent_vk::testing::finish_clean as finish;

/// SPIR-V words of a shader compiled by build.rs.
#[macro_export]
macro_rules! spirv {
    ($name:literal) => {
        lucent_vk::spirv_words(include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv")))
            .expect("valid SPIR-V")
    };
}

/// The shared corpus (`<workspace>/../shared/corpus`), or `LUCENT_CORPUS`.
pub fn corpus_dir() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("LUCENT_CORPUS") {
        let p = PathBuf::from(p);
        return p.join("manifest.json").exists().then_some(p);
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus");
    p.join("manifest.json").exists().then_some(p)
}

/// A model of the corpus the manifest expects to load.
pub struct CorpusModel {
    pub name: String,
    pub path: PathBuf,
    pub render_nodes: usize,
}

/// The loadable corpus models (`expect_load` != "fail"), by name.
pub fn corpus_models() -> Option<Vec<CorpusModel>> {
    let dir = corpus_dir()?;
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).ok()?).ok()?;
    let models = manifest["models"].as_object()?;
    Some(
        models
            .iter()
            .filter(|(_, m)| m["expect_load"] != "fail")
            .map(|(name, m)| CorpusModel {
                name: name.clone(),
                path: dir.join(m["path"].as_str().unwrap_or_default()),
                render_nodes: m["render_nodes"].as_u64().unwrap_or(0) as usize,
            })
            .collect(),
    )
}

/// Load one corpus model by name.
pub fn load_corpus(name: &str) -> Option<lucent_scene::Scene> {
    let models = corpus_models()?;
    let m = models.iter().find(|m| m.name == name)?;
    Some(lucent_scene::Scene::load(&m.path, &Default::default()).expect("corpus model loads"))
}

/// Deterministic pseudo-random numbers (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Assert the mirror is in sync with the scene.
pub fn assert_in_sync(
    ctx: &Context,
    gpu: &lucent_render::GpuScene,
    scene: &lucent_scene::Scene,
    what: &str,
) {
    let m = gpu.validate(ctx, scene).expect("validate");
    assert!(
        m.is_empty(),
        "{what}: {} mismatch(es):\n{}",
        m.len(),
        m.iter()
            .take(20)
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
}
