//! Flattening on hand-built models: the car of the design, primitive registration order and
//! deduplication, scenes, variants, visibility, instancing, lights and cameras.

mod common;

use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::doc;
use lucent_scene::{demo, FlattenOptions, Scene, Trs};
use serde_json::json as js;

fn name_of(scene: &Scene, node: u32) -> &str {
    scene.model().doc.nodes[node as usize]
        .name
        .as_deref()
        .unwrap_or("")
}

#[test]
fn the_car_flattens_to_five_render_nodes() {
    let scene = Scene::new(demo::car_model()).unwrap();
    let rn = scene.render_nodes();
    assert_eq!(rn.len(), 5);
    let names: Vec<&str> = rn.iter().map(|r| name_of(&scene, r.node)).collect();
    assert_eq!(
        names,
        ["Body", "WheelFront", "WheelRear", "Engine", "Engine"]
    );
    // The wheels share one render primitive; the body and engine parts have their own.
    assert_eq!(rn[1].render_prim, rn[2].render_prim);
    assert_ne!(rn[0].render_prim, rn[1].render_prim);
    // The engine's two render nodes share a node, one per primitive, each its own geometry.
    assert_eq!(rn[3].node, rn[4].node);
    assert_eq!((rn[3].primitive, rn[4].primitive), (0, 1));
    assert_ne!(rn[3].render_prim, rn[4].render_prim);
    assert_eq!(scene.render_primitives().len(), 4);
    // The empty root produced none, and the registry maps nodes to their render nodes.
    let root = scene.model().doc.scenes[0].nodes[0].value();
    assert!(scene.registry().render_nodes_for_node(root).is_empty());
    assert_eq!(
        scene.registry().render_nodes_for_node(rn[3].node as usize),
        3..5
    );
    assert_eq!(scene.registry().source_of(4), Some((rn[4].node, 1, 0)));
    // World = parent × local: the root is identity, so worlds are the children's TRS.
    let t = rn[1].world.cols[3];
    assert_eq!(t, [0.0, 0.38, 1.3]);
    assert!(rn
        .iter()
        .all(|r| r.is_visible() && r.skin().is_none() && r.material().is_some()));
}

#[test]
fn the_demo_adds_ground_light_and_camera() {
    let scene = Scene::new(demo::demo_model()).unwrap();
    assert_eq!(scene.render_nodes().len(), 6);
    assert_eq!(scene.lights().len(), 1);
    assert_eq!(scene.cameras().len(), 1);
    let cam = scene.cameras()[0];
    assert_eq!(cam.world.cols[3], [4.6, 2.6, 5.2]);
}

/// Two meshes whose nodes are listed in the opposite order of the meshes.
fn two_mesh_model(reverse_traversal: bool) -> lucent_scene::Model {
    let mut b = ModelBuilder::new();
    let g0 = b.add_mesh_geometry(&MeshData::cuboid([1.0; 3]));
    let g1 = b.add_mesh_geometry(&MeshData::plane(1.0));
    let m0 = b.add_mesh("A", &[(g0, None)]);
    let m1 = b.add_mesh("B", &[(g1, None)]);
    let n0 = b.add_node("UsesA", Some(m0), Trs::default());
    let n1 = b.add_node("UsesB", Some(m1), Trs::default());
    let roots = if reverse_traversal {
        [n1, n0]
    } else {
        [n0, n1]
    };
    b.add_scene("S", &roots);
    b.build()
}

#[test]
fn render_primitives_follow_mesh_order_not_traversal_order() {
    for reverse in [false, true] {
        let scene = Scene::new(two_mesh_model(reverse)).unwrap();
        let prims = scene.render_primitives();
        assert_eq!((prims[0].mesh, prims[1].mesh), (0, 1));
        for r in scene.render_nodes() {
            let mesh = scene.model().doc.nodes[r.node as usize]
                .mesh
                .unwrap()
                .value();
            assert_eq!(
                r.render_prim as usize, mesh,
                "renderPrimID is the mesh-order index"
            );
        }
    }
}

