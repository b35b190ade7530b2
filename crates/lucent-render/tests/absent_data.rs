//! A file naming data that is absent on purpose (a buffer without bytes) loads with a
//! warning and flattens; it fails where the data is needed — the GPU upload — with an error
//! naming the buffer, never a panic or a garbage mirror.

mod common;

use lucent_render::GpuScene;
use lucent_scene::Scene;

#[test]
fn data_absent_on_purpose_fails_where_it_is_read() {
    let Some(tests) = lucent_testdata::validator_tests() else {
        return;
    };
    // Valid glTF: its meshes read a buffer that has neither a URI nor a GLB chunk.
    let path = tests.dir().join("base/data/root/named_objects.gltf");
    let model = lucent_scene::load(&path, &Default::default()).expect("a valid file loads");
    assert!(
        model.warnings.iter().any(|w| w.contains("buffer 0")),
        "{:?}",
        model.warnings
    );
    let mut scene = Scene::new(model).expect("and flattens");
    assert!(!scene.render_nodes().is_empty());
    let ctx = common::context();
    let err = match GpuScene::new(&ctx, &mut scene) {
        Ok(gpu) => {
            gpu.destroy(&ctx);
            panic!("a mirror of geometry whose bytes are absent was built");
        }
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("buffer 0") && err.contains("unavailable"),
        "the error names the buffer: {err}"
    );
    common::finish(ctx);
}
