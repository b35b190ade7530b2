//! Sync defects found in review, each checked against a source independent of the mirror: a
//! fresh flattening of the same model.

mod common;

use lucent_render::{GpuScene, GpuSceneOptions};
use lucent_scene::{Scene, Trs};
use lucent_vk::Context;

/// The mirror without its own check after every sync: these tests look for themselves.
fn mirror(ctx: &Context, scene: &mut Scene) -> GpuScene {
    let options = GpuSceneOptions {
        validate_after_sync: false,
        ..Default::default()
    };
    GpuScene::with_options(ctx, scene, options).expect("GpuScene")
}

fn node_named(scene: &Scene, name: &str) -> usize {
    (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some(name))
        .unwrap()
}

#[test]
fn a_sync_with_pending_node_edits_applies_them() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = mirror(&ctx, &mut scene);
    let wheel = node_named(&scene, "WheelFront");
    let body = node_named(&scene, "Body");
    let mut trs = Trs::of_node(&scene.model().doc.nodes[wheel]);
    trs.translation[0] += 0.75;
    scene.set_node_trs(wheel, trs).unwrap();
    scene.set_node_visible(body, false).unwrap();
    // No update_world_matrices: the sync must not leave these edits behind.
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert!(
        report.render_node_entries > 0,
        "nothing uploaded: {report:?}"
    );

    // What a fresh flattening of the same model says.
    let fresh = Scene::new(scene.model().clone()).unwrap();
    let nodes = gpu.read_render_nodes(&ctx).unwrap();
    let instances = gpu.read_tlas_instances(&ctx).unwrap();
    assert_eq!(nodes.len(), fresh.render_nodes().len());
    for (i, rn) in fresh.render_nodes().iter().enumerate() {
        assert_eq!(
            nodes[i].object_to_world,
            rn.world.to_mat4().to_cols_array(),
            "render node {i}"
        );
        assert_eq!(
            instances[i].transform,
            rn.world.to_rows_3x4(),
            "instance {i}"
        );
        assert_eq!(
            instances[i].blas_address == 0,
            !rn.is_visible(),
            "instance {i} active iff visible"
        );
    }
    common::assert_in_sync(&ctx, &gpu, &scene, "after the sync");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_mirror_built_with_pending_node_edits_includes_them() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let car = node_named(&scene, "Car");
    let mut trs = Trs::of_node(&scene.model().doc.nodes[car]);
    trs.translation[2] -= 2.0;
    scene.set_node_trs(car, trs).unwrap();
    let gpu = mirror(&ctx, &mut scene);
    let fresh = Scene::new(scene.model().clone()).unwrap();
    let nodes = gpu.read_render_nodes(&ctx).unwrap();
    for (i, rn) in fresh.render_nodes().iter().enumerate() {
        assert_eq!(
            nodes[i].object_to_world,
            rn.world.to_mat4().to_cols_array(),
            "render node {i}"
        );
    }
    common::assert_in_sync(&ctx, &gpu, &scene, "new mirror");
    gpu.destroy(&ctx);
    common::finish(ctx);
}
