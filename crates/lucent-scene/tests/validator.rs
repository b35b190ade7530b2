//! Files Lucent saves pass the Khronos glTF-Validator with no error the input did not
//! already have, and generated tangents are written only when asked for.

mod common;

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;

use common::validator::{self, codes_with_prefix};
use lucent_scene::save::{self, GeneratedTangents, SaveOptions};
use lucent_scene::{accessor, load, LoadOptions, Model, Scene};

fn out_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("validator")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary folder");
    dir
}

/// The input's codes with `prefix` (`E:` or `W:`), from the manifest's `validator.codes`.
fn manifest_codes(entry: &serde_json::Value, prefix: &str) -> BTreeSet<String> {
    let codes = entry["validator"]["codes"].as_object();
    codes_with_prefix(codes.into_iter().flat_map(|c| c.keys()), prefix)
}

/// Needs nothing outside the repository, so `LUCENT_REQUIRE_VALIDATOR=1` always runs the
/// validator at least here.
#[test]
fn saved_repository_models_add_no_validator_errors() {
    let data = common::data_dir();
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(data.join("expected.json")).expect("expected.json"))
            .expect("JSON");
    let dir = out_dir("repository");
    let mut inputs = Vec::new();
    let mut saved = Vec::new(); // (input index, path)
    for (name, entry) in expected.as_object().expect("object") {
        let input = data.join(entry["path"].as_str().expect("path"));
        let model = load(&input, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        for ext in ["gltf", "glb"] {
            let path = dir.join(name).join(format!("{name}.{ext}"));
            save::save(&model, &path, &SaveOptions::default())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            saved.push((inputs.len(), path));
        }
        inputs.push(input);
    }
    assert!(inputs.len() >= 6, "{} repository models", inputs.len());
    let all: Vec<&PathBuf> = inputs.iter().chain(saved.iter().map(|(_, p)| p)).collect();
    let Some(reports) = validator::validate(&all) else {
        eprintln!("skipped: the glTF-Validator is not installed");
        return;
    };
    let (before, after) = reports.split_at(inputs.len());
    let mut failures = Vec::new();
    for ((input, path), report) in saved.iter().zip(after) {
        let new_errors: Vec<_> = report
            .error_codes()
            .difference(&before[*input].error_codes())
            .cloned()
            .collect();
        if !new_errors.is_empty() || report.fatal.is_some() {
            failures.push(format!(
                "{}: new errors {new_errors:?} {:?} (codes {:?})",
                path.display(),
                report.fatal,
                report.codes
            ));
        }
    }
    eprintln!(
        "validated {} inputs and {} saved files",
        before.len(),
        after.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn saved_corpus_files_add_no_validator_errors() {
    let Some(corpus) = lucent_testdata::corpus_needed_by(validator::requirement()) else {
        return;
    };
    let models = corpus.models();
    let dir = out_dir("corpus");
    let mut saved = Vec::new(); // (model index, path)
    for (i, m) in models.iter().enumerate().filter(|(_, m)| m.expect_ok) {
        let model = load(&m.path, &LoadOptions::default()).expect("corpus model loads");
        for ext in ["gltf", "glb"] {
            let path = dir.join(&m.name).join(format!("{}.{ext}", m.name));
            save::save(&model, &path, &SaveOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", m.name));
            saved.push((i, path));
        }
    }
    let paths: Vec<&PathBuf> = saved.iter().map(|(_, p)| p).collect();
    let Some(reports) = validator::validate(&paths) else {
        eprintln!("skipped: the glTF-Validator is not installed");
        return;
    };
    let mut failures = Vec::new();
    for ((i, path), report) in saved.iter().zip(&reports) {
        let entry = &models[*i].entry;
        let new_errors: Vec<_> = report
            .error_codes()
            .difference(&manifest_codes(entry, "E:"))
            .cloned()
            .collect();
        if !new_errors.is_empty() || report.fatal.is_some() {
            failures.push(format!(
                "{}: new errors {new_errors:?} {:?} (codes {:?})",
                path.display(),
                report.fatal,
                report.codes
            ));
        }
        let before = manifest_codes(entry, "W:");
        let after = report.warning_codes();
        if before != after {
            eprintln!(
                "{}: warnings changed: {:?} → {:?}",
                path.display(),
                before,
                after
            );
        }
    }
    eprintln!(
        "validated {} saved files: {} with new errors",
        reports.len(),
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The tangents Lucent generated for the model's primitives, keyed by the first
/// (mesh, primitive) of each render primitive.
fn generated_tangents(model: &Model) -> GeneratedTangents {
    let scene = Scene::new(model.clone()).expect("flattens");
    let mut out = HashMap::new();
    for (index, prim) in scene.render_primitives().iter().enumerate() {
        let Some(geometry) = scene.generated_geometry(index) else {
            continue;
        };
        if geometry.generated_tangents {
            let key = (prim.mesh as usize, prim.primitive as usize);
            out.insert(key, geometry.tangents.clone());
        }
    }
    out
}

fn tangent_accessor(model: &Model, mesh: usize, primitive: usize) -> Option<usize> {
    model.doc.meshes[mesh].primitives[primitive]
        .attributes
        .get("TANGENT")
        .map(|a| a.value())
}

#[test]
fn generated_tangents_are_written_only_when_asked() {
    let Some(corpus) = lucent_testdata::corpus_needed_by(validator::requirement()) else {
        return;
    };
    let entry = corpus.model("NormalTangentTest");
    let model = load(&entry.path, &LoadOptions::default()).expect("loads");
    let tangents = generated_tangents(&model);
    assert!(!tangents.is_empty(), "the model needs generated tangents");
    let dir = out_dir("tangents");

    // Supplied but not asked for: nothing is written.
    let mut options = SaveOptions {
        generated_tangents: tangents.clone(),
        ..SaveOptions::default()
    };
    let plain = dir.join("plain.glb");
    save::save(&model, &plain, &options).expect("saves");
    let reloaded = load(&plain, &LoadOptions::default()).expect("reloads");
    for &(mesh, primitive) in tangents.keys() {
        assert_eq!(tangent_accessor(&reloaded, mesh, primitive), None);
    }
    assert_eq!(reloaded.doc.accessors.len(), model.doc.accessors.len());

    // Asked for: one TANGENT accessor per primitive, holding exactly the supplied values.
    options.write_generated_tangents = true;
    let mut written = Vec::new();
    for ext in ["glb", "gltf"] {
        let path = dir.join(format!("tangents.{ext}"));
        let outcome = save::save(&model, &path, &options).expect("saves");
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
        let reloaded = load(&path, &LoadOptions::default()).expect("reloads");
        for (&(mesh, primitive), values) in &tangents {
            let index = tangent_accessor(&reloaded, mesh, primitive).expect("TANGENT written");
            let read = accessor::read_vecs::<4>(&reloaded, index).expect("readable");
            assert_eq!(&read, values);
        }
        // The file's own data is left alone: now no tangents need generating.
        assert!(generated_tangents(&reloaded).is_empty());
        written.push(path);
    }

    let Some(reports) = validator::validate(&written) else {
        eprintln!("skipped validation: the glTF-Validator is not installed");
        return;
    };
    for report in &reports {
        eprintln!("{}: {:?}", report.file.display(), report.codes);
        assert!(
            report.error_codes().is_empty() && report.fatal.is_none(),
            "{report:?}"
        );
        assert!(
            !report
                .warning_codes()
                .contains("MESH_PRIMITIVE_GENERATED_TANGENT_SPACE"),
            "the tangents are in the file now: {report:?}"
        );
    }
}

/// DamagedHelmet has triangles with degenerate UVs (vertex 2760 among them), where
/// MikkTSpace finds no tangent direction: what is written must still be a unit tangent, as the
/// validator checks every TANGENT value (`ACCESSOR_VECTOR3_NON_UNIT`, `ACCESSOR_INVALID_SIGN`).
#[test]
fn written_generated_tangents_of_damaged_helmet_pass_the_validator() {
    let Some(corpus) = lucent_testdata::corpus_needed_by(validator::requirement()) else {
        return;
    };
    let model = load(&corpus.model("DamagedHelmet").path, &LoadOptions::default()).expect("loads");
    let tangents = generated_tangents(&model);
    assert!(!tangents.is_empty(), "the helmet needs generated tangents");
    let options = SaveOptions {
        write_generated_tangents: true,
        generated_tangents: tangents,
        ..SaveOptions::default()
    };
    let path = out_dir("helmet-tangents").join("helmet.glb");
    let outcome = save::save(&model, &path, &options).expect("saves");
    assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
    let Some(reports) = validator::validate(&[&path]) else {
        eprintln!("skipped validation: the glTF-Validator is not installed");
        return;
    };
    let report = &reports[0];
    eprintln!("{}: {:?}", report.file.display(), report.codes);
    assert!(report.fatal.is_none(), "{report:?}");
    let tangent_codes = ["ACCESSOR_VECTOR3_NON_UNIT", "ACCESSOR_INVALID_SIGN"];
    for code in report.codes.keys() {
        assert!(
            !tangent_codes.iter().any(|c| code.ends_with(c)),
            "the written tangents are invalid: {report:?}"
        );
    }
    assert!(report.error_codes().is_empty(), "{report:?}");
}

#[test]
fn tangents_that_do_not_fit_are_left_out_with_a_warning() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let entry = corpus.model("Box");
    let model = load(&entry.path, &LoadOptions::default()).expect("loads");
    let options = SaveOptions {
        write_generated_tangents: true,
        generated_tangents: HashMap::from([
            ((0, 0), vec![[1.0, 0.0, 0.0, 1.0]; 3]), // Box has 24 vertices
            ((7, 0), vec![[1.0, 0.0, 0.0, 1.0]; 24]), // no such mesh
        ]),
        ..SaveOptions::default()
    };
    let path = out_dir("misfit").join("box.glb");
    let outcome = save::save(&model, &path, &options).expect("saves");
    assert_eq!(outcome.warnings.len(), 2, "{:?}", outcome.warnings);
    let reloaded = load(&path, &LoadOptions::default()).expect("reloads");
    assert_eq!(tangent_accessor(&reloaded, 0, 0), None);
    assert_eq!(reloaded.doc.accessors.len(), model.doc.accessors.len());
}

#[test]
fn saved_conformance_assets_have_no_error_their_input_did_not_have() {
    let Some(tests) = lucent_testdata::validator_tests() else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("lucent-conformance-saved-{}", std::process::id()));
    // (input, saved file, the save kept an image URI it could not embed, name)
    let mut saved: Vec<(PathBuf, PathBuf, bool, String)> = Vec::new();
    for (i, asset) in tests.assets().into_iter().enumerate() {
        let Ok(model) = load(&asset.path, &LoadOptions::default()) else {
            continue; // refused: the conformance test judges that
        };
        for ext in ["gltf", "glb"] {
            let out = dir.join(format!("{i}-{ext}")).join(format!("saved.{ext}"));
            let result = match save::save(&model, &out, &SaveOptions::default()) {
                Err(save::SaveError::NotInGlb(_)) if ext == "glb" => continue,
                other => other.unwrap_or_else(|e| panic!("{}: .{ext}: {e}", asset.name)),
            };
            let kept_uri = result.warnings.iter().any(|w| w.contains("kept its URI"));
            saved.push((
                asset.path.clone(),
                out,
                kept_uri,
                format!("{} .{ext}", asset.name),
            ));
        }
    }
    assert!(saved.len() > 400, "only {} saved files", saved.len());
    // Inputs and outputs through the same tool, so that both are judged alike.
    let paths: Vec<&PathBuf> = saved.iter().flat_map(|(i, o, ..)| [i, o]).collect();
    let Some(reports) = validator::validate(&paths) else {
        return;
    };
    let mut problems = Vec::new();
    for ((_, _, kept_uri, name), pair) in saved.iter().zip(reports.chunks_exact(2)) {
        let (input, output) = (&pair[0], &pair[1]);
        let mut new: Vec<String> = output
            .error_codes()
            .difference(&input.error_codes())
            .cloned()
            .collect();
        // A GLB cannot embed an image of unknown type: it keeps the URI (with a warning),
        // which does not resolve beside the saved file.
        if *kept_uri {
            new.retain(|c| c != "IO_ERROR");
        }
        if !new.is_empty() || output.fatal.is_some() {
            problems.push(format!("{name}: new errors {new:?} {:?}", output.fatal));
        }
    }
    eprintln!(
        "{} saved files validated, {} with an error the input did not have",
        saved.len(),
        problems.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
