//! Animation evaluation against the specification's formulas, computed independently in
//! the test (`common::raw`: its own file reader, accessor decoder and sampler): every
//! channel of InterpolationTest at keys, between keys, before the first and after the last,
//! the normalized morph weights of AnimatedMorphCube, summaries and selections.

mod common;

use common::raw::{self, RawGltf};
use glam::{Affine3A, Mat4, Quat, Vec3};
use lucent_scene::anim::{summaries, AnimationSelection};
use lucent_scene::{Scene, SceneError};

fn close(a: &[f32], b: &[f32], tol: f32) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

/// Quaternions are equal up to sign.
fn same_rotation(a: [f32; 4], b: &[f32]) -> bool {
    let neg: Vec<f32> = b.iter().map(|x| -x).collect();
    close(&a, b, 1e-5) || close(&a, &neg, 1e-5)
}

/// Sample times for a set of key times: the keys, points between them, before and after.
fn sample_times(keys: &[f32]) -> Vec<f32> {
    let mut ts = vec![
        keys[0] - 1.0,
        keys[0] - 0.01,
        keys[keys.len() - 1] + 0.5,
        1e6,
    ];
    for w in keys.windows(2) {
        ts.push(w[0]);
        for f in [0.1, 0.25, 0.5, 0.77, 0.999] {
            ts.push(w[0] + (w[1] - w[0]) * f);
        }
    }
    ts.extend_from_slice(keys);
    ts
}

struct Channel {
    node: usize,
    path: String,
    interpolation: String,
    times: Vec<f32>,
    values: Vec<f32>,
    width: usize,
}

fn channels(raw: &RawGltf) -> Vec<Channel> {
    let mut out = Vec::new();
    for a in raw.json["animations"].as_array().unwrap() {
        for c in a["channels"].as_array().unwrap() {
            let s = &a["samplers"][c["sampler"].as_u64().unwrap() as usize];
            let (times, _) = raw.floats(s["input"].as_u64().unwrap() as usize);
            let (values, width) = raw.floats(s["output"].as_u64().unwrap() as usize);
            out.push(Channel {
                node: c["target"]["node"].as_u64().unwrap() as usize,
                path: c["target"]["path"].as_str().unwrap().to_owned(),
                interpolation: s["interpolation"].as_str().unwrap_or("LINEAR").to_owned(),
                times,
                values,
                width,
            });
        }
    }
    out
}

#[test]
fn interpolation_test_matches_the_specification_at_every_kind_of_time() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let path = corpus.file("InterpolationTest/glTF-Binary/InterpolationTest.glb");
    let raw = raw::read(&path);
    let chans = channels(&raw);
    assert_eq!(chans.len(), 9, "three paths × three interpolations");
    let mut scene = Scene::load(&path, &Default::default()).unwrap();
    let mut times: Vec<f32> = chans.iter().flat_map(|c| sample_times(&c.times)).collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    let mut checked = 0;
    for &t in &times {
        scene.set_pose(&AnimationSelection::All, t).unwrap();
        for c in &chans {
            let n = c.node;
            let rotation = c.path == "rotation";
            let want =
                raw::reference_sample(&c.times, &c.values, c.width, &c.interpolation, rotation, t);
            let trs = scene
                .pose()
                .posed_trs(n, &scene.model().doc.nodes[n])
                .expect("an animated node is posed");
            let got: &[f32] = match c.path.as_str() {
                "translation" => &trs.translation,
                "rotation" => &trs.rotation,
                _ => &trs.scale,
            };
            if rotation {
                assert!(
                    same_rotation(trs.rotation, &want),
                    "{} {} at {t}: {got:?} vs {want:?}",
                    c.interpolation,
                    c.path
                );
            } else {
                assert!(
                    close(got, &want, 1e-5),
                    "{} {} at {t}: {got:?} vs {want:?}",
                    c.interpolation,
                    c.path
                );
            }
            // The flattening places the (root) node where the reference values put it, the
            // components that are not animated coming from the file.
            let authored_or_posed = |name: &str| -> Vec<f32> {
                match name {
                    _ if c.path == name => want.clone(),
                    "translation" => raw.node_vec(n, name, [0.0; 3]).to_vec(),
                    "scale" => raw.node_vec(n, name, [1.0; 3]).to_vec(),
                    _ => raw.node_vec(n, name, [0.0, 0.0, 0.0, 1.0]).to_vec(),
                }
            };
            let (tr, r, s) = (
                authored_or_posed("translation"),
                authored_or_posed("rotation"),
                authored_or_posed("scale"),
            );
            let expected = Affine3A::from_scale_rotation_translation(
                Vec3::from_slice(&s),
                Quat::from_slice(&r).normalize(),
                Vec3::from_slice(&tr),
            );
            let world = scene.node_world(n).unwrap();
            assert!(
                Mat4::from(world).abs_diff_eq(Mat4::from(expected), 1e-4),
                "{} {} at {t}: world {world:?} vs {expected:?}",
                c.interpolation,
                c.path
            );
            checked += 1;
        }
    }
    assert!(checked > 9 * 20, "{checked} samples");
    // Authored values are untouched by all of this.
    let fresh = Scene::load(&path, &Default::default()).unwrap();
    assert_eq!(scene.model().doc, fresh.model().doc);
}

