//! The JSON text of the document being saved.

use gltf::json;
use serde_json::Value;

use super::{update_extension_lists, SaveError};

/// Brings the extension lists up to date and serializes the document.
pub(super) fn to_bytes(doc: &mut json::Root, pretty: bool) -> Result<Vec<u8>, SaveError> {
    update_extension_lists(doc)?;
    let mut value = serde_json::to_value(&*doc)?;
    omit_null_defaults(&mut value);
    Ok(if pretty {
        serde_json::to_vec_pretty(&value)?
    } else {
        serde_json::to_vec(&value)?
    })
}

/// Keys that `gltf-json`'s typed extensions write as `null`, which their schemas forbid and
/// `gltf-json` itself does not read back: an absent `KHR_texture_transform.texCoord` (an
/// `Option` serialized without being skipped) and the default
/// `KHR_materials_volume.attenuationDistance`, +∞, which JSON cannot hold. In both, `null`
/// means "absent", so the key is dropped.
const NULL_MEANS_ABSENT: &[(&str, &str)] = &[
    ("KHR_texture_transform", "texCoord"),
    ("KHR_materials_volume", "attenuationDistance"),
];

/// Drops the [`NULL_MEANS_ABSENT`] keys wherever their extension appears (texture
/// transforms nest in every textureInfo, including those of other extensions).
fn omit_null_defaults(value: &mut Value) {
    match value {
        Value::Object(map) => {
            for (key, child) in map.iter_mut() {
                match key.as_str() {
                    "extras" => {} // application data: written exactly as it came
                    "extensions" => omit_in_extensions(child),
                    _ => omit_null_defaults(child),
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(omit_null_defaults),
        _ => {}
    }
}

fn omit_in_extensions(extensions: &mut Value) {
    let Value::Object(extensions) = extensions else {
        return;
    };
    for (name, payload) in extensions.iter_mut() {
        if let Value::Object(fields) = payload {
            // `retain` keeps the order of the other keys (`remove` would not, with
            // serde_json's `preserve_order`).
            fields.retain(|key, v| {
                !(v.is_null() && NULL_MEANS_ABSENT.contains(&(name.as_str(), key.as_str())))
            });
        }
        omit_null_defaults(payload);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_defaults_are_omitted_and_reload() {
        let mut doc: json::Root = serde_json::from_str(
            r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_materials_volume","KHR_texture_transform"],
                "materials":[{"extensions":{"KHR_materials_volume":{"thicknessFactor":0.5}},
                              "emissiveTexture":{"index":0,"extensions":{"KHR_texture_transform":{}}}},
                             {"extensions":{"KHR_materials_volume":{"attenuationDistance":2}}}]}"#,
        )
        .expect("parses");
        let bytes = to_bytes(&mut doc, false).expect("serializes");
        let text = String::from_utf8(bytes).expect("UTF-8");
        assert!(!text.contains("null"), "{text}");
        assert!(text.contains(r#""attenuationDistance":2.0"#), "{text}");
        let again: json::Root = serde_json::from_str(&text).expect("reloads");
        assert_eq!(again.materials.len(), 2);
    }
}
