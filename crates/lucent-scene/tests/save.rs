//! Saving: every corpus model survives load → save → load through `.gltf` and `.glb`, with
//! its document, accessor bytes and image bytes intact; unknown extensions and extras are
//! kept; `extensionsUsed` follows the content; invalid values and failed writes give errors.

mod common;

use std::path::{Path, PathBuf};

use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::doc;
use lucent_scene::save::{self, SaveError, SaveOptions};
use lucent_scene::{accessor, load, load_from_slice, LoadOptions, Model, Scene};
use serde_json::{json, Value};

/// A fresh, empty folder for one test's outputs.
fn out_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("save")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary folder");
    dir
}

/// The document as JSON, without what saving legitimately changes: buffers, buffer-view
/// placement (views saving appended, for embedded images, are dropped) and image sources.
fn normalized(doc: &doc::Root, views: usize) -> Value {
    let mut v = serde_json::to_value(doc).expect("serializable");
    let Value::Object(root) = &mut v else {
        unreachable!("a glTF root is an object")
    };
    root.remove("buffers");
    if let Some(Value::Array(list)) = root.get_mut("bufferViews") {
        list.truncate(views);
        strip(list, &["buffer", "byteOffset"]);
    }
    if let Some(Value::Array(list)) = root.get_mut("images") {
        strip(list, &["uri", "bufferView", "mimeType"]);
    }
    v
}

fn strip(list: &mut [Value], keys: &[&str]) {
    for item in list {
        if let Value::Object(map) = item {
            map.retain(|k, _| !keys.contains(&k.as_str()));
        }
    }
}

/// The first JSON path where `a` and `b` differ.
fn first_difference(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<_> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(p), Some(q)) => first_difference(p, q, &format!("{path}.{k}")),
                (p, q) => Some(format!("{path}.{k}: {p:?} vs {q:?}")),
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{path}[{i}]"))),
        _ => (a != b).then(|| format!("{path}: {a} vs {b}")),
    }
}

/// The bytes of one element of an accessor's buffer view, column by column (matrix column
/// padding is not data); `None` for accessors without a view.
fn element_bytes(model: &Model, layout: &accessor::Layout, k: usize) -> Option<Vec<u8>> {
    let source = layout.source?;
    let accessor::Bytes::Buffer(buffer) = source.bytes else {
        return None;
    };
    let start = source.start;
    let data = model.buffers.get(buffer)?;
    let column = layout.rows * accessor::component_size(layout.component);
    let mut out = Vec::new();
    for c in 0..layout.components / layout.rows {
        let at = start + k * layout.stride + c * layout.column_stride;
        out.extend_from_slice(data.get(at..at + column)?);
    }
    Some(out)
}

/// The bytes a buffer view holds, from `offset` for `len` bytes.
fn view_bytes(model: &Model, view: usize, offset: u64, len: u64) -> Option<&[u8]> {
    let v = model.doc.buffer_views.get(view)?;
    let start = (v.offset() + offset) as usize;
    model
        .buffers
        .get(v.buffer.value())?
        .get(start..start + len as usize)
}

fn sparse_bytes(model: &Model, index: usize) -> Option<(Vec<u8>, Vec<u8>)> {
    let acc = model.doc.accessors.get(index)?;
    let sparse = acc.sparse.as_ref()?;
    let layout = accessor::layout(model, index).ok()?;
    let n = sparse.count;
    let index_size = sparse.indices.component_type.size() as u64;
    let value_size = (layout.column_stride * layout.components / layout.rows) as u64;
    let indices = view_bytes(
        model,
        sparse.indices.buffer_view.value(),
        sparse.indices.byte_offset.unwrap_or(0),
        n * index_size,
    )?;
    let values = view_bytes(
        model,
        sparse.values.buffer_view.value(),
        sparse.values.byte_offset.unwrap_or(0),
        n * value_size,
    )?;
    Some((indices.to_vec(), values.to_vec()))
}

