//! Finding `Checked::Invalid` values. `gltf-json` keeps an enum value it could not parse
//! (a component type of 5127, a sampler filter of 1, an unknown attribute semantic…) as
//! `Checked::Invalid`, and serializing one fails with a bare "invalid item". Listing them
//! up front turns that into an error that says where each one is.

use gltf::json::{self, validation::Checked};

/// Every `Checked::Invalid` value of `doc`, as JSON paths such as
/// `accessors[3].componentType`. Empty when the document can be serialized.
pub fn invalid_values(doc: &json::Root) -> Vec<String> {
    let mut found = Vec::new();
    accessors(doc, &mut found);
    buffer_views(doc, &mut found);
    meshes(doc, &mut found);
    materials(doc, &mut found);
    samplers(doc, &mut found);
    cameras(doc, &mut found);
    animations(doc, &mut found);
    lights(doc, &mut found);
    found
}

fn is_invalid<T>(value: &Checked<T>) -> bool {
    matches!(value, Checked::Invalid)
}

/// Records `path` when `value` is invalid; `path` is only formatted when needed.
fn check<T>(found: &mut Vec<String>, value: &Checked<T>, path: impl FnOnce() -> String) {
    if is_invalid(value) {
        found.push(path());
    }
}

fn accessors(doc: &json::Root, found: &mut Vec<String>) {
    for (i, a) in doc.accessors.iter().enumerate() {
        check(found, &a.component_type, || {
            format!("accessors[{i}].componentType")
        });
        check(found, &a.type_, || format!("accessors[{i}].type"));
        if let Some(sparse) = &a.sparse {
            check(found, &sparse.indices.component_type, || {
                format!("accessors[{i}].sparse.indices.componentType")
            });
        }
    }
}

fn buffer_views(doc: &json::Root, found: &mut Vec<String>) {
    for (i, v) in doc.buffer_views.iter().enumerate() {
        if let Some(target) = &v.target {
            check(found, target, || format!("bufferViews[{i}].target"));
        }
    }
}

fn meshes(doc: &json::Root, found: &mut Vec<String>) {
    for (m, mesh) in doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            // Unknown semantics without the application-specific `_` prefix.
            if prim.attributes.keys().any(is_invalid) {
                found.push(format!("meshes[{m}].primitives[{p}].attributes"));
            }
            check(found, &prim.mode, || {
                format!("meshes[{m}].primitives[{p}].mode")
            });
        }
    }
}

fn materials(doc: &json::Root, found: &mut Vec<String>) {
    for (i, m) in doc.materials.iter().enumerate() {
        check(found, &m.alpha_mode, || format!("materials[{i}].alphaMode"));
    }
}

fn samplers(doc: &json::Root, found: &mut Vec<String>) {
    for (i, s) in doc.samplers.iter().enumerate() {
        if let Some(f) = &s.mag_filter {
            check(found, f, || format!("samplers[{i}].magFilter"));
        }
        if let Some(f) = &s.min_filter {
            check(found, f, || format!("samplers[{i}].minFilter"));
        }
        check(found, &s.wrap_s, || format!("samplers[{i}].wrapS"));
        check(found, &s.wrap_t, || format!("samplers[{i}].wrapT"));
    }
}

fn cameras(doc: &json::Root, found: &mut Vec<String>) {
    for (i, c) in doc.cameras.iter().enumerate() {
        check(found, &c.type_, || format!("cameras[{i}].type"));
    }
}

fn animations(doc: &json::Root, found: &mut Vec<String>) {
    for (a, anim) in doc.animations.iter().enumerate() {
        for (c, channel) in anim.channels.iter().enumerate() {
            check(found, &channel.target.path, || {
                format!("animations[{a}].channels[{c}].target.path")
            });
        }
        for (s, sampler) in anim.samplers.iter().enumerate() {
            check(found, &sampler.interpolation, || {
                format!("animations[{a}].samplers[{s}].interpolation")
            });
        }
    }
}

fn lights(doc: &json::Root, found: &mut Vec<String>) {
    let Some(lights) = doc
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
    else {
        return;
    };
    for (i, light) in lights.lights.iter().enumerate() {
        check(found, &light.type_, || {
            format!("extensions.KHR_lights_punctual.lights[{i}].type")
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_each_invalid_value() {
        let mut doc: json::Root = serde_json::from_str(
            r#"{"asset":{"version":"2.0"},
                "accessors":[{"componentType":5126,"type":"VEC3","count":1}],
                "samplers":[{"magFilter":1}],
                "materials":[{"alphaMode":"GLASS"}]}"#,
        )
        .expect("parses: unknown enum values become Checked::Invalid");
        doc.accessors[0].type_ = Checked::Invalid;
        assert_eq!(
            invalid_values(&doc),
            [
                "accessors[0].type",
                "materials[0].alphaMode",
                "samplers[0].magFilter"
            ]
        );
    }
}
