//! Bad input gets a clear error naming the problem — never a panic or a hang — and the
//! loader handles real-world URIs, containers and quantized data.

use std::path::Path;

use lucent_scene::{load_from_slice, LoadOptions, Scene, SceneError};
use serde_json::{json, Value};

/// A valid one-triangle document with an embedded buffer, to be broken by each test.
fn triangle() -> Value {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let indices: [u16; 3] = [0, 1, 2];
    let mut bytes: Vec<u8> = bytemuck::cast_slice(&positions).to_vec();
    bytes.extend(bytemuck::cast_slice::<u16, u8>(&indices));
    bytes.extend([0, 0]);
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": 44, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    })
}

fn load_json(v: &Value) -> Result<lucent_scene::Model, SceneError> {
    load_from_slice(
        &serde_json::to_vec(v).unwrap(),
        Path::new("."),
        &LoadOptions::default(),
    )
}

fn expect_err(v: &Value, needle: &str) {
    match load_json(v) {
        Ok(_) => panic!("expected an error mentioning {needle:?}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(needle),
                "error {msg:?} should mention {needle:?}"
            );
        }
    }
}

#[test]
fn the_base_document_is_valid() {
    let scene = Scene::new(load_json(&triangle()).unwrap()).unwrap();
    assert_eq!(scene.render_nodes().len(), 2);
    assert_eq!(scene.render_primitives()[0].index_count, 3);
}

#[test]
fn node_graph_errors_name_the_node() {
    let mut v = triangle();
    v["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}]);
    v["scenes"] = json!([{"nodes": [0, 1]}]);
    expect_err(&v, "node 2: has two parents");

    let mut v = triangle();
    v["nodes"] = json!([{"children": [1]}, {"children": [2]}, {"children": [1]}]);
    expect_err(&v, "two parents");

    let mut v = triangle();
    v["nodes"] = json!([{"mesh": 0}, {"children": [2]}, {"children": [1]}]);
    expect_err(&v, "cycle");

    let mut v = triangle();
    v["nodes"][0]["children"] = json!([9]);
    expect_err(&v, "node 0: child 9 does not exist");

    let mut v = triangle();
    v["nodes"][0]["children"] = json!([0]);
    expect_err(&v, "node 0: is its own child");

    let mut v = triangle();
    v["scenes"] = json!([{"nodes": [1]}]);
    expect_err(&v, "root node 1 is also a child of node 0");

    let mut v = triangle();
    v["nodes"][1]["mesh"] = json!(4);
    expect_err(&v, "node 1: mesh 4 does not exist");
}

#[test]
fn accessor_and_buffer_errors_are_reported() {
    let mut v = triangle();
    v["accessors"][0]["count"] = json!(4);
    expect_err(&v, "accessor 0");

    let mut v = triangle();
    v["bufferViews"][0]["byteLength"] = json!(400);
    expect_err(&v, "buffer view 0: bytes 0..400 exceed buffer 0");

    let mut v = triangle();
    v["bufferViews"][0]["byteStride"] = json!(6);
    expect_err(&v, "byteStride 6");

    let mut v = triangle();
    v["buffers"][0]["byteLength"] = json!(1000);
    // Declaring more bytes than exist is a warning while nothing reads past the data.
    let model = load_json(&v).expect("loads");
    assert!(
        model
            .warnings
            .iter()
            .any(|w| w.contains("buffer 0: byteLength is 1000")),
        "{:?}",
        model.warnings
    );

    let mut v = triangle();
    v["accessors"][0]["componentType"] = json!(1);
    expect_err(
        &v,
        "accessors[0].componentType: componentType 1 is not a glTF component type",
    );

    let mut v = triangle();
    v["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5126, "count": 1u64 << 40, "type": "VEC3"}));
    expect_err(&v, "too large");
}

#[test]
fn index_and_primitive_errors_are_reported() {
    let mut v = triangle();
    v["accessors"][1]["count"] = json!(2);
    v["accessors"][0]["count"] = json!(1);
    expect_err(&v, "index 1 is 1, but there are 1 vertices");

    let mut v = triangle();
    v["accessors"][1]["componentType"] = json!(5126);
    v["bufferViews"][1]["byteLength"] = json!(8);
    v["accessors"][1]["count"] = json!(2);
    expect_err(&v, "not unsigned-integer SCALAR");

    let mut v = triangle();
    v["meshes"][0]["primitives"][0]["mode"] = json!(9);
    expect_err(&v, "mode 9 is not a glTF primitive mode");

    let mut v = triangle();
    v["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(1);
    expect_err(&v, "NORMAL accessor 1 is SCALAR, expected VEC3");

    let mut v = triangle();
    v["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"componentType": 5126, "count": 2, "type": "VEC3"}));
    v["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2);
    expect_err(&v, "disagree on the vertex count");
}

#[test]
fn sparse_accessors_are_checked_and_applied() {
    // Replace vertex 2 by (5, 5, 5) through a sparse substitution stored after the indices.
    let mut v = triangle();
    let mut bytes = Vec::new();
    let base_len = 44;
    bytes.extend(2u16.to_le_bytes());
    bytes.extend([0, 0]);
    for f in [5.0f32, 5.0, 5.0] {
        bytes.extend(f.to_le_bytes());
    }
    let base = match &v["buffers"][0]["uri"] {
        Value::String(s) => s.clone(),
        _ => unreachable!(),
    };
    use base64::Engine as _;
    let engine = base64::engine::general_purpose::STANDARD;
    let mut all = engine.decode(base.split(',').nth(1).unwrap()).unwrap();
    all.extend(&bytes);
    v["buffers"][0] = json!({"byteLength": all.len(), "uri": format!("data:application/octet-stream;base64,{}", engine.encode(&all))});
    v["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": base_len, "byteLength": 2}));
    v["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": base_len + 4, "byteLength": 12}));
    v["accessors"][0]["sparse"] = json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 3}});
    let model = load_json(&v).unwrap();
    let positions = lucent_scene::accessor::read_vecs::<3>(&model, 0).unwrap();
    assert_eq!(positions[2], [5.0, 5.0, 5.0]);
    assert_eq!(positions[1], [1.0, 0.0, 0.0]);

    v["accessors"][0]["sparse"]["count"] = json!(9);
    expect_err(&v, "sparse count 9 exceeds");
}

