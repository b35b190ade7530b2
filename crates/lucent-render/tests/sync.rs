//! Sync defects found in review, each checked against a source independent of the mirror: a
//! fresh flattening of the same model, or what the glTF specification asks of a material.

mod common;

use lucent_render::{GpuScene, GpuSceneOptions};
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::editor::Edit;
use lucent_scene::{FlattenOptions, Model, Scene, Trs};
use lucent_vk::{vk, Context};
use serde_json::json;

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
            instances[i].mask() == 0,
            !rn.is_visible(),
            "instance {i} masked iff hidden"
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

/// One plane whose primitive uses material 0 (OPAQUE + transmission) by default and under
/// variant 0, material 1 (BLEND + transmission) under variant 1. Both materials are
/// see-through (no culling); only the first may skip any-hit shaders.
fn transmissive_plane() -> Model {
    let mut b = ModelBuilder::new();
    let geo = b.add_mesh_geometry(&MeshData::plane(1.0));
    let mesh = b.add_mesh("Plane", &[(geo, None)]);
    let n = b.add_node("Plane", Some(mesh), Trs::default());
    b.add_scene("S", &[n]);
    let mut model = b.build();
    let mut doc = serde_json::to_value(&model.doc).unwrap();
    let transmission = json!({ "KHR_materials_transmission": { "transmissionFactor": 1.0 } });
    doc["materials"] = json!([
        { "name": "Glass", "alphaMode": "OPAQUE", "extensions": transmission },
        { "name": "BlendedGlass", "alphaMode": "BLEND", "extensions": transmission },
    ]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc["meshes"][0]["primitives"][0]["extensions"] = json!({
        "KHR_materials_variants": { "mappings": [
            { "material": 0, "variants": [0] },
            { "material": 1, "variants": [1] },
        ] }
    });
    doc["extensions"] = json!({
        "KHR_materials_variants": { "variants": [{ "name": "clear" }, { "name": "blended" }] }
    });
    doc["extensionsUsed"] = json!(["KHR_materials_transmission", "KHR_materials_variants"]);
    model.doc = serde_json::from_value(doc).unwrap();
    model
}

/// glTF: an OPAQUE material ignores alpha (no any-hit needed), a BLEND one does not.
fn assert_opacity(ctx: &Context, gpu: &GpuScene, scene: &Scene, opaque: bool, what: &str) {
    let instances = gpu.read_tlas_instances(ctx).unwrap();
    let flags = instances[0].flags();
    assert_eq!(
        flags.contains(vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE),
        opaque,
        "{what}: instance flags {flags:?}"
    );
    assert!(
        flags.contains(vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE),
        "{what}: transmission disables culling: {flags:?}"
    );
    common::assert_in_sync(ctx, gpu, scene, what);
}

#[test]
fn a_variant_switch_between_opaque_and_blended_glass_updates_the_instance_flags() {
    let ctx = common::context();
    let mut scene = Scene::new(transmissive_plane()).unwrap();
    let mut gpu = mirror(&ctx, &mut scene);
    assert_opacity(&ctx, &gpu, &scene, true, "default material (OPAQUE)");
    for (variant, opaque) in [(1, false), (0, true), (1, false)] {
        scene
            .set_options(FlattenOptions {
                active_variant: Some(variant),
                ..scene.options()
            })
            .unwrap();
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_opacity(&ctx, &gpu, &scene, opaque, &format!("variant {variant}"));
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn assigning_blended_glass_instead_of_opaque_glass_updates_the_instance_flags() {
    let ctx = common::context();
    let mut scene = Scene::new(transmissive_plane()).unwrap();
    let mut gpu = mirror(&ctx, &mut scene);
    assert_opacity(&ctx, &gpu, &scene, true, "OPAQUE glass");
    let node = node_named(&scene, "Plane");
    for (material, opaque) in [(1, false), (0, true)] {
        scene
            .apply(Edit::AssignMaterial {
                node,
                primitive: 0,
                material: Some(material),
            })
            .unwrap();
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_opacity(&ctx, &gpu, &scene, opaque, &format!("material {material}"));
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}