fn compare_accessors(a: &Model, b: &Model, problems: &mut Vec<String>) {
    for index in 0..a.doc.accessors.len() {
        let (Ok(la), Ok(lb)) = (accessor::layout(a, index), accessor::layout(b, index)) else {
            problems.push(format!("accessor {index}: layout failed after saving"));
            continue;
        };
        if la.count != lb.count {
            problems.push(format!("accessor {index}: count changed"));
            continue;
        }
        if let Some(k) =
            (0..la.count).find(|&k| element_bytes(a, &la, k) != element_bytes(b, &lb, k))
        {
            problems.push(format!("accessor {index}: element {k} differs"));
        }
        if sparse_bytes(a, index) != sparse_bytes(b, index) {
            problems.push(format!("accessor {index}: sparse data differs"));
        }
    }
}

/// An image's encoded bytes, wherever they live.
fn image_bytes(model: &Model, index: usize) -> Option<&[u8]> {
    if let Some(bytes) = model.images.get(index).and_then(|i| i.bytes.as_deref()) {
        return Some(bytes);
    }
    let view = model.doc.images.get(index)?.buffer_view?.value();
    let len = model.doc.buffer_views.get(view)?.byte_length;
    view_bytes(model, view, 0, len)
}

/// Everything a round trip must keep, as a list of problems (empty when all is kept).
fn round_trip_problems(original: &Model, saved: &Model) -> Vec<String> {
    let mut problems = Vec::new();
    let views = original.doc.buffer_views.len();
    let (a, b) = (
        normalized(&original.doc, views),
        normalized(&saved.doc, views),
    );
    if let Some(diff) = first_difference(&a, &b, "") {
        problems.push(format!("document differs at {diff}"));
    }
    compare_accessors(original, saved, &mut problems);
    for index in 0..original.doc.images.len() {
        if image_bytes(original, index) != image_bytes(saved, index) {
            problems.push(format!("image {index}: bytes differ"));
        }
    }
    let count = |m: &Model| Scene::new(m.clone()).map(|s| s.render_nodes().len()).ok();
    if count(original) != count(saved) {
        problems.push(format!(
            "render nodes: {:?} before, {:?} after",
            count(original),
            count(saved)
        ));
    }
    problems
}

fn save_and_reload(model: &Model, path: &Path) -> Result<Model, String> {
    save::save(model, path, &SaveOptions::default()).map_err(|e| format!("save: {e}"))?;
    load(path, &LoadOptions::default()).map_err(|e| format!("reload: {e}"))
}

#[test]
fn every_corpus_model_round_trips_through_gltf_and_glb() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let dir = out_dir("corpus");
    let mut failures = Vec::new();
    let mut round_trips = 0;
    for m in corpus.loadable() {
        let original = match load(&m.path, &LoadOptions::default()) {
            Ok(model) => model,
            Err(e) => {
                failures.push(format!("{}: does not load: {e}", m.name));
                continue;
            }
        };
        for ext in ["gltf", "glb"] {
            let path = dir.join(&m.name).join(format!("{}.{ext}", m.name));
            match save_and_reload(&original, &path) {
                Ok(saved) => {
                    let problems = round_trip_problems(&original, &saved);
                    if problems.is_empty() {
                        round_trips += 1;
                    }
                    failures.extend(problems.iter().map(|p| format!("{} .{ext}: {p}", m.name)));
                }
                Err(e) => failures.push(format!("{} .{ext}: {e}", m.name)),
            }
        }
    }
    eprintln!("{round_trips} corpus round trips kept everything");
    assert!(
        failures.is_empty(),
        "round-trip failures:\n{}",
        failures.join("\n")
    );
}

/// A small model with an unknown node extension and material extras.
fn model_with_unknown_data() -> Model {
    let mut b = ModelBuilder::new();
    let geometry = b.add_mesh_geometry(&MeshData::cuboid([0.5; 3]));
    let material = b.add_material("painted", [0.8, 0.2, 0.1, 1.0], 0.0, 0.5);
    let mesh = b.add_mesh("box", &[(geometry, Some(material))]);
    let node = b.add_node("box", Some(mesh), Default::default());
    b.add_scene("scene", &[node]);
    let doc = b.doc_mut();
    let ext = doc.nodes[0].extensions.get_or_insert_with(Default::default);
    ext.insert(
        "EXT_lucent_test".into(),
        json!({ "answer": 42, "list": [1.5, "two", null], "nested": { "deep": true } }),
    );
    doc.materials[0].extras = Some(json!({"note": "keep me", "weights": [0.25, 0.75]}));
    doc.extras = Some(json!({"root": "extras"}));
    doc.extensions_used = vec!["EXT_lucent_test".into()];
    b.build()
}

