//! The editor: each edit changes the model only, leaves exactly the dirty flags the table of
//! the design asks for, keeps every index valid, and can be undone exactly.

mod common;

use lucent_scene::editor::{Edit, EditOp, NodeRef, ScriptEdit};
use lucent_scene::synthetic::SplitMix;
use lucent_scene::{demo, doc, validate, Model, Scene};
use serde_json::json as js;

fn node_named(scene: &Scene, name: &str) -> usize {
    scene.resolve_node(&NodeRef::Name(name.into())).unwrap()
}

/// The car plus twenty extra bodies, flattened, with the load's dirty flags taken.
fn big_car() -> Scene {
    let mut scene = Scene::new(common::car_with_extra_bodies(20)).unwrap();
    scene.take_dirty();
    scene
}

fn snapshot(model: &Model) -> (serde_json::Value, Vec<Vec<u8>>) {
    (
        serde_json::to_value(&model.doc).unwrap(),
        model.buffers.clone(),
    )
}

/// The render nodes equal those of a fresh flattening of the model saved and loaded again.
fn assert_matches_fresh_flattening(scene: &Scene) {
    let glb = lucent_scene::save::to_glb_bytes(scene.model(), &Default::default()).expect("saves");
    let reloaded =
        lucent_scene::load_from_slice(&glb, std::path::Path::new("."), &Default::default())
            .expect("reloads");
    let fresh = Scene::with_options(reloaded, scene.options()).unwrap();
    assert_eq!(
        bytemuck::cast_slice::<_, u8>(scene.render_nodes()),
        bytemuck::cast_slice::<_, u8>(fresh.render_nodes()),
        "render nodes equal a fresh flattening"
    );
    assert_eq!(scene.render_primitives(), fresh.render_primitives());
    assert_eq!(
        scene.lights(),
        fresh.lights(),
        "lights equal a fresh flattening"
    );
    assert_eq!(
        scene.cameras(),
        fresh.cameras(),
        "cameras equal a fresh flattening"
    );
    for n in 0..scene.model().doc.nodes.len() {
        assert_eq!(
            scene.node_world(n),
            fresh.node_world(n),
            "world of node {n}"
        );
        assert_eq!(
            scene.node_visible(n),
            fresh.node_visible(n),
            "visibility of node {n}"
        );
        assert_eq!(
            scene.node_parent(n),
            fresh.node_parent(n),
            "parent of node {n}"
        );
        assert_eq!(
            scene.registry().render_nodes_for_node(n),
            fresh.registry().render_nodes_for_node(n),
            "render nodes of node {n}"
        );
    }
}

// --- One test per row of the dirty-flag table -------------------------------------------

