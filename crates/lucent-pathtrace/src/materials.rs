//! Per-material data the scene mirror's `GltfMaterial` does not carry: the
//! `KHR_materials_transmission` factor and the `KHR_materials_ior` index of refraction, read
//! from the glTF document (`materialExtras[]` in `shaders/common.glsl`).

use lucent_scene::doc;

/// glTF's default index of refraction (F0 = 0.04).
pub const DEFAULT_IOR: f32 = 1.5;

/// `vec4(transmission, ior, 0, 0)` per material of the document, then one for glTF's default
/// material (the mirror stores it at index `materialCount`).
pub fn material_extras(doc: &doc::Root) -> Vec<[f32; 4]> {
    let mut v: Vec<[f32; 4]> = doc.materials.iter().map(extras_of).collect();
    v.push([0.0, DEFAULT_IOR, 0.0, 0.0]);
    v
}

fn extras_of(m: &doc::Material) -> [f32; 4] {
    let ext = lucent_scene::extensions::material_extensions(m);
    let transmission = ext
        .transmission
        .and_then(|t| t.transmission_factor)
        .unwrap_or(0.0) as f32;
    let ior = ext.ior.map_or(DEFAULT_IOR, |i| i as f32);
    // ior 0 is allowed by the spec (meaning "no refraction"); anything below 1 is treated as
    // 1, which makes F0 zero rather than negative nonsense.
    let ior = if ior.is_finite() {
        ior.max(1.0)
    } else {
        DEFAULT_IOR
    };
    [transmission.clamp(0.0, 1.0), ior, 0.0, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_transmission_and_ior_with_defaults() {
        let doc: doc::Root = serde_json_value(
            r#"{"asset":{"version":"2.0"},"materials":[
                {"extensions":{"KHR_materials_transmission":{"transmissionFactor":0.75},
                               "KHR_materials_ior":{"ior":1.33}}},
                {}
            ]}"#,
        );
        let e = material_extras(&doc);
        assert_eq!(e.len(), 3);
        assert_eq!(e[0][0], 0.75);
        assert!((e[0][1] - 1.33).abs() < 1e-6);
        assert_eq!(e[1], [0.0, DEFAULT_IOR, 0.0, 0.0]);
        assert_eq!(e[2], [0.0, DEFAULT_IOR, 0.0, 0.0]);
    }

    fn serde_json_value(s: &str) -> doc::Root {
        serde_json::from_str(s).expect("valid glTF JSON")
    }
}