fn extras_value(extras: &Option<Value>) -> Option<Value> {
    extras.clone()
}

#[test]
fn unknown_extensions_and_extras_survive_both_formats() {
    let model = model_with_unknown_data();
    let dir = out_dir("unknown");
    for ext in ["gltf", "glb"] {
        let saved = save_and_reload(&model, &dir.join(format!("unknown.{ext}")))
            .unwrap_or_else(|e| panic!(".{ext}: {e}"));
        let node_ext = saved.doc.nodes[0]
            .extensions
            .as_ref()
            .and_then(|e| e.get("EXT_lucent_test"));
        assert_eq!(
            node_ext,
            Some(&json!({ "answer": 42, "list": [1.5, "two", null], "nested": { "deep": true } })),
            ".{ext}"
        );
        assert_eq!(
            extras_value(&saved.doc.materials[0].extras),
            Some(json!({ "note": "keep me", "weights": [0.25, 0.75] })),
            ".{ext}"
        );
        assert_eq!(
            extras_value(&saved.doc.extras),
            Some(json!({ "root": "extras" }))
        );
        assert_eq!(saved.doc.extensions_used, ["EXT_lucent_test"], ".{ext}");
        let problems = round_trip_problems(&model, &saved);
        assert!(problems.is_empty(), ".{ext}: {problems:?}");
    }
}

#[test]
fn extensions_used_lists_an_extension_the_document_forgot() {
    let mut model = model_with_unknown_data();
    model.doc.extensions_used.clear();
    let glb = save::to_glb_bytes(&model, &SaveOptions::default()).expect("saves");
    let saved = load_from_slice(&glb, Path::new("."), &LoadOptions::default()).expect("reloads");
    assert_eq!(saved.doc.extensions_used, ["EXT_lucent_test"]);
}

#[test]
fn extensions_used_drops_an_extension_whose_data_was_removed() {
    let mut model = model_with_unknown_data();
    let doc = &mut model.doc;
    doc.materials[0].extensions =
        Some(serde_json::from_value(json!({ "KHR_materials_unlit": {} })).expect("unlit parses"));
    doc.extensions_used = vec!["KHR_materials_unlit".into(), "EXT_lucent_test".into()];
    doc.extensions_required = vec!["KHR_materials_unlit".into()];
    let glb = save::to_glb_bytes(&model, &SaveOptions::default()).expect("saves");
    let kept = load_from_slice(&glb, Path::new("."), &LoadOptions::default()).expect("reloads");
    assert_eq!(
        kept.doc.extensions_used,
        ["KHR_materials_unlit", "EXT_lucent_test"]
    );
    assert_eq!(kept.doc.extensions_required, ["KHR_materials_unlit"]);

    // The edit (on the loaded file) removes the material extension and the node extension.
    let mut model = kept;
    model.doc.materials[0].extensions = None;
    model.doc.nodes[0].extensions = None;
    let glb = save::to_glb_bytes(&model, &SaveOptions::default()).expect("saves");
    let saved = load_from_slice(&glb, Path::new("."), &LoadOptions::default()).expect("reloads");
    assert!(
        saved.doc.extensions_used.is_empty(),
        "{:?}",
        saved.doc.extensions_used
    );
    assert!(saved.doc.extensions_required.is_empty());
}