#[test]
fn normalized_and_integer_accessors_decode_like_khr_mesh_quantization_says() {
    // u8 normalized, i16 normalized, and plain i8 (non-normalized) positions.
    let bytes: Vec<u8> = vec![
        0, 255, 128, 0, 0xff, 0x7f, 0x01, 0x80, 0x00, 0x00, 0xfe, 3, 0,
    ];
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let v = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],
        "buffers": [{"byteLength": bytes.len(), "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 3}, {"buffer": 0, "byteOffset": 4, "byteLength": 6}, {"buffer": 0, "byteOffset": 10, "byteLength": 3}],
        "accessors": [
            {"bufferView": 0, "componentType": 5121, "normalized": true, "count": 3, "type": "SCALAR"},
            {"bufferView": 1, "componentType": 5122, "normalized": true, "count": 3, "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5120, "count": 1, "type": "VEC3"}
        ]
    });
    let model = load_json(&v).unwrap();
    let (a, _) = lucent_scene::accessor::read_f32(&model, 0).unwrap();
    assert_eq!(a, vec![0.0, 1.0, 128.0 / 255.0]);
    let (b, _) = lucent_scene::accessor::read_f32(&model, 1).unwrap();
    assert_eq!(b, vec![1.0, -1.0, 0.0], "i16 0x8001… clamps to -1");
    let c = lucent_scene::accessor::read_vecs::<3>(&model, 2).unwrap();
    assert_eq!(c, vec![[-2.0, 3.0, 0.0]]);
}

