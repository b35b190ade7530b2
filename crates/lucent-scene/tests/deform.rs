//! Skins and morph targets in the scene crate: which render nodes deform, the joint
//! matrices and weights they use, the CPU reference deformation, and the `deformed` flags —
//! checked against values derived in the test from the files themselves.

use glam::{Mat4, Vec3};
use lucent_scene::flatten::Trs;
use lucent_scene::{deform_reference, Affine, LoadOptions, Scene};

fn load(name: &str) -> Option<Scene> {
    let corpus = lucent_testdata::corpus()?;
    let path = corpus.model(name).path.clone();
    Some(Scene::load(&path, &LoadOptions::default()).expect("corpus model loads"))
}

fn deformed_positions(scene: &Scene, d: usize) -> Vec<Vec3> {
    let def = &scene.deformations()[d];
    let geometry = scene.primitive_geometry(def.render_prim).unwrap();
    let inputs = scene.deform_inputs(def.render_prim).unwrap();
    let joints = (def.skin != lucent_scene::NONE).then(|| scene.joint_matrices(def.skin));
    deform_reference(&geometry, &inputs, &def.weights, joints)
        .positions
        .into_iter()
        .map(Vec3::from)
        .collect()
}

/// The indices a dirty set stands for (all of `0..len` when it switched to all-dirty).
fn members(set: &lucent_scene::DirtySet, len: usize) -> Vec<u32> {
    if set.is_all() {
        (0..len as u32).collect()
    } else {
        set.sorted_indices()
    }
}

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn matrix(v: &serde_json::Value) -> Mat4 {
    let m: Vec<f32> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    Mat4::from_cols_slice(&m)
}

#[test]
fn skinned_render_nodes_are_deformed_in_world_space() {
    let Some(scene) = load("RiggedSimple") else {
        return;
    };
    let defs = scene.deformations();
    assert_eq!(defs.len(), 1, "one skinned primitive, one deformation");
    assert_eq!(defs[0].skin, 0);
    assert!(defs[0].weights.is_empty(), "no morph targets");
    for &rn in &defs[0].render_nodes {
        let node = &scene.render_nodes()[rn as usize];
        assert_eq!(
            node.world,
            Affine::IDENTITY,
            "skinned vertices are world-space"
        );
        assert_eq!(scene.deformation_of(rn), Some(0));
    }
    assert_eq!(scene.joint_matrices(0).len(), 2);
}

/// Moving the root joint by `t` in its parent's frame moves every vertex (all weights sum
/// to one and every joint descends from the root) by the parent's world rotation of `t`,
/// computed here from the file's matrices.
#[test]
fn moving_the_root_joint_moves_every_vertex_with_it() {
    let Some(mut scene) = load("RiggedSimple") else {
        return;
    };
    let file = json(
        &lucent_testdata::corpus()
            .unwrap()
            .model("RiggedSimple")
            .path,
    );
    let nodes = &file["nodes"];
    let parent_world = matrix(&nodes[0]["matrix"]) * matrix(&nodes[1]["matrix"]);
    let before = deformed_positions(&scene, 0);
    let bone = 3;
    let rest = matrix(&nodes[bone]["matrix"]).w_axis.truncate();
    let t = Vec3::new(0.5, -1.0, 2.0);
    let trs = Trs {
        translation: (rest + t).to_array(),
        ..Default::default()
    };
    scene.take_dirty();
    scene.set_node_trs(bone, trs).unwrap();
    scene.update_world_matrices();
    let dirty = scene.take_dirty();
    assert_eq!(members(&dirty.deformed, 1), vec![0]);
    assert!(
        dirty.ssbo.is_empty(),
        "no render node's world changed (the skinned node's world is the identity)"
    );
    let after = deformed_positions(&scene, 0);
    let expected = parent_world.transform_vector3(t);
    for (b, a) in before.iter().zip(&after) {
        assert!(
            (*a - *b - expected).length() < 1e-4,
            "moved {:?}, expected {expected:?}",
            *a - *b
        );
    }
}

#[test]
fn moving_the_skinned_mesh_node_does_not_move_the_mesh() {
    let Some(mut scene) = load("RiggedSimple") else {
        return;
    };
    let before = deformed_positions(&scene, 0);
    scene.take_dirty();
    let cylinder = 2;
    let trs = Trs {
        translation: [10.0, 0.0, 0.0],
        ..Default::default()
    };
    scene.set_node_trs(cylinder, trs).unwrap();
    scene.update_world_matrices();
    let dirty = scene.take_dirty();
    assert!(dirty.is_clean(), "nothing derived changed: {dirty:?}");
    assert_eq!(deformed_positions(&scene, 0), before);
}

