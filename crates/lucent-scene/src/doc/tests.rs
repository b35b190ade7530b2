//! Round trips of the document types: what is read is written back, value for value.

use super::*;

fn round_trip(text: &str) -> (Root, Value, Value) {
    let doc: Root = serde_json::from_str(text).expect("parses");
    let written = serde_json::to_value(&doc).expect("serializes");
    let original: Value = serde_json::from_str(text).expect("is JSON");
    (doc, original, written)
}

#[test]
fn a_document_round_trips_value_for_value() {
    let text = r#"{
        "asset": {"version": "2.0", "generator": "hand", "x-unknown": [1, 2]},
        "scene": 0,
        "scenes": [{"name": "empty"}, {"nodes": [0]}],
        "nodes": [{"translation": [0.075, 1e-7, 0.1234567890123456], "extras": {"k": null},
                   "extensions": {"KHR_node_visibility": {"visible": false}}, "foo": "bar"}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1]},
                       "extensions": {"KHR_materials_volume": {"thicknessFactor": 0.5}}}],
        "textures": [{"extensions": {"EXT_texture_webp": {"source": 0}}}],
        "animations": [{"channels": [{"sampler": 0, "target": {"path": "pointer",
                         "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/0/scale"}}}}],
                        "samplers": [{"input": 0, "output": 1}]}],
        "extensionsUsed": ["KHR_node_visibility"]
    }"#;
    let (doc, original, written) = round_trip(text);
    assert!(same_json(&original, &written), "{original}\n{written}");
    assert!(doc.scenes[0].nodes.is_empty());
    assert_eq!(doc.textures[0].source, None);
    assert_eq!(doc.animations[0].channels[0].target.node, None);
    assert_eq!(doc.nodes[0].unknown.get("foo"), Some(&Value::from("bar")));
    // Absent properties stay absent: no defaults are written.
    let material = written["materials"][0].as_object().expect("object");
    assert!(!material.contains_key("alphaMode"));
    assert!(!material["pbrMetallicRoughness"]
        .as_object()
        .expect("object")
        .contains_key("roughnessFactor"));
}

#[test]
fn numbers_are_written_as_read() {
    let (_, _, written) =
        round_trip(r#"{"asset":{"version":"2.0"},"nodes":[{"scale":[0.075,1,2]}]}"#);
    let text = serde_json::to_string(&written).expect("serializes");
    assert!(text.contains("0.075"), "{text}");
    assert!(!text.contains("0.0750000"), "{text}");
}

#[test]
fn integers_written_as_floats_are_indices() {
    let doc: Root = serde_json::from_str(
        r#"{"asset":{"version":"2.0"},"scene":0.0,"scenes":[{"nodes":[0.0]}],"nodes":[{}]}"#,
    )
    .expect("parses");
    assert_eq!(doc.scene.map(Index::value), Some(0));
    assert_eq!(doc.scenes[0].nodes[0].value(), 0);
    assert!(serde_json::from_str::<Root>(r#"{"asset":{"version":"2.0"},"scene":0.5}"#).is_err());
}

#[test]
fn empty_arrays_are_not_written() {
    let mut doc = Root::default();
    doc.scenes.push(Scene::default());
    let text = serde_json::to_string(&doc).expect("serializes");
    assert_eq!(text, r#"{"asset":{"version":"2.0"},"scenes":[{}]}"#);
    let back: Root = serde_json::from_str(&text).expect("reads back");
    assert_eq!(back, doc);
}

#[test]
fn unknown_enum_values_are_refused() {
    let bad = r#"{"asset":{"version":"2.0"},"accessors":[{"componentType":5127,"count":1,"type":"SCALAR"}]}"#;
    let err = serde_json::from_str::<Root>(bad)
        .expect_err("refused")
        .to_string();
    assert!(err.contains("5127"), "{err}");
}

#[test]
fn same_json_compares_numbers_by_value() {
    let a: Value = serde_json::from_str(r#"{"a": [1, 2.5], "b": {"c": 0}}"#).expect("json");
    let b: Value = serde_json::from_str(r#"{"b": {"c": 0.0}, "a": [1.0, 2.5]}"#).expect("json");
    let c: Value = serde_json::from_str(r#"{"b": {"c": 0.1}, "a": [1.0, 2.5]}"#).expect("json");
    assert!(same_json(&a, &b));
    assert!(!same_json(&a, &c));
}
