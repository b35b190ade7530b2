//! Every loadable corpus model (manifest `expect_load: "ok"`) rendered at 48x48 through
//! `Camera::framing`: no validation messages, finite colours, something covered.
//! Skipped when the corpus is absent, unless `lucent_testdata` says the data is required.

mod common;

use std::time::Instant;

use lucent_raster::{RasterRenderer, RasterSettings};
use lucent_render::view::{Camera, NO_HIT};
use lucent_render::GpuScene;
use lucent_scene::Scene;

#[test]
fn corpus_models_render() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let models: Vec<_> = corpus.loadable().collect();
    let ctx = common::context();
    let mut raster = RasterRenderer::new(&ctx).expect("rasterizer");
    let start = Instant::now();
    let mut uncovered = Vec::new();
    for m in models.iter().copied() {
        let (name, path) = (&m.name, &m.path);
        let t0 = Instant::now();
        let mut scene =
            Scene::load(path, &Default::default()).unwrap_or_else(|e| panic!("{name}: loads: {e}"));
        let gpu = GpuScene::new(&ctx, &mut scene).unwrap_or_else(|e| panic!("{name}: {e}"));
        let settings = RasterSettings::new(48, 48, Camera::framing(&scene, 1.0));
        let frame = raster
            .render(&ctx, &gpu, &scene, &settings)
            .unwrap_or_else(|e| panic!("{name}: render: {e}"));
        gpu.destroy(&ctx);
        assert!(
            frame.color.iter().flatten().all(|v| v.is_finite()),
            "{name}: non-finite colour"
        );
        let covered = frame.id.iter().filter(|&&i| i != NO_HIT).count();
        let nodes = scene.render_nodes().len();
        assert!(frame
            .id
            .iter()
            .all(|&i| i == NO_HIT || (i as usize) < nodes));
        if covered == 0 {
            uncovered.push(name.clone());
        }
        common::dump(&frame, &format!("corpus_{name}"));
        common::assert_clean_so_far(&ctx);
        println!(
            "{name}: {covered} px covered, {nodes} render nodes, {:.0} ms",
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    println!(
        "{} models in {:.1} s",
        models.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(uncovered.is_empty(), "nothing covered in: {uncovered:?}");
    raster.destroy(&ctx);
    common::finish(ctx);
}
