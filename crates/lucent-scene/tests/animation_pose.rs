//! Playing is not editing: a pose changes what is rendered, never the model — saving writes
//! authored values, the undo history does not move, edits while posed change authored
//! values, and clearing the pose returns the render nodes to a fresh flattening. Pointer
//! channels pose materials, lights, cameras and visibility through `render_doc()`.

mod common;

use common::animations::{add_channel, pointer, push_bytes, push_floats, uses};
use common::raw;
use glam::{Affine3A, Mat4, Quat, Vec3};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::editor::Edit;
use lucent_scene::{extensions, Model, Scene, Trs};
use serde_json::{json, Value};

fn render_bytes(scene: &Scene) -> Vec<u8> {
    bytemuck::cast_slice(scene.render_nodes()).to_vec()
}

/// The JSON chunk of the model saved as `.glb`, in memory.
fn saved_json(model: &Model) -> Value {
    let glb = lucent_scene::save::to_glb_bytes(model, &Default::default()).unwrap();
    let len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
    serde_json::from_slice(&glb[20..20 + len]).unwrap()
}

/// The posed scene flattened fully equals the fast path, bit for bit, and so does a fresh
/// scene posed at the same time.
fn assert_full_flattening_agrees(scene: &Scene, selection: &AnimationSelection, t: f32) {
    let mut full = scene.clone();
    full.parse_scene().unwrap();
    assert_eq!(
        render_bytes(&full),
        render_bytes(scene),
        "parse_scene under the pose"
    );
    let mut fresh = Scene::new(scene.model().clone()).unwrap();
    fresh.set_pose(selection, t).unwrap();
    assert_eq!(
        render_bytes(&fresh),
        render_bytes(scene),
        "a fresh scene posed at {t}"
    );
}

