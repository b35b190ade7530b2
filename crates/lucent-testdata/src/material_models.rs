//! The corpus models made for one material extension each, and the measure both renderers'
//! tests use to see that an extension changes its model's image.

/// (corpus path, the extension the model shows).
pub const MATERIAL_EXTENSION_MODELS: &[(&str, &str)] = &[
    (
        "AnisotropyStrengthTest/glTF-Binary/AnisotropyStrengthTest.glb",
        "KHR_materials_anisotropy",
    ),
    (
        "ClearCoatTest/glTF-Binary/ClearCoatTest.glb",
        "KHR_materials_clearcoat",
    ),
    ("SheenChair/glTF/SheenChair.gltf", "KHR_materials_sheen"),
    (
        "SpecularTest/glTF-Binary/SpecularTest.glb",
        "KHR_materials_specular",
    ),
    (
        "IridescenceSuzanne/glTF-Binary/IridescenceSuzanne.glb",
        "KHR_materials_iridescence",
    ),
    (
        "TransmissionRoughnessTest/glTF-Binary/TransmissionRoughnessTest.glb",
        "KHR_materials_transmission",
    ),
];

/// The least [`relative_change`] an extension must make to its model's image.
pub const LEAST_CHANGE: f32 = 0.01;

/// Mean |a − b| of the RGB channels over the pixels where `covered(i)`, relative to a's mean
/// luminance there (0 for identical images).
pub fn relative_change(a: &[[f32; 4]], b: &[[f32; 4]], covered: impl Fn(usize) -> bool) -> f32 {
    let (mut diff, mut lum, mut n) = (0.0, 0.0, 0);
    for (i, (ca, cb)) in a.iter().zip(b).enumerate() {
        if !covered(i) {
            continue;
        }
        diff += (0..3).map(|k| (ca[k] - cb[k]).abs()).sum::<f32>() / 3.0;
        lum += 0.2126 * ca[0] + 0.7152 * ca[1] + 0.0722 * ca[2];
        n += 1;
    }
    assert!(n > 0, "no pixel covered");
    diff / lum.max(1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_do_not_change_and_a_brighter_one_does() {
        let a = vec![[0.5, 0.5, 0.5, 1.0]; 4];
        assert_eq!(relative_change(&a, &a, |_| true), 0.0);
        let b = vec![[0.6, 0.5, 0.5, 1.0]; 4];
        // Mean |Δ| = 0.1 / 3 over a luminance of 0.5.
        let c = relative_change(&a, &b, |_| true);
        assert!((c - 0.1 / 3.0 / 0.5).abs() < 1e-6, "{c}");
        // A difference only where nothing is covered does not count.
        let mut d = a.clone();
        d[0] = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(relative_change(&a, &d, |i| i != 0), 0.0);
    }
}