#[test]
fn primitives_with_the_same_accessors_and_mode_are_one_render_primitive() {
    let mut b = ModelBuilder::new();
    let g = b.add_mesh_geometry(&MeshData::cuboid([1.0; 3]));
    let m0 = b.add_mesh("A", &[(g, None)]);
    let m1 = b.add_mesh("SameGeometryOtherMaterial", &[(g, None)]);
    let m2 = b.add_mesh("SameAccessorsAsLines", &[(g, None)]);
    let nodes: Vec<u32> = [m0, m1, m2]
        .iter()
        .map(|&m| b.add_node("N", Some(m), Trs::default()))
        .collect();
    b.add_scene("S", &nodes);
    let mut model = b.build();
    model.doc.meshes[2].primitives[0].mode = Some(doc::Mode::Lines);
    let scene = Scene::new(model).unwrap();
    let ids: Vec<u32> = scene.render_nodes().iter().map(|r| r.render_prim).collect();
    assert_eq!(
        ids,
        vec![0, 0, 1],
        "same accessors share; another mode does not"
    );
    assert_eq!(scene.render_primitives().len(), 2);
}

#[test]
fn scene_choice_defaults_to_the_scene_property() {
    let mut b = ModelBuilder::new();
    let g = b.add_mesh_geometry(&MeshData::plane(1.0));
    let m = b.add_mesh("P", &[(g, None)]);
    let a = b.add_node("InFirst", Some(m), Trs::default());
    let c = b.add_node("InSecond", Some(m), Trs::default());
    let d = b.add_node("AlsoInSecond", Some(m), Trs::default());
    b.add_scene("First", &[a]);
    b.add_scene("Second", &[c, d]);
    let mut model = b.build();
    model.doc.scene = Some(doc::Index::new(1));
    let mut scene = Scene::new(model).unwrap();
    assert_eq!(scene.scene_index(), Some(1));
    assert_eq!(scene.render_nodes().len(), 2);
    assert!(
        scene.node_world(a as usize).is_none(),
        "a node outside the scene has no world"
    );
    scene
        .set_options(FlattenOptions {
            scene: Some(0),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(scene.render_nodes().len(), 1);
    assert!(scene
        .set_options(FlattenOptions {
            scene: Some(7),
            ..Default::default()
        })
        .is_err());
}

#[test]
fn visibility_is_inherited_from_hidden_parents() {
    let mut model = demo::car_model();
    let car = common::node_index(&model, "Car");
    model.doc.nodes[car].extensions =
        Some(serde_json::from_value(js!({"KHR_node_visibility": {"visible": false}})).unwrap());
    let mut scene = Scene::new(model).unwrap();
    assert!(scene.render_nodes().iter().all(|r| !r.is_visible()));
    scene.take_dirty();
    scene.set_node_visible(car, true).unwrap();
    scene.update_world_matrices();
    assert!(scene.render_nodes().iter().all(|r| r.is_visible()));
    assert_eq!(scene.dirty().ssbo.count(), 5);
    assert!(scene
        .model()
        .doc
        .extensions_used
        .iter()
        .any(|e| e == "KHR_node_visibility"));
}

#[test]
fn variants_pick_the_mapped_material() {
    let mut model = demo::car_model();
    let body_mesh = model
        .doc
        .meshes
        .iter()
        .position(|m| m.name.as_deref() == Some("Body"))
        .unwrap();
    model.doc.meshes[body_mesh].primitives[0].extensions = Some(
        serde_json::from_value(
            js!({"KHR_materials_variants": {"mappings": [{"material": 3, "variants": [1]}]}}),
        )
        .unwrap(),
    );
    model.doc.extensions = Some(
        serde_json::from_value(
            js!({"KHR_materials_variants": {"variants": [{"name": "a"}, {"name": "b"}]}}),
        )
        .unwrap(),
    );
    let mut scene = Scene::new(model).unwrap();
    let body = scene
        .render_nodes()
        .iter()
        .find(|r| name_of(&scene, r.node) == "Body")
        .copied()
        .unwrap();
    assert_eq!(body.material, 0);
    scene.take_dirty();
    scene
        .set_options(FlattenOptions {
            active_variant: Some(1),
            ..Default::default()
        })
        .unwrap();
    let body2 = scene
        .render_nodes()
        .iter()
        .find(|r| name_of(&scene, r.node) == "Body")
        .copied()
        .unwrap();
    assert_eq!(body2.material, 3);
    assert_eq!(
        scene.dirty().ssbo.sorted_indices(),
        vec![0],
        "only the body's render node changed"
    );
    scene
        .set_options(FlattenOptions {
            active_variant: Some(0),
            ..Default::default()
        })
        .unwrap();
    let body3 = scene
        .render_nodes()
        .iter()
        .find(|r| name_of(&scene, r.node) == "Body")
        .copied()
        .unwrap();
    assert_eq!(
        body3.material, 0,
        "an unmapped variant keeps the primitive's material"
    );
}

#[test]
fn gpu_instancing_gives_one_render_node_per_primitive_and_instance() {
    let mut model = demo::car_model();
    // Three instances for the engine (2 primitives): translations along X.
    let translations: Vec<f32> = vec![0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 20.0, 0.0, 0.0];
    let offset = model.buffers[0].len();
    model.buffers[0].extend(bytemuck::cast_slice::<f32, u8>(&translations));
    model.doc.buffers[0].byte_length = model.buffers[0].len() as u64;
    model.doc.buffer_views.push(
        serde_json::from_value(js!({"buffer": 0, "byteOffset": offset, "byteLength": 36})).unwrap(),
    );
    let view = model.doc.buffer_views.len() - 1;
    model.doc.accessors.push(
        serde_json::from_value(
            js!({"bufferView": view, "componentType": 5126, "count": 3, "type": "VEC3"}),
        )
        .unwrap(),
    );
    let acc = model.doc.accessors.len() - 1;
    let engine = common::node_index(&model, "Engine");
    model.doc.nodes[engine].extensions = Some(
        serde_json::from_value(
            js!({"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": acc}}}),
        )
        .unwrap(),
    );
    let scene = Scene::new(model).unwrap();
    assert_eq!(scene.render_nodes().len(), 3 + 2 * 3);
    let engine_rns: Vec<_> = scene
        .render_nodes()
        .iter()
        .filter(|r| r.node as usize == engine)
        .collect();
    assert_eq!(engine_rns.len(), 6);
    let xs: Vec<(u32, u32, f32)> = engine_rns
        .iter()
        .map(|r| (r.primitive, r.instance, r.world.cols[3][0]))
        .collect();
    assert_eq!(
        xs,
        vec![
            (0, 0, 0.0),
            (0, 1, 10.0),
            (0, 2, 20.0),
            (1, 0, 0.0),
            (1, 1, 10.0),
            (1, 2, 20.0)
        ]
    );
}