#[test]
fn playing_is_not_editing_on_box_animated_and_cesium_man() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    for file in [
        "BoxAnimated/glTF-Binary/BoxAnimated.glb",
        "CesiumMan/glTF-Binary/CesiumMan.glb",
    ] {
        let path = corpus.file(file);
        let raw = raw::read(&path);
        let mut scene = Scene::load(&path, &Default::default()).unwrap();
        let authored_save = saved_json(scene.model());
        let authored_render = render_bytes(&scene);
        scene.take_dirty();
        let all = AnimationSelection::All;
        let t = 0.7;
        let worlds = |scene: &Scene| -> Vec<Option<Affine3A>> {
            (0..scene.model().doc.nodes.len())
                .map(|n| scene.node_world(n))
                .collect()
        };
        let authored_worlds = worlds(&scene);
        let report = scene.set_pose(&all, t).unwrap();
        assert!(report.changed_nodes > 0, "{file}: {report:?}");
        assert_ne!(
            worlds(&scene),
            authored_worlds,
            "{file}: the pose moves nodes"
        );
        let dirty = scene.take_dirty();
        assert!(!dirty.materials && !dirty.primitives);
        if file.starts_with("Box") {
            assert_ne!(render_bytes(&scene), authored_render, "{file}: and meshes");
            assert!(!dirty.ssbo.is_empty() && !dirty.tlas.is_empty());
        } else {
            // CesiumMan's joints move; its one skinned mesh node does not (skinning is
            // the deformation's business).
            assert_eq!(render_bytes(&scene), authored_render);
            assert!(dirty.ssbo.is_empty());
        }
        assert_full_flattening_agrees(&scene, &all, t);

        // The model, its save and the history are the authored ones.
        assert_eq!(scene.history().len(), 0);
        let saved = saved_json(scene.model());
        assert_eq!(
            saved, authored_save,
            "{file}: saving writes authored values"
        );
        assert!(
            same_values(&saved["nodes"], &raw.json["nodes"]),
            "{file}: the file's own nodes"
        );

        // Posing again at the same time changes nothing.
        scene.set_pose(&all, t).unwrap();
        assert!(
            scene.take_dirty().is_clean(),
            "{file}: an unchanged pose marks nothing"
        );

        // An edit while posed changes the authored value; the animated components stay posed.
        // Translation when it is not animated (the edit shows), else scale when that is
        // not, else translation anyway (the posed value hides the edit).
        let (node, animated) = first_animated(&raw);
        let posed = scene
            .pose()
            .posed_trs(node, &scene.model().doc.nodes[node])
            .unwrap();
        let edit_translation =
            !animated.contains(&"translation".to_owned()) || animated.contains(&"scale".to_owned());
        let new_t = [1.5, -2.0, 0.25];
        let new_s = [2.0, 2.0, 2.0];
        scene
            .apply(Edit::SetTrs {
                node,
                translation: edit_translation.then_some(new_t),
                rotation: None,
                scale: (!edit_translation).then_some(new_s),
            })
            .unwrap();
        assert_eq!(scene.history().len(), 1);
        let n = &scene.model().doc.nodes[node];
        let mut expected = posed;
        if edit_translation {
            assert_eq!(
                n.translation,
                Some(new_t.map(f64::from)),
                "{file}: authored"
            );
            if !animated.contains(&"translation".to_owned()) {
                expected.translation = new_t;
            }
        } else {
            assert_eq!(n.scale, Some(new_s.map(f64::from)), "{file}: authored");
            expected.scale = new_s;
        }
        let now = scene.pose().posed_trs(node, n).unwrap();
        assert_eq!(
            now, expected,
            "{file}: posed components stay, other edits show"
        );
        let parent_world = scene
            .node_parent(node)
            .map_or(Affine3A::IDENTITY, |p| scene.node_world(p).unwrap());
        let want = parent_world
            * Affine3A::from_scale_rotation_translation(
                Vec3::from(expected.scale),
                Quat::from_array(expected.rotation).normalize(),
                Vec3::from(expected.translation),
            );
        assert!(Mat4::from(scene.node_world(node).unwrap()).abs_diff_eq(Mat4::from(want), 1e-5));
        assert_full_flattening_agrees(&scene, &all, t);

        // Clearing the pose shows the (edited) authored model.
        scene.clear_pose();
        assert!(scene.pose().is_empty());
        let fresh = Scene::new(scene.model().clone()).unwrap();
        assert_eq!(render_bytes(&scene), render_bytes(&fresh), "{file}");
        scene.undo().unwrap();
        assert_eq!(
            render_bytes(&scene),
            authored_render,
            "{file}: undo restores the file"
        );
    }
}

/// JSON equality with numbers compared by value (`1` equals `1.0`).
fn same_values(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_values(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_values(v, w)))
        }
        _ => a == b,
    }
}

/// The node of the first channel of the file's first animation, and its animated paths.
fn first_animated(raw: &raw::RawGltf) -> (usize, Vec<String>) {
    let channels = raw.json["animations"][0]["channels"].as_array().unwrap();
    let node = channels[0]["target"]["node"].as_u64().unwrap();
    let paths = channels
        .iter()
        .filter(|c| c["target"]["node"].as_u64() == Some(node))
        .map(|c| c["target"]["path"].as_str().unwrap().to_owned())
        .collect();
    (node as usize, paths)
}

