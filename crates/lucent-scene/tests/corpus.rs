//! Every model of the shared corpus loads (or is refused when the manifest says so) and
//! flattens to the manifest's render-node count.

mod common;

use lucent_scene::{LoadOptions, Scene, SceneError};

#[test]
fn every_corpus_model_loads_and_flattens_to_the_manifest_count() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let models = corpus.models();
    assert!(
        models.len() >= 40,
        "the manifest lists {} models",
        models.len()
    );
    let mut failures = Vec::new();
    for m in models {
        let result = Scene::load(&m.path, &LoadOptions::default());
        match (m.expect_ok, result) {
            (true, Ok(scene)) => {
                if scene.render_nodes().len() != m.render_nodes {
                    failures.push(format!(
                        "{}: {} render nodes, manifest says {}",
                        m.name,
                        scene.render_nodes().len(),
                        m.render_nodes
                    ));
                }
                let counts = [
                    ("nodes", scene.model().doc.nodes.len()),
                    ("meshes", scene.model().doc.meshes.len()),
                    ("skins", scene.model().doc.skins.len()),
                    ("animations", scene.model().doc.animations.len()),
                    ("cameras", scene.model().doc.cameras.len()),
                    (
                        "primitives",
                        scene
                            .model()
                            .doc
                            .meshes
                            .iter()
                            .map(|m| m.primitives.len())
                            .sum(),
                    ),
                    (
                        "lights",
                        lucent_scene::extensions::light_count(&scene.model().doc),
                    ),
                    ("scenes", scene.model().doc.scenes.len()),
                ];
                for (key, got) in counts {
                    let want = m.entry[key].as_u64().unwrap() as usize;
                    if got != want {
                        failures.push(format!("{}: {key} = {got}, manifest says {want}", m.name));
                    }
                }
            }
            (true, Err(e)) => failures.push(format!("{}: failed to load: {e}", m.name)),
            (false, Ok(_)) => failures.push(format!("{}: loaded but must be refused", m.name)),
            (false, Err(_)) => {}
        }
    }
    assert!(
        failures.is_empty(),
        "corpus failures:\n{}",
        failures.join("\n")
    );
}

#[test]
fn unknown_required_extension_is_refused_with_its_name() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let m = corpus.model("AG_Compatibility_05");
    match Scene::load(&m.path, &LoadOptions::default()) {
        Err(SceneError::UnsupportedExtension { name }) => {
            assert_eq!(name, "FAKE_materials_quantumRendering");
        }
        other => panic!("expected an unsupported-extension error, got {other:?}"),
    }
}

#[test]
fn models_kept_in_the_repository_load_with_their_expected_counts() {
    // These run everywhere, with or without ../shared/corpus.
    let dir = common::data_dir();
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("expected.json")).unwrap()).unwrap();
    let models = expected.as_object().unwrap();
    assert!(models.len() >= 6);
    for (name, e) in models {
        let scene = Scene::load(
            dir.join(e["path"].as_str().unwrap()),
            &LoadOptions::default(),
        )
        .unwrap_or_else(|err| panic!("{name}: {err}"));
        assert_eq!(
            scene.render_nodes().len() as u64,
            e["render_nodes"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            scene.model().doc.nodes.len() as u64,
            e["nodes"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            scene.model().doc.meshes.len() as u64,
            e["meshes"].as_u64().unwrap(),
            "{name}"
        );
        let prims: usize = scene
            .model()
            .doc
            .meshes
            .iter()
            .map(|m| m.primitives.len())
            .sum();
        assert_eq!(prims as u64, e["primitives"].as_u64().unwrap(), "{name}");
    }
}