#[test]
fn quantized_morph_weights_are_decoded_and_interpolated() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let path = corpus.file("AnimatedMorphCube/glTF-Quantized/AnimatedMorphCube.gltf");
    let raw = raw::read(&path);
    let chans = channels(&raw);
    assert_eq!(chans.len(), 1);
    let c = &chans[0];
    assert_eq!(c.path, "weights");
    let targets = 2;
    assert_eq!(
        c.values.len(),
        c.times.len() * targets,
        "one weight per target per key"
    );
    let mut scene = Scene::load(&path, &Default::default()).unwrap();
    for t in sample_times(&c.times).into_iter().step_by(7) {
        let report = scene.set_pose(&AnimationSelection::All, t).unwrap();
        assert!(report.skipped.is_empty(), "{:?}", report.skipped);
        let want = raw::reference_sample(&c.times, &c.values, targets, &c.interpolation, false, t);
        let got = scene.pose().weights(c.node).expect("posed weights");
        assert!(close(got, &want, 1e-5), "at {t}: {got:?} vs {want:?}");
    }
    assert_eq!(
        scene.pose().weights(1),
        None,
        "node 1 has no animated weights"
    );
    scene.clear_pose();
    assert_eq!(scene.pose().weights(c.node), None);
}

#[test]
fn summaries_and_selections_describe_the_animations() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let path = corpus.file("InterpolationTest/glTF-Binary/InterpolationTest.glb");
    let raw = raw::read(&path);
    let scene = Scene::load(&path, &Default::default()).unwrap();
    let model = scene.model();
    let list = summaries(model);
    let anims = raw.json["animations"].as_array().unwrap();
    assert_eq!(list.len(), anims.len());
    for (s, a) in list.iter().zip(anims) {
        let input = a["samplers"][0]["input"].as_u64().unwrap() as usize;
        let (times, _) = raw.floats(input);
        let end = times.iter().copied().fold(f32::MIN, f32::max);
        assert_eq!(s.name.as_deref(), a["name"].as_str());
        assert!(
            (s.duration - end).abs() < 1e-5,
            "{}: {} vs {end}",
            s.index,
            s.duration
        );
        assert_eq!(s.channels, 1);
        let path = a["channels"][0]["target"]["path"].as_str().unwrap();
        assert_eq!(s.targets, format!("1 node: {path}"));
    }

    assert_eq!(
        AnimationSelection::parse(model, "all").unwrap(),
        AnimationSelection::All
    );
    assert_eq!(
        AnimationSelection::parse(model, "Linear Rotation").unwrap(),
        AnimationSelection::Only(vec![5])
    );
    assert_eq!(
        AnimationSelection::parse(model, "2, Step Scale").unwrap(),
        AnimationSelection::Only(vec![2, 0])
    );
    match AnimationSelection::parse(model, "Walk") {
        Err(SceneError::Animation(msg)) => {
            assert!(
                msg.contains("\"Walk\"") && msg.contains("5 \"Linear Rotation\""),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(
        AnimationSelection::parse(model, "9").is_err(),
        "indices 0..9 only"
    );
    let mut scene = scene;
    assert!(scene
        .set_pose(&AnimationSelection::Only(vec![42]), 0.0)
        .is_err());
    assert!(scene.pose().is_empty());
}

#[test]
fn later_animations_win_and_selection_changes_restore_the_rest() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let path = corpus.file("InterpolationTest/glTF-Binary/InterpolationTest.glb");
    let raw = raw::read(&path);
    // Two copies of "Linear Translation" (node 10): the copy's output is shifted by +5 in x.
    let mut model = lucent_scene::load(&path, &Default::default()).unwrap();
    let mut copy = model.doc.animations[8].clone();
    let (values, _) = raw.floats(57);
    let shifted: Vec<f32> = values
        .chunks(3)
        .flat_map(|v| [v[0] + 5.0, v[1], v[2]])
        .collect();
    let bytes: Vec<u8> = shifted.iter().flat_map(|v| v.to_le_bytes()).collect();
    let offset = model.buffers[0].len();
    model.buffers[0].extend_from_slice(&bytes);
    model.doc.buffers[0].byte_length = model.buffers[0].len() as u64;
    model.doc.buffer_views.push(
        serde_json::from_value(
            serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}),
        )
        .unwrap(),
    );
    let mut acc = model.doc.accessors[57].clone();
    acc.buffer_view = Some(lucent_scene::doc::Index::new(
        model.doc.buffer_views.len() as u32 - 1,
    ));
    acc.byte_offset = None;
    acc.min = None;
    acc.max = None;
    model.doc.accessors.push(acc);
    copy.samplers[0].output = lucent_scene::doc::Index::new(model.doc.accessors.len() as u32 - 1);
    copy.name = Some("Shifted".into());
    model.doc.animations.push(copy);
    let shifted_index = model.doc.animations.len() - 1;
    let mut scene = Scene::new(model).unwrap();
    let (times, _) = raw.floats(56);
    let t = (times[0] + times[1]) * 0.5;
    let base = raw::reference_sample(&times, &values, 3, "LINEAR", false, t);
    let x = |scene: &Scene| scene.node_world(10).unwrap().translation.x;

    scene
        .set_pose(&AnimationSelection::Only(vec![8, shifted_index]), t)
        .unwrap();
    assert!(
        (x(&scene) - (base[0] + 5.0)).abs() < 1e-4,
        "the later one wins"
    );
    scene
        .set_pose(&AnimationSelection::Only(vec![shifted_index, 8]), t)
        .unwrap();
    assert!((x(&scene) - base[0]).abs() < 1e-4, "the later one wins");
    // Switching to an animation of another node returns node 10 to its authored place.
    scene
        .set_pose(&AnimationSelection::Only(vec![0]), t)
        .unwrap();
    let authored = raw.node_vec(10, "translation", [0.0; 3]);
    assert!((x(&scene) - authored[0]).abs() < 1e-6);
}