/// A box, a lamp and a camera, animated only through pointers.
fn pointer_model() -> Model {
    let mut b = ModelBuilder::new();
    let geo = b.add_mesh_geometry(&MeshData::cuboid([0.5; 3]));
    let mat = b.add_material("Paint", [0.8, 0.8, 0.8, 1.0], 0.0, 0.5);
    let mesh = b.add_mesh("Box", &[(geo, Some(mat))]);
    let boxed = b.add_node("Box", Some(mesh), Trs::default());
    let lamp = b.add_node("Lamp", None, Trs::default());
    let cam = b.add_node("Cam", None, Trs::default());
    b.add_scene("S", &[boxed, lamp, cam]);
    let mut m = b.build();
    m.doc.extensions = Some(
        serde_json::from_value(json!({"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1, 1, 1], "intensity": 2}
        ]}}))
        .unwrap(),
    );
    m.doc.nodes[lamp as usize].extensions =
        Some(serde_json::from_value(json!({"KHR_lights_punctual": {"light": 0}})).unwrap());
    m.doc.cameras.push(
        serde_json::from_value(
            json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}),
        )
        .unwrap(),
    );
    m.doc.nodes[cam as usize].camera = Some(lucent_scene::doc::Index::new(0));
    for e in [
        "KHR_lights_punctual",
        "KHR_animation_pointer",
        "KHR_node_visibility",
    ] {
        uses(&mut m, e);
    }
    let times = push_floats(&mut m, &[0.0, 1.0], "SCALAR");
    let colors = push_floats(&mut m, &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0], "VEC4");
    let emissive = push_floats(&mut m, &[0.0, 0.0, 0.0, 1.0, 1.0, 0.0], "VEC3");
    let intensity = push_floats(&mut m, &[2.0, 10.0], "SCALAR");
    let yfov = push_floats(&mut m, &[0.5, 1.0], "SCALAR");
    let visible = push_bytes(&mut m, &[1, 0]);
    let p = "/materials/0/pbrMetallicRoughness/baseColorFactor";
    add_channel(&mut m, 0, pointer(p), times, colors, "LINEAR");
    add_channel(
        &mut m,
        0,
        pointer("/materials/0/emissiveFactor"),
        times,
        emissive,
        "STEP",
    );
    let light = "/extensions/KHR_lights_punctual/lights/0/intensity";
    add_channel(&mut m, 0, pointer(light), times, intensity, "LINEAR");
    add_channel(
        &mut m,
        0,
        pointer("/cameras/0/perspective/yfov"),
        times,
        yfov,
        "LINEAR",
    );
    let vis = "/nodes/0/extensions/KHR_node_visibility/visible";
    add_channel(&mut m, 0, pointer(vis), times, visible, "STEP");
    // Three channels that animate nothing Lucent poses.
    add_channel(
        &mut m,
        0,
        pointer("/meshes/0/weights"),
        times,
        yfov,
        "LINEAR",
    );
    add_channel(
        &mut m,
        0,
        pointer("/materials/0/name"),
        times,
        yfov,
        "LINEAR",
    );
    add_channel(
        &mut m,
        0,
        pointer("/materials/7/alphaCutoff"),
        times,
        yfov,
        "LINEAR",
    );
    m
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
}