#[test]
fn a_failed_write_leaves_no_partial_files() {
    let model = model_with_unknown_data();
    let dir = out_dir("failed_write");
    // A folder where the buffer file must go: staging works, the rename cannot.
    std::fs::create_dir(dir.join("m.bin")).expect("blocker");
    let err = save::save(&model, dir.join("m.gltf"), &SaveOptions::default())
        .expect_err("the .bin cannot replace a folder");
    assert!(matches!(err, SaveError::Io { .. }), "{err:?}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("folder")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, ["m.bin"], "only the blocker remains");
}

#[test]
fn resource_names_are_percent_encoded_and_non_ascii_names_work() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let truck = corpus.model("CesiumMilkTruck");
    let mut model = load(&truck.path, &LoadOptions::default()).expect("loads");
    // Saved as it was read, the buffer keeps its own file name, not the model's.
    let original_uri = model.doc.buffers[0]
        .uri
        .clone()
        .expect("an external buffer");
    let kept = out_dir("names-kept");
    let unchanged = save_and_reload(&model, &kept.join("renamed.gltf")).expect("saves");
    assert_eq!(unchanged.doc.buffers[0].uri.as_ref(), Some(&original_uri));
    assert!(kept.join(&original_uri).is_file(), "{original_uri}");

    model.doc.images[0].uri = Some("textures/Grüße%20Bild.jpg".into());
    model.doc.buffers[0].uri = Some("daten/Lkw%20Gr%C3%B6%C3%9Fe.bin".into());
    let dir = out_dir("names");
    let path = dir.join("Lkw Größe.gltf");
    let saved = save_and_reload(&model, &path).expect("saves and reloads");
    assert!(dir.join("textures/Grüße Bild.jpg").is_file());
    assert!(dir.join("daten/Lkw Größe.bin").is_file());
    assert_eq!(
        saved.doc.images[0].uri.as_deref(),
        Some("textures/Gr%C3%BC%C3%9Fe%20Bild.jpg")
    );
    assert_eq!(
        saved.doc.buffers[0].uri.as_deref(),
        Some("daten/Lkw%20Gr%C3%B6%C3%9Fe.bin")
    );
    let problems = round_trip_problems(&model, &saved);
    assert!(problems.is_empty(), "{problems:?}");
}

#[test]
fn several_buffers_get_their_own_files_and_data_uri_images_stay_embedded() {
    let mut model = model_with_unknown_data();
    // A second buffer, and an image that was a data URI (a 1×1 PNG's signature suffices
    // to name the file).
    model.doc.buffers.push(doc::Buffer {
        byte_length: 4,
        ..Default::default()
    });
    model.buffers.push(vec![1, 2, 3, 4]);
    model.doc.images.push(
        serde_json::from_value(json!({ "uri": "data:image/png;base64,iVBORw0KGgo=" }))
            .expect("image parses"),
    );
    model.images.push(lucent_scene::ImageBytes {
        bytes: Some(b"\x89PNG\r\n\x1a\n".to_vec()),
        mime: Some("image/png".into()),
    });
    let files = save::to_gltf_files(&model, "multi", &SaveOptions::default()).expect("encodes");
    let names: Vec<&str> = files.resources.iter().map(|r| r.path.as_str()).collect();
    // The data URI image stays embedded: what was read is written back.
    assert_eq!(names, ["multi_0.bin", "multi_1.bin"]);
    let written: Value = serde_json::from_slice(&files.json).expect("JSON");
    assert_eq!(
        written["images"][0]["uri"],
        json!("data:image/png;base64,iVBORw0KGgo=")
    );
    let glb = save::to_glb_bytes(&model, &SaveOptions::default()).expect("encodes");
    let merged = load_from_slice(&glb, Path::new("."), &LoadOptions::default()).expect("loads");
    assert_eq!(merged.doc.buffers.len(), 1);
    assert_eq!(merged.doc.images[0].mime_type.as_deref(), Some("image/png"));
    assert_eq!(image_bytes(&merged, 0), Some(&b"\x89PNG\r\n\x1a\n"[..]));
    let problems = round_trip_problems(&model, &merged);
    assert!(problems.is_empty(), "{problems:?}");
}

#[test]
fn unknown_output_extension_is_refused() {
    let model = model_with_unknown_data();
    let err = save::save(
        &model,
        out_dir("ext").join("m.obj"),
        &SaveOptions::default(),
    )
    .expect_err("not a glTF name");
    assert!(matches!(err, SaveError::UnknownFormat { .. }), "{err:?}");
}