#[test]
fn set_trs_marks_the_subtree_render_nodes_surgically() {
    let mut scene = big_car();
    let car = node_named(&scene, "Car");
    scene
        .apply(Edit::Translate {
            node: car,
            offset: [1.0, 0.0, 0.0],
        })
        .unwrap();
    let d = scene.take_dirty();
    assert_eq!(
        d.ssbo.sorted_indices(),
        vec![0, 1, 2, 3, 4],
        "the car's five render nodes"
    );
    assert_eq!(d.tlas.sorted_indices(), vec![0, 1, 2, 3, 4]);
    assert!(!d.primitives && !d.materials);
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn add_empty_node_changes_nothing_on_the_gpu() {
    let mut scene = big_car();
    let before = scene.render_nodes().to_vec();
    let car = node_named(&scene, "Car");
    let r = scene
        .apply(Edit::AddNode {
            parent: Some(car),
            name: Some("Empty".into()),
        })
        .unwrap();
    let d = scene.take_dirty();
    assert!(d.is_clean(), "{d:?}");
    assert_eq!(scene.render_nodes(), &before[..]);
    assert_eq!(r.created_node, Some(scene.model().doc.nodes.len() - 1));
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn duplicate_appends_delete_and_merge_rebuild_everything() {
    let mut scene = big_car();
    let wheel = node_named(&scene, "WheelFront");
    scene.apply(Edit::Duplicate { node: wheel }).unwrap();
    let d = scene.take_dirty();
    assert_eq!(scene.render_nodes().len(), 26);
    assert_eq!(
        (d.ssbo.sorted_indices(), d.tlas.sorted_indices()),
        (vec![25], vec![25]),
        "only the copy's render node, appended after the others"
    );
    assert!(
        !d.primitives && !d.materials,
        "geometry and materials reused"
    );
    assert_matches_fresh_flattening(&scene);

    scene.apply(Edit::Delete { node: wheel }).unwrap();
    let d = scene.take_dirty();
    assert!(d.ssbo.is_all() && d.tlas.is_all() && !d.primitives);
    assert_eq!(scene.render_nodes().len(), 25);

    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    scene
        .apply(Edit::MergeScene {
            path: corpus.file("Box/glTF/Box.gltf"),
        })
        .unwrap();
    let d = scene.take_dirty();
    assert!(
        d.ssbo.is_all() && d.tlas.is_all() && d.primitives && d.materials,
        "new geometry and materials"
    );
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn reparent_marks_only_the_moved_subtree() {
    let mut scene = big_car();
    let engine = node_named(&scene, "Engine");
    let front = node_named(&scene, "WheelFront");
    scene
        .apply(Edit::Reparent {
            node: engine,
            parent: Some(front),
            keep_world: false,
        })
        .unwrap();
    let d = scene.take_dirty();
    assert_eq!(
        d.ssbo.sorted_indices(),
        vec![3, 4],
        "the engine's two render nodes, at unchanged indices"
    );
    assert_eq!(d.tlas.sorted_indices(), vec![3, 4]);
    assert_matches_fresh_flattening(&scene);

    // Keeping the world transform moves nothing.
    let car = node_named(&scene, "Car");
    scene
        .apply(Edit::Reparent {
            node: engine,
            parent: Some(car),
            keep_world: true,
        })
        .unwrap();
    let d = scene.take_dirty();
    for &i in d.ssbo.indices() {
        let a = scene.render_nodes()[i as usize].world.to_mat4();
        let fresh = Scene::new(scene.model().clone()).unwrap();
        assert!(a.abs_diff_eq(fresh.render_nodes()[i as usize].world.to_mat4(), 1e-5));
    }
    // Cycles are refused and change nothing.
    let before = snapshot(scene.model());
    assert!(scene
        .apply(Edit::Reparent {
            node: car,
            parent: Some(engine),
            keep_world: false
        })
        .is_err());
    assert_eq!(snapshot(scene.model()), before);
}

#[test]
fn assigning_a_material_splits_the_shared_mesh_without_new_geometry() {
    let mut scene = big_car();
    let front = node_named(&scene, "WheelFront");
    let rear = node_named(&scene, "WheelRear");
    let prims_before = scene.render_primitives().to_vec();
    scene
        .apply(Edit::AssignMaterial {
            node: front,
            primitive: 0,
            material: Some(0),
        })
        .unwrap();
    let d = scene.take_dirty();
    assert!(
        !d.primitives,
        "the split mesh reuses the accessors: no new BLAS"
    );
    assert_eq!(scene.render_primitives(), &prims_before[..]);
    assert_eq!(
        d.ssbo.sorted_indices(),
        vec![1],
        "only the front wheel's render node"
    );
    assert!(
        d.tlas.is_empty(),
        "paint and tyre have the same instance flags"
    );
    assert_ne!(
        scene.model().doc.nodes[front].mesh,
        scene.model().doc.nodes[rear].mesh
    );
    assert_eq!(
        scene.render_nodes()[2].material,
        1,
        "the rear wheel keeps its material"
    );

    // Merge back: the front wheel returns to the shared mesh, the orphan is removed.
    scene
        .apply(Edit::AssignMaterial {
            node: front,
            primitive: 0,
            material: Some(1),
        })
        .unwrap();
    scene.take_dirty();
    let meshes = scene.model().doc.meshes.len();
    scene.apply(Edit::MergeMesh { node: front }).unwrap();
    let d = scene.take_dirty();
    assert_eq!(scene.model().doc.meshes.len(), meshes - 1);
    assert_eq!(
        scene.model().doc.nodes[front].mesh,
        scene.model().doc.nodes[rear].mesh
    );
    assert!(
        !d.primitives && d.ssbo.is_empty(),
        "nothing the GPU sees changed: {d:?}"
    );
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn material_parameters_upload_materials_and_touch_flags_only_for_cull_or_opacity() {
    let mut scene = big_car();
    scene
        .apply(Edit::SetMaterial {
            material: 1,
            patch: js!({"pbrMetallicRoughness": {"roughnessFactor": 0.2}}),
        })
        .unwrap();
    let d = scene.take_dirty();
    assert!(
        d.materials && d.changed_materials == vec![1] && d.ssbo.is_empty() && d.tlas.is_empty()
    );
    assert_eq!(scene.model().doc.materials[1].pbr().roughness_factor(), 0.2);

    scene
        .apply(Edit::SetMaterial {
            material: 1,
            patch: js!({"doubleSided": true}),
        })
        .unwrap();
    let d = scene.take_dirty();
    assert!(d.ssbo.is_empty());
    assert_eq!(
        d.tlas.sorted_indices(),
        vec![1, 2],
        "the two wheels' instance flags"
    );
    assert_matches_fresh_flattening(&scene);

    assert!(scene
        .apply(Edit::SetMaterial {
            material: 1,
            patch: js!({"alphaMode": "SHINY"})
        })
        .is_err());
    assert!(scene
        .apply(Edit::SetMaterial {
            material: 99,
            patch: js!({})
        })
        .is_err());
}

#[test]
fn visibility_marks_the_subtree() {
    let mut scene = big_car();
    let car = node_named(&scene, "Car");
    scene
        .apply(Edit::SetVisible {
            node: car,
            visible: false,
        })
        .unwrap();
    let d = scene.take_dirty();
    assert_eq!(d.ssbo.sorted_indices(), vec![0, 1, 2, 3, 4]);
    assert_eq!(d.tlas.sorted_indices(), vec![0, 1, 2, 3, 4]);
    assert!(scene.render_nodes()[..5].iter().all(|r| !r.is_visible()));
    assert!(scene.render_nodes()[5..].iter().all(|r| r.is_visible()));
    assert_matches_fresh_flattening(&scene);
}

// --- Edits in detail ----------------------------------------------------------------------

#[test]
fn undo_and_redo_restore_the_model_exactly() {
    let mut scene = big_car();
    let original = snapshot(scene.model());
    let car = node_named(&scene, "Car");
    let engine = node_named(&scene, "Engine");
    let edits = vec![
        Edit::Translate {
            node: car,
            offset: [0.0, 1.0, 0.0],
        },
        Edit::SetVisible {
            node: engine,
            visible: false,
        },
        Edit::Rename {
            node: car,
            name: Some("Truck".into()),
        },
        Edit::Duplicate { node: car },
        Edit::Delete { node: engine },
        Edit::AddNode {
            parent: None,
            name: None,
        },
        Edit::Reparent {
            node: 5,
            parent: None,
            keep_world: true,
        },
        Edit::SetMaterial {
            material: 0,
            patch: js!({"emissiveFactor": [1, 0, 0]}),
        },
        Edit::AssignMaterial {
            node: 2,
            primitive: 0,
            material: None,
        },
        Edit::Compact,
    ];
    let mut states = vec![original.clone()];
    for e in edits {
        scene.apply(e).unwrap();
        states.push(snapshot(scene.model()));
        validate::validate_model(scene.model()).unwrap();
    }
    while scene.undo().unwrap() {
        states.pop();
        assert_eq!(&snapshot(scene.model()), states.last().unwrap());
        assert_matches_fresh_flattening(&scene);
    }
    assert_eq!(snapshot(scene.model()), original);
    let mut redone = 0;
    while scene.redo().unwrap() {
        redone += 1;
    }
    assert_eq!(redone, 10);
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn duplicate_shares_definitions_copies_skins_and_animation_channels() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let m = corpus.model("RiggedSimple");
    let mut scene = Scene::load(&m.path, &Default::default()).unwrap();
    let doc = &scene.model().doc;
    let root = doc.scenes[0].nodes[0].value();
    let (skins, meshes, channels) = (
        doc.skins.len(),
        doc.meshes.len(),
        doc.animations[0].channels.len(),
    );
    let r = scene.apply(Edit::Duplicate { node: root }).unwrap();
    let copy = r.created_node.unwrap();
    let doc = &scene.model().doc;
    assert_eq!(doc.meshes.len(), meshes, "meshes are shared");
    assert_eq!(
        doc.skins.len(),
        skins + 1,
        "the skinned subtree got its own skin"
    );
    let new_skin = &doc.skins[skins];
    assert!(
        new_skin.joints.iter().all(|j| j.value() >= copy),
        "its joints are the copies"
    );
    assert_eq!(
        doc.animations[0].channels.len(),
        channels * 2,
        "channels duplicated onto the copies"
    );
    assert!(
        doc.nodes[copy]
            .name
            .as_deref()
            .unwrap_or("")
            .ends_with(".001")
            || doc.nodes[copy].name.is_none()
    );
    assert_eq!(scene.render_nodes().len(), 2);
    validate::validate_model(scene.model()).unwrap();
}

#[test]
fn delete_remaps_skins_animations_and_scenes() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let m = corpus.model("BoxAnimated");
    let mut scene = Scene::load(&m.path, &Default::default()).unwrap();
    let animated: Vec<usize> = scene.model().doc.animations[0]
        .channels
        .iter()
        .filter_map(|c| c.target.node.map(doc::Index::value))
        .collect();
    let victim = animated[0];
    scene.apply(Edit::Delete { node: victim }).unwrap();
    validate::validate_model(scene.model()).unwrap();
    let doc = &scene.model().doc;
    for a in &doc.animations {
        assert!(!a.channels.is_empty());
        for c in &a.channels {
            assert!(c.target.node.is_some_and(|n| n.value() < doc.nodes.len()));
            assert!(c.sampler.value() < a.samplers.len());
        }
    }
    // A skin that loses a joint is removed and its mesh falls back to unskinned.
    let m = corpus.model("RiggedSimple");
    let mut scene = Scene::load(&m.path, &Default::default()).unwrap();
    let joint = scene.model().doc.skins[0].joints[1].value();
    let r = scene.apply(Edit::Delete { node: joint }).unwrap();
    assert!(r.notes.iter().any(|n| n.contains("skin 0")));
    assert!(scene.model().doc.skins.is_empty());
    assert!(scene.render_nodes().iter().all(|rn| rn.skin().is_none()));
    validate::validate_model(scene.model()).unwrap();
    scene.undo().unwrap();
    assert_eq!(scene.model().doc.skins.len(), 1);
}

#[test]
fn merge_scene_appends_everything_under_a_root_named_after_the_file() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let mut scene = big_car();
    let before = snapshot(scene.model());
    let path = corpus.file("MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf");
    let other = lucent_scene::load(&path, &Default::default()).unwrap();
    let r = scene
        .apply(Edit::MergeScene { path: path.clone() })
        .unwrap();
    let root = r.created_node.unwrap();
    let doc = &scene.model().doc;
    assert_eq!(
        doc.nodes[root].name.as_deref(),
        Some("MaterialsVariantsShoe")
    );
    assert!(doc.scenes[0].nodes.iter().any(|n| n.value() == root));
    assert_eq!(doc.materials.len(), 4 + other.doc.materials.len());
    assert_eq!(doc.images.len(), other.doc.images.len());
    assert!(lucent_scene::extensions::variant_names(doc).len() >= 3);
    validate::validate_model(scene.model()).unwrap();
    let variant_scene = Scene::with_options(
        scene.model().clone(),
        lucent_scene::FlattenOptions {
            active_variant: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    let shoe: Vec<_> = variant_scene
        .render_nodes()
        .iter()
        .filter(|r| r.node as usize > 25)
        .collect();
    assert!(
        shoe.iter().all(|r| r.material as usize >= 4),
        "variant mappings point at the merged materials"
    );
    scene.undo().unwrap();
    assert_eq!(snapshot(scene.model()), before);
}

#[test]
fn compact_removes_unreferenced_data_and_bytes() {
    let mut scene = big_car();
    let engine = node_named(&scene, "Engine");
    let bytes_before: usize = scene.model().buffers.iter().map(Vec::len).sum();
    scene.apply(Edit::Delete { node: engine }).unwrap();
    let r = scene.apply(Edit::Compact).unwrap();
    let doc = &scene.model().doc;
    assert_eq!(doc.meshes.len(), 2, "the engine mesh is gone");
    assert_eq!(doc.materials.len(), 2, "the engine's materials are gone");
    let bytes_after: usize = scene.model().buffers.iter().map(Vec::len).sum();
    assert!(bytes_after < bytes_before, "{bytes_after} < {bytes_before}");
    assert!(r.notes[0].contains("removed"));
    validate::validate_model(scene.model()).unwrap();
    assert_eq!(scene.render_nodes().len(), 23);
    assert_matches_fresh_flattening(&scene);
}

#[test]
fn script_edits_address_nodes_by_index_name_and_path() {
    let mut scene = big_car();
    let script: Vec<ScriptEdit> = serde_json::from_value(js!([
        {"op": "translate", "node": "Car/WheelFront", "offset": [0, 0, 1]},
        {"op": "set_visible", "node": 2, "visible": false},
        {"op": "rename", "node": "Engine", "name": "Motor"},
        {"op": "set_trs", "node": "Motor", "scale": [2, 2, 2]},
    ]))
    .unwrap();
    for e in &script {
        scene.apply_script(e).unwrap();
    }
    assert!(scene.resolve_node(&NodeRef::Name("Motor".into())).is_ok());
    let err = scene
        .apply_script(&EditOp::Delete {
            node: NodeRef::Name("Nope".into()),
        })
        .unwrap_err();
    assert!(err.to_string().contains("\"Nope\""), "{err}");
    let err = scene
        .apply_script(&EditOp::Delete {
            node: NodeRef::Index(999),
        })
        .unwrap_err();
    assert!(err.to_string().contains("999"), "{err}");
    let bad: Result<Vec<ScriptEdit>, _> =
        serde_json::from_value(js!([{"op": "explode", "node": 1}]));
    assert!(bad.is_err());
}

#[test]
fn a_non_decomposable_matrix_is_kept_and_reported() {
    let mut scene = big_car();
    let body = node_named(&scene, "Body");
    // A shear: no TRS form.
    let shear = [
        1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let r = scene
        .apply(Edit::SetMatrix {
            node: body,
            matrix: shear,
        })
        .unwrap();
    assert!(r.notes.iter().any(|n| n.contains("not decomposable")));
    let r = scene
        .apply(Edit::SetTrs {
            node: body,
            translation: Some([0.0, 3.0, 0.0]),
            rotation: None,
            scale: None,
        })
        .unwrap();
    assert!(r.notes.iter().any(|n| n.contains("kept")));
    let m = scene.model().doc.nodes[body]
        .matrix
        .clone()
        .expect("still a matrix");
    assert_eq!((m[4], m[13]), (0.5, 3.0));
}

// --- Random edit sequences ----------------------------------------------------------------

fn random_edit(rng: &mut SplitMix, scene: &Scene) -> Edit {
    let doc = &scene.model().doc;
    let n = doc.nodes.len().max(1);
    let node = rng.below(n as u64) as usize;
    let other = rng.below(n as u64) as usize;
    match rng.below(12) {
        0 | 1 => Edit::SetTrs {
            node,
            translation: Some([rng.range(-2.0, 2.0), 0.0, 1.0]),
            rotation: Some(rng.unit_quat()),
            scale: None,
        },
        2 => Edit::Translate {
            node,
            offset: [0.5, 0.0, 0.0],
        },
        3 => Edit::SetVisible {
            node,
            visible: rng.below(2) == 0,
        },
        4 => Edit::Rename {
            node,
            name: Some(format!("n{}", rng.below(100))),
        },
        5 => Edit::Duplicate { node },
        6 if n > 3 => Edit::Delete { node },
        7 => Edit::AddNode {
            parent: (rng.below(2) == 0).then_some(node),
            name: None,
        },
        8 => Edit::Reparent {
            node,
            parent: (rng.below(3) != 0).then_some(other),
            keep_world: rng.below(2) == 0,
        },
        9 if !doc.materials.is_empty() => Edit::SetMaterial {
            material: rng.below(doc.materials.len() as u64) as usize,
            patch: js!({"doubleSided": rng.below(2) == 0, "pbrMetallicRoughness": {"metallicFactor": rng.unit()}}),
        },
        10 => match doc.nodes[node].mesh {
            Some(m) => Edit::AssignMaterial {
                node,
                primitive: rng.below(doc.meshes[m.value()].primitives.len() as u64) as usize,
                material: (!doc.materials.is_empty())
                    .then(|| rng.below(doc.materials.len() as u64) as usize),
            },
            None => Edit::MergeMesh { node },
        },
        11 if rng.below(8) == 0 => Edit::Compact,
        _ => Edit::Translate {
            node,
            offset: [0.0, 0.1, 0.0],
        },
    }
}

fn run_random_edits(mut scene: Scene, seed: u64, steps: usize) {
    let original = snapshot(scene.model());
    let mut rng = SplitMix::new(seed);
    let mut applied = 0;
    for step in 0..steps {
        let r = rng.below(10);
        if r == 0 {
            scene.undo().unwrap();
        } else if r == 1 {
            scene.redo().unwrap();
        } else {
            let edit = random_edit(&mut rng, &scene);
            let before = snapshot(scene.model());
            match scene.apply(edit.clone()) {
                Ok(_) => applied += 1,
                // Refused edits (a cycle, no equivalent mesh, …) must change nothing.
                Err(_) => assert_eq!(
                    snapshot(scene.model()),
                    before,
                    "step {step}: refused {edit:?} changed the model"
                ),
            }
        }
        validate::validate_model(scene.model())
            .unwrap_or_else(|e| panic!("step {step}: dangling index: {e}"));
        if step % 10 == 0 || step + 1 == steps {
            assert_matches_fresh_flattening(&scene);
        }
    }
    assert!(applied > steps / 2);
    while scene.undo().unwrap() {}
    assert_eq!(
        snapshot(scene.model()),
        original,
        "undoing everything returns the original model exactly"
    );
}

#[test]
fn random_edit_sequences_on_the_demo_and_synthetic_scenes() {
    run_random_edits(Scene::new(demo::demo_model()).unwrap(), 7, 300);
    let model =
        lucent_scene::synthetic::synthetic_scene(&lucent_scene::synthetic::SyntheticParams {
            seed: 3,
            ..lucent_scene::synthetic::SyntheticParams::with_nodes(60)
        });
    run_random_edits(Scene::new(model).unwrap(), 11, 300);
}

#[test]
fn random_edit_sequences_on_corpus_models() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    for (k, name) in [
        "CesiumMilkTruck",
        "BrainStem",
        "SimpleInstancing",
        "MaterialsVariantsShoe",
        "InterpolationTest",
        "RiggedSimple",
    ]
    .iter()
    .enumerate()
    {
        let m = corpus.model(name);
        run_random_edits(
            Scene::load(&m.path, &Default::default()).unwrap(),
            100 + k as u64,
            150,
        );
    }
}

#[test]
fn files_saved_after_random_edits_pass_the_validator() {
    // The glTF-Validator runs on corpus files here: when it is required, so is the corpus.
    let Some(corpus) = lucent_testdata::corpus_needed_by(common::validator::requirement()) else {
        return;
    };
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("edited");
    let _ = std::fs::remove_dir_all(&dir);
    let mut saved = Vec::new();
    let names = [
        "CesiumMilkTruck",
        "BrainStem",
        "SimpleInstancing",
        "MaterialsVariantsShoe",
        "RiggedSimple",
        "AnimatedMorphCube",
        "Duck",
    ];
    for (k, name) in names.iter().enumerate() {
        let m = corpus.model(name);
        let mut scene = Scene::load(&m.path, &Default::default()).unwrap();
        let mut rng = SplitMix::new(500 + k as u64);
        for _ in 0..60 {
            let edit = random_edit(&mut rng, &scene);
            let _ = scene.apply(edit);
        }
        for ext in ["gltf", "glb"] {
            let path = dir.join(name).join(format!("{name}.{ext}"));
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            lucent_scene::save::save(scene.model(), &path, &Default::default()).unwrap();
            saved.push((m, path));
        }
    }
    let paths: Vec<_> = saved.iter().map(|(_, p)| p.clone()).collect();
    let Some(reports) = common::validator::validate(&paths) else {
        eprintln!("skipped: no glTF-Validator (run scripts/setup.sh)");
        return;
    };
    let mut failures = Vec::new();
    for ((m, path), report) in saved.iter().zip(&reports) {
        let allowed: std::collections::BTreeSet<String> = m.entry["validator"]["codes"]
            .as_object()
            .into_iter()
            .flat_map(|c| c.keys())
            .filter(|c| c.starts_with("E:"))
            .cloned()
            .collect();
        let new: Vec<_> = report
            .error_codes()
            .into_iter()
            .filter(|c| !allowed.contains(c))
            .collect();
        if !new.is_empty() || report.fatal.is_some() {
            failures.push(format!(
                "{}: new errors {new:?} {:?}",
                path.display(),
                report.fatal
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Saves as .gltf and .glb into `dir`, reloads both and flattens them: the editor never
/// writes a file it cannot read back.
fn saves_and_reloads(scene: &Scene, dir: &std::path::Path, what: &str) {
    for ext in ["gltf", "glb"] {
        let path = dir.join(format!("emptied.{ext}"));
        lucent_scene::save::save(scene.model(), &path, &Default::default())
            .unwrap_or_else(|e| panic!("{what}: saving .{ext}: {e}"));
        let model = lucent_scene::load::load(&path, &Default::default())
            .unwrap_or_else(|e| panic!("{what}: the saved .{ext} does not load: {e}"));
        Scene::new(model)
            .unwrap_or_else(|e| panic!("{what}: the saved .{ext} does not flatten: {e}"));
    }
}

#[test]
fn deleting_every_node_mesh_and_material_still_saves_a_file_that_loads() {
    let mut models = vec![("demo".to_owned(), demo::car_model())];
    if let Some(corpus) = lucent_testdata::corpus() {
        for m in corpus.loadable() {
            models.push((
                m.name.clone(),
                lucent_scene::load::load(&m.path, &Default::default()).unwrap(),
            ));
        }
    }
    let dir = std::env::temp_dir().join(format!("lucent-emptied-{}", std::process::id()));
    for (name, model) in models {
        let mut scene = Scene::new(model).unwrap();
        // The data-loss bug of issue 10: the only node of a scene deleted.
        while !scene.model().doc.nodes.is_empty() {
            scene.apply(Edit::Delete { node: 0 }).unwrap();
            let sub = dir.join(&name);
            std::fs::create_dir_all(&sub).unwrap();
            if scene.model().doc.nodes.is_empty() {
                saves_and_reloads(&scene, &sub, &format!("{name} without nodes"));
            }
        }
        assert!(
            scene.model().doc.scenes.iter().all(|s| s.nodes.is_empty()),
            "{name}: no scene keeps a root"
        );
        // Compact removes what no node refers to: every mesh and material.
        scene.apply(Edit::Compact).unwrap();
        let doc = &scene.model().doc;
        assert!(
            doc.meshes.is_empty() && doc.materials.is_empty(),
            "{name}: compacted"
        );
        saves_and_reloads(&scene, &dir.join(&name), &format!("{name} compacted"));
        // And undo brings the model back whole.
        while scene.undo().unwrap() {}
        assert!(!scene.model().doc.nodes.is_empty(), "{name}: undone");
        validate::validate_model(scene.model()).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_undo_history_keeps_at_most_its_limit() {
    let mut scene = Scene::new(demo::car_model()).unwrap();
    scene.history_mut().set_limit(3);
    let before: Vec<_> = (0..5)
        .map(|i| {
            let t = scene.model().doc.nodes[0].translation;
            scene
                .apply(Edit::Translate {
                    node: 0,
                    offset: [1.0 + i as f32, 0.0, 0.0],
                })
                .unwrap();
            t
        })
        .collect();
    assert_eq!(scene.history().len(), 3);
    for _ in 0..3 {
        assert!(scene.undo().unwrap());
    }
    assert!(!scene.undo().unwrap(), "older steps are forgotten");
    assert_eq!(scene.model().doc.nodes[0].translation, before[2]);
}

/// The pointers of every KHR_animation_pointer channel of the model, in order.
fn pointers(scene: &Scene) -> Vec<String> {
    scene
        .model()
        .doc
        .animations
        .iter()
        .flat_map(|a| &a.channels)
        .filter_map(|c| {
            let ext = c.target.extensions.as_ref()?.get("KHR_animation_pointer")?;
            Some(ext.get("pointer")?.as_str()?.to_owned())
        })
        .collect()
}

#[test]
fn animation_pointer_channels_are_remapped_by_edits_and_round_trip() {
    let mut model = demo::demo_model();
    let rear = common::node_index(&model, "WheelRear");
    let ground = common::node_index(&model, "Ground");
    // Two pointer channels (the samplers reuse any accessor: only indices matter here).
    model.doc.animations.push(
        serde_json::from_value(js!({
            "channels": [
                {"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer":
                    {"pointer": format!("/nodes/{ground}/translation")}}}},
                {"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer":
                    {"pointer": "/materials/4/pbrMetallicRoughness/baseColorFactor"}}}}
            ],
            "samplers": [{"input": 0, "output": 0}]
        }))
        .unwrap(),
    );
    model
        .doc
        .extensions_used
        .push("KHR_animation_pointer".into());
    let mut scene = Scene::new(model).unwrap();

    // Duplicating the animated node animates the copy too.
    let copy = scene
        .apply(Edit::Duplicate { node: ground })
        .unwrap()
        .created_node
        .unwrap();
    assert!(pointers(&scene).contains(&format!("/nodes/{copy}/translation")));
    // Deleting an earlier node renumbers the pointer; deleting the target drops it.
    scene.apply(Edit::Delete { node: rear }).unwrap();
    let p = pointers(&scene);
    assert!(
        p.contains(&format!("/nodes/{}/translation", ground - 1)),
        "{p:?}"
    );
    scene.apply(Edit::Delete { node: ground - 1 }).unwrap();
    let p = pointers(&scene);
    assert!(
        !p.contains(&format!("/nodes/{}/translation", ground - 1)),
        "{p:?}"
    );
    assert!(p.contains(&"/materials/4/pbrMetallicRoughness/baseColorFactor".to_owned()));
    validate::validate_model(scene.model()).unwrap();

    // The copy is now the only Ground: its material 4 is kept by compact (the animation
    // refers to it) and renumbered with the pointer when earlier materials go.
    scene.apply(Edit::Compact).unwrap();
    let p = pointers(&scene);
    let material = scene.model().doc.materials.len();
    assert!(p.iter().any(|p| p.starts_with("/materials/")), "{p:?}");
    for ptr in &p {
        if let Some(rest) = ptr.strip_prefix("/materials/") {
            let m: usize = rest.split('/').next().unwrap().parse().unwrap();
            assert!(m < material, "{ptr} points past {material} materials");
        }
    }
    // Saved and reloaded, the channels are written as they are.
    let dir = std::env::temp_dir().join(format!("lucent-pointer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pointer.gltf");
    lucent_scene::save::save(scene.model(), &path, &Default::default()).unwrap();
    let again = Scene::load(&path, &Default::default()).unwrap();
    assert_eq!(pointers(&again), p);
    assert!(again
        .model()
        .doc
        .extensions_used
        .contains(&"KHR_animation_pointer".to_owned()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Duplicating appends: on models with lights, cameras, GPU instancing, hidden nodes, skins
/// and morph targets, each duplicate (after a pending move of its parent) and its undo leave
/// exactly what a fresh flattening of the saved file derives, and a copy that needs no
/// deformation marks only the render nodes after the old count.
#[test]
fn duplicate_matches_a_fresh_flattening_across_the_corpus() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let names = [
        "Cameras",
        "LightsPunctualLamp",
        "SimpleInstancing",
        "VirtualCity",
        "CesiumMan",
        "AnimatedMorphCube",
        "2CylinderEngine",
    ];
    let mut rng = SplitMix::new(7);
    let mut appended = 0;
    let mut cut = 0;
    for name in names {
        let m = corpus.model(name);
        let mut scene = Scene::load(&m.path, &Default::default()).unwrap();
        let node_count = scene.model().doc.nodes.len();
        for step in 0..6 {
            let node = (rng.next_u64() % node_count as u64) as usize;
            if scene.node_world(node).is_none() {
                continue; // outside the flattened scene
            }
            if let Some(p) = scene.node_parent(node) {
                let offset = [0.25 * step as f32, 0.0, -0.5];
                scene.apply(Edit::Translate { node: p, offset }).unwrap();
            }
            scene.take_dirty();
            let before = scene.render_nodes().len();
            scene.apply(Edit::Duplicate { node }).unwrap();
            let d = scene.take_dirty();
            let after = scene.render_nodes().len();
            if !d.ssbo.is_all() {
                let new: Vec<u32> = (before as u32..after as u32).collect();
                assert_eq!(d.ssbo.sorted_indices(), new, "{name}: node {node}");
                assert_eq!(d.tlas.sorted_indices(), new, "{name}: node {node}");
                appended += 1;
            }
            assert_matches_fresh_flattening(&scene);
            if step % 2 == 1 {
                scene.undo().unwrap();
                assert_eq!(scene.render_nodes().len(), before);
                let d = scene.take_dirty();
                if !d.ssbo.is_all() {
                    // A cut of the copy leaves every remaining render node as it was.
                    assert!(d.ssbo.sorted_indices().is_empty(), "{name}: node {node}");
                    assert!(d.tlas.sorted_indices().is_empty(), "{name}: node {node}");
                    cut += 1;
                }
                assert_matches_fresh_flattening(&scene);
            }
        }
    }
    assert!(appended > 5, "most copies were appended ({appended})");
    assert!(cut > 2, "most undos cut the copy off ({cut})");
}

/// `set_light` merges a patch into one light definition: the decoded light and the saved file
/// show it, the lights are marked for upload, a patch that leaves the light invalid (a spot
/// whose cone angles are out of order, a spot without its cone) or names no light is refused with the
/// document unchanged, and undo restores the definition exactly.
#[test]
fn set_light_patches_the_definition_refuses_bad_patches_and_undo_restores_it() {
    let mut scene = Scene::new(demo::demo_model()).unwrap();
    let authored = lucent_scene::extensions::light_json(&scene.model().doc, 0)
        .cloned()
        .expect("the demo has a light");
    scene.take_dirty();
    let patch = js!({"intensity": 7.5, "color": [1.0, 0.5, 0.25]});
    scene
        .apply(Edit::SetLight { light: 0, patch })
        .expect("a valid patch");
    let light = &lucent_scene::extensions::lights(&scene.model().doc)[0];
    assert_eq!(light.intensity, Some(7.5));
    assert_eq!(light.color, Some([1.0, 0.5, 0.25]));
    assert!(
        scene.take_dirty().lights,
        "the lights are marked for upload"
    );
    let saved = lucent_scene::save::to_glb_bytes(scene.model(), &Default::default()).unwrap();
    let reloaded =
        lucent_scene::load_from_slice(&saved, std::path::Path::new("."), &Default::default())
            .unwrap();
    assert_eq!(
        lucent_scene::extensions::lights(&reloaded.doc)[0].intensity,
        Some(7.5),
        "saved"
    );

    let before = serde_json::to_value(&scene.model().doc).unwrap();
    for bad in [
        js!({"type": "spot", "spot": {"innerConeAngle": 0.9, "outerConeAngle": 0.2}}),
        js!({"type": "spot"}),
    ] {
        let err = scene
            .apply(Edit::SetLight {
                light: 0,
                patch: bad.clone(),
            })
            .expect_err(&format!("{bad} is refused"));
        assert!(err.to_string().contains("light 0"), "{err}");
        assert_eq!(serde_json::to_value(&scene.model().doc).unwrap(), before);
    }
    let err = scene
        .apply(Edit::SetLight {
            light: 9,
            patch: js!({"intensity": 1}),
        })
        .expect_err("no light 9");
    assert!(err.to_string().contains("light 9 does not exist"), "{err}");
    assert_eq!(
        scene.history().len(),
        1,
        "refused edits are not in the history"
    );

    assert!(scene.undo().unwrap());
    assert_eq!(
        lucent_scene::extensions::light_json(&scene.model().doc, 0),
        Some(&authored)
    );
    assert!(scene.take_dirty().lights);
}

#[test]
fn set_light_reads_from_edit_scripts() {
    let op = lucent_scene::editor::script::parse_op(r#"set_light 0 {"intensity": 2}"#).unwrap();
    assert_eq!(
        op,
        EditOp::SetLight {
            light: 0,
            patch: js!({"intensity": 2})
        }
    );
    let json: ScriptEdit =
        serde_json::from_value(js!({"op": "set_light", "light": 0, "patch": {"range": 4}}))
            .unwrap();
    assert!(matches!(json, EditOp::SetLight { light: 0, .. }));
}

/// `set_camera` merges a patch into one camera: the saved file shows it, a patch that leaves
/// the projection unusable (zfar before znear, a zero field of view, no projection) or names
/// no camera is refused with the document unchanged, and undo restores the camera.
#[test]
fn set_camera_patches_the_camera_refuses_bad_projections_and_undo_restores_it() {
    let mut scene = Scene::new(demo::demo_model()).unwrap();
    let authored = scene.model().doc.cameras[0].clone();
    scene
        .apply(Edit::SetCamera {
            camera: 0,
            patch: js!({"perspective": {"yfov": 1.1, "zfar": null}}),
        })
        .expect("a valid patch");
    let p = scene.model().doc.cameras[0].perspective.clone().unwrap();
    assert_eq!((p.yfov, p.zfar), (1.1, None));
    assert_eq!(
        p.znear,
        authored.perspective.as_ref().unwrap().znear,
        "kept"
    );
    let saved = lucent_scene::save::to_glb_bytes(scene.model(), &Default::default()).unwrap();
    let reloaded =
        lucent_scene::load_from_slice(&saved, std::path::Path::new("."), &Default::default())
            .unwrap();
    assert_eq!(
        reloaded.doc.cameras[0].perspective.as_ref().unwrap().yfov,
        1.1
    );

    let before = serde_json::to_value(&scene.model().doc).unwrap();
    for bad in [
        js!({"perspective": {"znear": 5.0, "zfar": 1.0}}),
        js!({"perspective": {"yfov": 0.0}}),
        js!({"type": "orthographic"}),
    ] {
        let err = scene
            .apply(Edit::SetCamera {
                camera: 0,
                patch: bad.clone(),
            })
            .expect_err(&format!("{bad} is refused"));
        assert!(err.to_string().contains("camera 0: invalid"), "{err}");
        assert_eq!(serde_json::to_value(&scene.model().doc).unwrap(), before);
    }
    let err = scene
        .apply(Edit::SetCamera {
            camera: 3,
            patch: js!({"name": "x"}),
        })
        .expect_err("no camera 3");
    assert!(err.to_string().contains("camera 3 does not exist"), "{err}");
    assert!(scene.undo().unwrap());
    assert_eq!(scene.model().doc.cameras[0], authored);
}
