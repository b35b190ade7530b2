//! On a context without ray tracing the mirror still holds all raster data and syncs.

mod common;

use lucent_render::{GpuScene, TlasOp};
use lucent_scene::{Scene, Trs};

#[test]
fn mirror_works_without_ray_tracing() {
    let ctx = common::context_with(false);
    assert!(!ctx.ray_tracing());
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    assert!(gpu.tlas().is_none());
    assert!(gpu.tlas_instances().is_empty());
    assert_eq!(gpu.blas_address(0), 0);
    assert!(gpu
        .geometry()
        .records()
        .iter()
        .all(|r| r.flags == 0 && r.positions != 0));
    common::assert_in_sync(&ctx, &gpu, &scene, "initial");

    let n = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some("WheelRear"))
        .unwrap();
    let mut trs = Trs::of_node(&scene.model().doc.nodes[n]);
    trs.translation[2] -= 0.3;
    scene.set_node_trs(n, trs).unwrap();
    scene.update_world_matrices();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(report.render_node_entries, 1, "the wheel alone");
    assert_eq!(report.tlas_op, TlasOp::None);
    assert_eq!(report.tlas_instances, 0);
    common::assert_in_sync(&ctx, &gpu, &scene, "after edit");

    scene.model_mut().doc.materials[0].double_sided = Some(true);
    scene.parse_scene().unwrap();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(report.material_entries, 1);
    common::assert_in_sync(&ctx, &gpu, &scene, "after material edit");

    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// Skinned geometry without ray tracing: deformed by the compute pass (no BLAS, no
/// acceleration-structure barriers), in sync after a pose.
#[test]
fn deformation_works_without_ray_tracing() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = common::context_with(false);
    let mut scene = Scene::load(&corpus.model("CesiumMan").path, &Default::default()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    assert_eq!(gpu.deformation_count(), 1);
    assert_eq!(gpu.deformation_blas_address(0), 0);
    common::assert_in_sync(&ctx, &gpu, &scene, "bind pose");
    let joint = scene.model().doc.skins[0].joints[1].value();
    let mut trs = Trs::of_node(&scene.model().doc.nodes[joint]);
    trs.rotation = glam::Quat::from_rotation_x(0.7).to_array();
    scene.set_node_trs(joint, trs).unwrap();
    scene.update_world_matrices();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(report.deformed, 1, "{report:?}");
    assert_eq!(report.deformed_blas_refit + report.deformed_blas_rebuilt, 0);
    assert_eq!(report.tlas_op, TlasOp::None);
    common::assert_in_sync(&ctx, &gpu, &scene, "posed");
    gpu.destroy(&ctx);
    common::finish(ctx);
}