#[test]
fn pointer_channels_pose_materials_lights_cameras_and_visibility() {
    let model = pointer_model();
    let authored = model.doc.clone();
    let mut scene = Scene::new(model).unwrap();
    scene.take_dirty();
    let all = AnimationSelection::All;

    let report = scene.set_pose(&all, 0.5).unwrap();
    assert_eq!(report.skipped.len(), 3, "{:?}", report.skipped);
    for (why, what) in
        report
            .skipped
            .iter()
            .zip(["/meshes/0/weights", "/materials/0/name", "/materials/7"])
    {
        assert!(why.contains(what), "{why}");
    }
    assert_eq!(
        (
            report.changed_materials,
            report.changed_lights,
            report.changed_cameras
        ),
        (1, 1, 1)
    );
    let posed = scene.render_doc();
    let pbr = posed.materials[0].pbr();
    assert!(
        close(&pbr.base_color_factor(), &[0.5, 0.0, 0.5, 1.0]),
        "{pbr:?}"
    );
    assert!(
        close(&posed.materials[0].emissive_factor(), &[0.0; 3]),
        "STEP holds key 0"
    );
    assert!((extensions::lights(posed)[0].intensity() - 6.0).abs() < 1e-6);
    assert!((posed.cameras[0].perspective.as_ref().unwrap().yfov - 0.75).abs() < 1e-6);
    assert_eq!(scene.model().doc, authored, "the model is untouched");
    let d = scene.take_dirty();
    assert!(d.materials && d.changed_materials == [0] && d.lights);
    assert!(d.ssbo.is_empty(), "visible at 0.5: nothing moved");

    // Same time again: nothing changes, and the skipped channels are not reported again.
    let again = scene.set_pose(&all, 0.5).unwrap();
    assert!(again.skipped.is_empty());
    assert_eq!(scene.pose().warnings().len(), 3);
    assert!(scene.take_dirty().is_clean());

    // A full flattening under the pose keeps the posed values and finds nothing new.
    scene.parse_scene().unwrap();
    assert!(close(
        &scene.render_doc().materials[0].pbr().base_color_factor(),
        &[0.5, 0.0, 0.5, 1.0]
    ));
    let d = scene.take_dirty();
    assert!(!d.materials && !d.lights && d.ssbo.is_empty(), "{d:?}");

    // At t = 1 the box is hidden (byte 0 is false) and the emissive steps to its key.
    scene.set_pose(&all, 1.0).unwrap();
    let rn = scene.registry().render_nodes_for_node(0);
    assert!(rn.clone().all(|i| !scene.render_nodes()[i].is_visible()));
    let d = scene.take_dirty();
    assert!(rn
        .clone()
        .all(|i| d.ssbo.contains(i as u32) && d.tlas.contains(i as u32)));
    assert!(close(
        &scene.render_doc().materials[0].emissive_factor(),
        &[1.0, 1.0, 0.0]
    ));

    // An edit of an animated material while posed: authored changes, the posed factor stays.
    scene
        .apply(Edit::SetMaterial {
            material: 0,
            patch: json!({"pbrMetallicRoughness": {"metallicFactor": 0.9}}),
        })
        .unwrap();
    let m = &scene.model().doc.materials[0];
    assert!((m.pbr().metallic_factor() - 0.9).abs() < 1e-6);
    assert!(
        close(&m.pbr().base_color_factor(), &[0.8, 0.8, 0.8, 1.0]),
        "authored colour"
    );
    let r = &scene.render_doc().materials[0];
    assert!(
        (r.pbr().metallic_factor() - 0.9).abs() < 1e-6,
        "the edit is rendered"
    );
    assert!(
        close(&r.pbr().base_color_factor(), &[0.0, 0.0, 1.0, 1.0]),
        "the pose still is"
    );
    assert_eq!(
        saved_json(scene.model())["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"],
        serde_json::to_value(&authored.materials[0]).unwrap()["pbrMetallicRoughness"]
            ["baseColorFactor"],
        "saving writes the authored colour"
    );

    // Clearing: everything authored again.
    scene.take_dirty();
    scene.clear_pose();
    assert!(std::ptr::eq(scene.render_doc(), &scene.model().doc));
    let d = scene.take_dirty();
    assert!(d.materials && d.lights);
    assert!(rn.clone().all(|i| scene.render_nodes()[i].is_visible()));
    let fresh = Scene::new(scene.model().clone()).unwrap();
    assert_eq!(render_bytes(&scene), render_bytes(&fresh));
}

#[test]
fn a_validator_pointer_asset_poses_its_material() {
    let Some(tests) = lucent_testdata::validator_tests() else {
        return;
    };
    let path = tests
        .dir()
        .join("ext/KHR_animation_pointer/data/animation/channel/target/valid.gltf");
    let mut scene = Scene::load(&path, &Default::default()).unwrap();
    let authored = scene.model().doc.materials[0].pbr();
    assert_eq!(authored.base_color_factor(), [1.0; 4]);
    assert_eq!(authored.roughness_factor(), 1.0);
    // Its accessors have no buffer view: every key time and value is zero.
    let report = scene.set_pose(&AnimationSelection::All, 0.5).unwrap();
    assert!(report.skipped.is_empty(), "{:?}", report.skipped);
    assert_eq!(report.changed_materials, 1);
    let posed = scene.render_doc().materials[0].pbr();
    assert_eq!(posed.base_color_factor(), [0.0; 4]);
    assert_eq!(posed.roughness_factor(), 0.0);
    assert_eq!(scene.model().doc.materials[0].pbr(), authored);
    assert!(scene.take_dirty().changed_materials.contains(&0));
}
