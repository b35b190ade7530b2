//! Appending animation data to models built in memory, for tests.

use lucent_scene::{doc, Model};
use serde_json::{json, Value};

fn from_json<T: serde::de::DeserializeOwned>(v: Value) -> T {
    serde_json::from_value(v).expect("valid glTF JSON")
}

/// Appends `bytes` to buffer 0 (4-byte aligned) as a new buffer view; returns the view.
fn push_view(model: &mut Model, bytes: &[u8]) -> usize {
    if model.buffers.is_empty() {
        model.buffers.push(Vec::new());
        model.doc.buffers.push(from_json(json!({"byteLength": 0})));
    }
    let bin = &mut model.buffers[0];
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let offset = bin.len();
    bin.extend_from_slice(bytes);
    model.doc.buffers[0].byte_length = bin.len() as u64;
    model.doc.buffer_views.push(from_json(
        json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}),
    ));
    model.doc.buffer_views.len() - 1
}

/// Appends a float accessor of type `type_` (`SCALAR`, `VEC3`, …); inputs get min/max.
pub fn push_floats(model: &mut Model, values: &[f32], type_: &str) -> usize {
    let comps = match type_ {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let view = push_view(model, &bytes);
    let mut acc = json!({"bufferView": view, "componentType": 5126,
        "count": values.len() / comps, "type": type_});
    if comps == 1 && !values.is_empty() {
        let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        acc["min"] = json!([lo]);
        acc["max"] = json!([hi]);
    }
    model.doc.accessors.push(from_json(acc));
    model.doc.accessors.len() - 1
}

/// Appends an unsigned-byte SCALAR accessor (booleans for `KHR_node_visibility`).
pub fn push_bytes(model: &mut Model, values: &[u8]) -> usize {
    let view = push_view(model, values);
    model
        .doc
        .accessors
        .push(from_json(json!({"bufferView": view,
        "componentType": 5121, "count": values.len(), "type": "SCALAR"})));
    model.doc.accessors.len() - 1
}

/// Adds a channel (and its sampler) to animation `animation`, creating it when needed.
pub fn add_channel(
    model: &mut Model,
    animation: usize,
    target: Value,
    input: usize,
    output: usize,
    interpolation: &str,
) {
    while model.doc.animations.len() <= animation {
        model.doc.animations.push(doc::Animation::default());
    }
    let a = &mut model.doc.animations[animation];
    a.samplers.push(from_json(
        json!({"input": input, "output": output, "interpolation": interpolation}),
    ));
    let sampler = a.samplers.len() - 1;
    a.channels
        .push(from_json(json!({"sampler": sampler, "target": target})));
}

/// A pointer channel's target object.
pub fn pointer(p: &str) -> Value {
    json!({"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": p}}})
}

/// Declares an extension in `extensionsUsed`.
pub fn uses(model: &mut Model, name: &str) {
    if !model.doc.extensions_used.iter().any(|e| e == name) {
        model.doc.extensions_used.push(name.to_owned());
    }
}