#[test]
fn lights_and_cameras_carry_world_transforms() {
    let mut model = demo::demo_model();
    let sun = common::node_index(&model, "Sun");
    let car = common::node_index(&model, "Car");
    // Move the sun under the car and move the car: the light follows.
    let roots = &mut model.doc.scenes[0].nodes;
    roots.retain(|r| r.value() != sun);
    model.doc.nodes[car]
        .children
        .push(doc::Index::new(sun as u32));
    let mut scene = Scene::new(model).unwrap();
    scene.take_dirty();
    scene
        .set_node_trs(
            car,
            Trs {
                translation: [0.0, 5.0, 0.0],
                ..Trs::default()
            },
        )
        .unwrap();
    scene.update_world_matrices();
    assert_eq!(scene.lights()[0].world.cols[3], [0.0, 5.0, 0.0]);
    assert!(scene.dirty().lights);
}

#[test]
fn reparsing_an_unchanged_model_leaves_everything_clean() {
    let mut scene = Scene::new(demo::demo_model()).unwrap();
    let first = scene.take_dirty();
    assert!(
        first.ssbo.is_all()
            && first.tlas.is_all()
            && first.primitives
            && first.materials
            && first.lights
    );
    scene.parse_scene().unwrap();
    assert!(scene.dirty().is_clean(), "{:?}", scene.dirty());
}