#[test]
fn garbage_and_truncated_files_are_errors() {
    let opts = LoadOptions::default();
    for bytes in [
        &b""[..],
        b"{",
        b"not json at all",
        b"glTF",
        b"glTF\x02\x00\x00\x00\xff\xff\x00\x00",
        b"[1,2,3]",
    ] {
        assert!(
            load_from_slice(bytes, Path::new("."), &opts).is_err(),
            "{bytes:?} must be refused"
        );
    }
    // A GLB whose JSON chunk claims more bytes than exist.
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(28u32.to_le_bytes());
    glb.extend(100u32.to_le_bytes());
    glb.extend(0x4E4F534Au32.to_le_bytes());
    glb.extend(b"{}\x20\x20\x20\x20\x20\x20");
    let e = load_from_slice(&glb, Path::new("."), &opts).unwrap_err();
    assert!(e.to_string().contains("runs past the end"), "{e}");
}

#[test]
fn a_100000_deep_chain_flattens_and_edits_without_recursion() {
    const DEPTH: usize = 100_000;
    let mut nodes: Vec<Value> = (0..DEPTH)
        .map(|i| json!({"children": [i + 1], "translation": [1.0, 0.0, 0.0]}))
        .collect();
    nodes.push(json!({"mesh": 0}));
    let mut v = triangle();
    v["nodes"] = Value::Array(nodes);
    let model = load_json(&v).unwrap();
    // Run on a small stack: any recursion over the hierarchy would overflow it.
    let handle = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || {
            let mut scene = Scene::new(model).unwrap();
            assert_eq!(scene.render_nodes().len(), 1);
            assert_eq!(scene.render_nodes()[0].world.cols[3][0], DEPTH as f32);
            scene.take_dirty();
            scene
                .set_node_trs(
                    0,
                    lucent_scene::Trs {
                        translation: [-5.0, 0.0, 0.0],
                        ..Default::default()
                    },
                )
                .unwrap();
            scene.update_world_matrices();
            assert_eq!(scene.render_nodes()[0].world.cols[3][0], (DEPTH - 6) as f32);
            assert!(scene.dirty().ssbo.contains(0) && scene.dirty().ssbo.count() == 1);
        })
        .unwrap();
    handle
        .join()
        .expect("deep chain must not overflow the stack");
}

#[test]
fn uris_resolve_percent_encoding_and_unicode_and_stay_inside_the_folder() {
    let dir = std::env::temp_dir().join(format!("lucent-uri-test-{}", std::process::id()));
    let inner = dir.join("modèle");
    std::fs::create_dir_all(&inner).unwrap();
    let v = triangle();
    let data_uri = v["buffers"][0]["uri"].as_str().unwrap().to_owned();
    use base64::Engine as _;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(data_uri.split(',').nth(1).unwrap())
        .unwrap();
    std::fs::write(inner.join("données du maillage.bin"), &bytes).unwrap();
    std::fs::write(dir.join("outside.bin"), &bytes).unwrap();

    let mut v = triangle();
    v["buffers"][0]["uri"] = json!("donn%C3%A9es%20du%20maillage.bin");
    let path = inner.join("percent.gltf");
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    assert!(
        lucent_scene::load(&path, &LoadOptions::default()).is_ok(),
        "percent-encoded UTF-8 URI"
    );

    v["buffers"][0]["uri"] = json!("données du maillage.bin");
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    assert!(
        lucent_scene::load(&path, &LoadOptions::default()).is_ok(),
        "raw non-ASCII URI"
    );

    v["buffers"][0]["uri"] = json!("../outside.bin");
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    let e = lucent_scene::load(&path, &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, SceneError::UriOutsideFolder { .. }), "{e}");
    assert!(lucent_scene::load(
        &path,
        &LoadOptions {
            allow_outside_uris: true
        }
    )
    .is_ok());

    // A missing file loads with a warning; reading its data fails, naming it.
    v["buffers"][0]["uri"] = json!("missing.bin");
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    let model = lucent_scene::load(&path, &LoadOptions::default()).expect("loads");
    assert!(
        model.warnings.iter().any(|w| w.contains("missing.bin")),
        "{:?}",
        model.warnings
    );
    let e = lucent_scene::accessor::read_vecs::<3>(&model, 0).unwrap_err();
    assert!(e.to_string().contains("missing.bin"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