#[test]
fn malformed_channels_are_skipped_with_their_reason() {
    use common::animations::{add_channel, push_floats};
    use lucent_scene::builder::ModelBuilder;
    use serde_json::json;
    let mut b = ModelBuilder::new();
    let n = b.add_node("N", None, lucent_scene::Trs::default());
    b.add_scene("S", &[n]);
    let mut m = b.build();
    let two = push_floats(&mut m, &[0.0, 1.0], "SCALAR");
    let three_vec3 = push_floats(&mut m, &[0.0; 9], "VEC3");
    let two_vec3 = push_floats(&mut m, &[0.0; 6], "VEC3");
    let node = |path: &str| json!({"node": 0, "path": path});
    add_channel(&mut m, 0, node("translation"), two, three_vec3, "LINEAR"); // 3 values, 2 keys
    add_channel(&mut m, 0, node("rotation"), two, two_vec3, "LINEAR"); // VEC3 rotation
    add_channel(&mut m, 0, node("scale"), two_vec3, two_vec3, "LINEAR"); // VEC3 input
    add_channel(&mut m, 0, node("weights"), two, two, "LINEAR"); // no mesh
    add_channel(&mut m, 0, node("scale"), two, two_vec3, "CUBICSPLINE"); // 1 element per key
    add_channel(&mut m, 0, node("translation"), two, two_vec3, "STEP"); // the one good channel
    let mut scene = Scene::new(m).unwrap();
    let report = scene.set_pose(&AnimationSelection::All, 0.5).unwrap();
    let reasons = [
        "2 input keys need 2 output values of width 3, the output has 3",
        "the output has 3 components per element, expected 4",
        "the input is not SCALAR",
        "node 0 has no mesh with morph targets",
        "2 input keys need 6 output values of width 3, the output has 2",
    ];
    assert_eq!(report.skipped.len(), reasons.len(), "{:?}", report.skipped);
    for (got, want) in report.skipped.iter().zip(reasons) {
        assert!(got.contains(want), "{got} / {want}");
    }
    assert_eq!(report.posed_nodes, 1, "the good channel still plays");
    let trs = scene
        .pose()
        .posed_trs(0, &scene.model().doc.nodes[0])
        .unwrap();
    assert_eq!(trs.scale, [1.0; 3], "no scale channel survived");
}