#[test]
fn primitives_changed_is_set_on_reorder_and_content_changes() {
    let mut scene = Scene::new(two_mesh_model(false)).unwrap();
    scene.take_dirty();
    // Swap the two meshes (and the nodes' references): same count, new order.
    let doc = &mut scene.model_mut().doc;
    doc.meshes.swap(0, 1);
    for n in &mut doc.nodes {
        n.mesh = n.mesh.map(|m| doc::Index::new(1 - m.value() as u32));
    }
    scene.parse_scene().unwrap();
    assert!(
        scene.dirty().primitives,
        "reordered meshes reorder the BLAS"
    );
    assert_eq!(scene.dirty().ssbo.count(), 2);
    scene.take_dirty();
    // Draw a primitive without its indices: same count and order, other content.
    let doc = &mut scene.model_mut().doc;
    doc.meshes[0].primitives[0].indices = None;
    scene.parse_scene().unwrap();
    assert!(scene.dirty().primitives);
}

#[test]
fn material_edits_flag_materials_and_only_affected_tlas_instances() {
    // Ten extra bodies keep two changed instances under the all-dirty share.
    let model = common::car_with_extra_bodies(10);
    let mut scene = Scene::new(model).unwrap();
    scene.take_dirty();
    scene.model_mut().doc.materials[1]
        .pbr_metallic_roughness
        .get_or_insert_with(Default::default)
        .roughness_factor = Some(0.1);
    scene.parse_scene().unwrap();
    let d = scene.take_dirty();
    assert!(d.materials && d.changed_materials == vec![1]);
    assert!(
        d.ssbo.is_empty() && d.tlas.is_empty(),
        "a parameter change needs no render-node or instance update"
    );

    // Tyre material becomes double-sided: its two instances (the wheels) change flags.
    scene.model_mut().doc.materials[1].double_sided = Some(true);
    scene.parse_scene().unwrap();
    let d = scene.take_dirty();
    assert!(d.ssbo.is_empty());
    assert_eq!(d.tlas.sorted_indices(), vec![1, 2]);
}

#[test]
fn light_edits_flag_lights() {
    let mut scene = Scene::new(demo::demo_model()).unwrap();
    scene.take_dirty();
    let lights = lucent_scene::extensions::lights_json_mut(&mut scene.model_mut().doc);
    lights[0]["intensity"] = js!(9.0);
    scene.parse_scene().unwrap();
    let d = scene.take_dirty();
    assert!(d.lights && !d.materials && !d.primitives && d.ssbo.is_empty());
}

#[test]
fn tangents_are_generated_for_normal_mapped_primitives_and_not_written_to_the_model() {
    let mut model = demo::car_model();
    model
        .doc
        .images
        .push(serde_json::from_value(js!({"uri": "data:image/png;base64,"})).unwrap());
    model.images.push(Default::default());
    model
        .doc
        .textures
        .push(serde_json::from_value(js!({"source": 0})).unwrap());
    model.doc.materials[0].normal_texture =
        Some(serde_json::from_value(js!({"index": 0})).unwrap());
    let accessors_before = model.doc.accessors.len();
    let scene = Scene::new(model).unwrap();
    let body = scene.render_nodes()[0];
    let g = scene
        .generated_geometry(body.render_prim as usize)
        .expect("body tangents generated");
    assert!(g.generated_tangents && !g.generated_normals);
    assert_eq!(g.tangents.len(), g.positions.len());
    for (t, n) in g.tangents.iter().zip(&g.normals) {
        let dot = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
        assert!(dot.abs() < 1e-4, "tangent orthogonal to normal");
    }
    assert!(scene.render_primitives()[body.render_prim as usize].generated_attributes);
    assert!(scene
        .generated_geometry(scene.render_nodes()[1].render_prim as usize)
        .is_none());
    assert_eq!(
        scene.model().doc.accessors.len(),
        accessors_before,
        "the model is not changed"
    );
}
