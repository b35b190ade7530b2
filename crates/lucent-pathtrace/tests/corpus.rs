//! Smoke test over a handful of corpus models (textures, normal maps, texture transforms,
//! alpha modes, transmission, lights, points/lines, non-indexed triangles, double-sided
//! planes): 48×48 at 1 spp framed by `Camera::framing`, no validation message, finite
//! colours, some pixels hit. Skipped (with a message) when the corpus is absent, unless
//! `lucent_testdata` says the data is required; a model of the list that is missing fails.

mod common;

use std::time::Instant;

use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment, NO_HIT};
use lucent_scene::Scene;

const MODELS: &[&str] = &[
    "Box/glTF/Box.gltf",
    "BoxTextured/glTF-Embedded/BoxTextured.gltf",
    "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
    "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb",
    "TextureTransformTest/glTF/TextureTransformTest.gltf",
    "TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb",
    "LightsPunctualLamp/glTF/LightsPunctualLamp.gltf",
    "MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf",
    "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
    "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
    "TwoSidedPlane/glTF/TwoSidedPlane.gltf",
    "SimpleInstancing/glTF-Binary/SimpleInstancing.glb",
];

#[test]
fn corpus_models_render_cleanly() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    // Every model named here must be there: a missing one fails, it is not skipped.
    let paths: Vec<_> = MODELS.iter().map(|rel| corpus.file(rel)).collect();
    let ctx = common::context();
    for (rel, path) in MODELS.iter().zip(&paths) {
        let t = Instant::now();
        let scene = Scene::load(path, &Default::default()).expect("corpus model loads");
        let camera = Camera::framing(&scene, 1.0);
        let mut rig = common::Rig::new(&ctx, scene);
        let settings = PathTraceSettings {
            width: 48,
            height: 48,
            camera,
            environment: Environment::Sky,
            spp: 1,
            max_bounces: 4,
            ..Default::default()
        };
        let frame = rig.render(&ctx, &settings);
        common::dump(&frame, rel.split('/').next().unwrap_or("model"));
        let hits = frame.id.iter().filter(|&&id| id != NO_HIT).count();
        eprintln!("{rel}: {hits} of 2304 pixels hit ({:.2?})", t.elapsed());
        assert!(hits > 0, "{rel}: nothing hit");
        let nodes = rig.scene.render_nodes().len() as u32;
        assert!(
            frame.id.iter().all(|&id| id == NO_HIT || id < nodes),
            "{rel}: ids"
        );
        common::assert_clean_so_far(&ctx);
        rig.destroy(&ctx);
    }
    common::finish(ctx);
}