/// AnimatedMorphCube (quantized): POSITION is unsigned short, the targets' deltas signed
/// short, neither normalized. Decoded here from the .bin bytes.
#[test]
fn morph_weights_add_the_targets_deltas() {
    let Some(mut scene) = load("AnimatedMorphCube") else {
        return;
    };
    let path = lucent_testdata::corpus()
        .unwrap()
        .model("AnimatedMorphCube")
        .path
        .clone();
    let file = json(&path);
    let bin = std::fs::read(path.with_file_name("AnimatedMorphCube.bin")).unwrap();
    let read = |accessor: usize, signed: bool| -> Vec<Vec3> {
        let a = &file["accessors"][accessor];
        let view = &file["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let stride = view["byteStride"].as_u64().unwrap() as usize;
        let base = view["byteOffset"].as_u64().unwrap() as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        (0..a["count"].as_u64().unwrap() as usize)
            .map(|i| {
                let c = |k: usize| {
                    let o = base + i * stride + 2 * k;
                    let raw = [bin[o], bin[o + 1]];
                    if signed {
                        i16::from_le_bytes(raw) as f32
                    } else {
                        u16::from_le_bytes(raw) as f32
                    }
                };
                Vec3::new(c(0), c(1), c(2))
            })
            .collect()
    };
    let prim = &file["meshes"][0]["primitives"][0];
    let index = |v: &serde_json::Value| v.as_u64().unwrap() as usize;
    let base = read(index(&prim["attributes"]["POSITION"]), false);
    let d0 = read(index(&prim["targets"][0]["POSITION"]), true);
    let d1 = read(index(&prim["targets"][1]["POSITION"]), true);

    assert_eq!(scene.deformations().len(), 1);
    assert_eq!(scene.deformations()[0].weights, vec![0.0, 0.0]);
    let weights = [1.0f32, 0.5];
    scene.model_mut().doc.nodes[0].weights = Some(weights.iter().map(|&w| w as f64).collect());
    scene.take_dirty();
    scene.parse_scene().unwrap();
    let dirty = scene.take_dirty();
    assert_eq!(members(&dirty.deformed, 1), vec![0], "weights changed");
    assert!(!dirty.deformations, "same deformation list");
    assert_eq!(scene.deformations()[0].weights, weights.to_vec());
    let got = deformed_positions(&scene, 0);
    assert_eq!(got.len(), base.len());
    for i in 0..base.len() {
        let want = base[i] + weights[0] * d0[i] + weights[1] * d1[i];
        assert!(
            (got[i] - want).length() < 1e-3,
            "vertex {i}: {:?} vs {want:?}",
            got[i]
        );
    }
}

#[test]
fn scenes_without_skins_or_targets_have_no_deformations() {
    let Some(scene) = load("DamagedHelmet") else {
        return;
    };
    assert!(scene.deformations().is_empty());
    assert!(scene.render_nodes().iter().all(|r| r.skin().is_none()));
}

/// Two nodes sharing mesh and skin draw one deformed geometry.
#[test]
fn identical_deformations_are_shared() {
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let before = scene.deformations().len();
    assert!(before >= 1);
    let skinned = scene.render_nodes()[scene.deformations()[0].render_nodes[0] as usize].node;
    // A second node with the same mesh and skin draws the same deformed geometry.
    let mut twin = scene.model().doc.nodes[skinned as usize].clone();
    twin.name = Some("twin".into());
    let model = scene.model_mut();
    model.doc.nodes.push(twin);
    let twin = model.doc.nodes.len() - 1;
    let scene_nodes = &mut model.doc.scenes[0].nodes;
    scene_nodes.push(lucent_scene::doc::Index::new(twin as u32));
    scene.parse_scene().unwrap();
    assert_eq!(scene.deformations().len(), before);
    assert_eq!(scene.deformations()[0].render_nodes.len(), 2);
}

/// Duplicating a whole character copies its skin with the copied joints: the copy deforms
/// on its own, and deleting it again restores the original deformation list.
#[test]
fn a_duplicated_character_deforms_separately() {
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let before = scene.deformations().to_vec();
    let root = scene.model().doc.scenes[0].nodes[0].value();
    scene
        .apply(lucent_scene::editor::Edit::Duplicate { node: root })
        .unwrap();
    let after = scene.deformations();
    assert_eq!(after.len(), 2 * before.len());
    let skins: std::collections::HashSet<u32> = after.iter().map(|d| d.skin).collect();
    assert_eq!(skins.len(), 2, "the copy has its own skin");
    let dirty = scene.take_dirty();
    assert!(dirty.deformations, "the list changed");
    scene.undo().unwrap();
    assert_eq!(scene.deformations(), &before[..]);
}

/// Playing an animation drives the deformations: posed weights reach the morph
/// deformation, posed joints the skin's joint matrices — and only `deformed` is marked for
/// them, the skinned render nodes' entries stay as they are.
#[test]
fn a_pose_drives_weights_and_joint_matrices() {
    use lucent_scene::anim::AnimationSelection;
    let Some(mut cube) = load("AnimatedMorphCube") else {
        return;
    };
    let all = AnimationSelection::parse(cube.model(), "all").unwrap();
    cube.take_dirty();
    cube.set_pose(&all, 1.0).unwrap();
    let node = cube.render_nodes()[cube.deformations()[0].render_nodes[0] as usize].node;
    let posed = cube.pose().weights(node as usize).unwrap().to_vec();
    assert!(
        posed.iter().any(|&w| w != 0.0),
        "the cube's weights animate"
    );
    assert_eq!(cube.deformations()[0].weights, posed);
    assert!(cube.take_dirty().deformed.contains(0));
    assert_eq!(
        cube.model().doc.nodes[node as usize].weights,
        None,
        "authored"
    );

    let Some(mut man) = load("CesiumMan") else {
        return;
    };
    let all = AnimationSelection::parse(man.model(), "all").unwrap();
    man.set_pose(&all, 0.0).unwrap();
    let skin = man.deformations()[0].skin;
    let at_0 = man.joint_matrices(skin).to_vec();
    man.take_dirty();
    man.set_pose(&all, 0.5).unwrap();
    let dirty = man.take_dirty();
    assert!(dirty.deformed.contains(0));
    assert_ne!(man.joint_matrices(skin), &at_0[..], "the joints moved");
    for &rn in &man.deformations()[0].render_nodes {
        assert!(
            !dirty.ssbo.contains(rn),
            "a skinned render node's entry is unchanged"
        );
    }
}
