//! An extension a file *requires* is rendered or refused, never accepted and ignored: the
//! demo scene saved as glTF, then made to require an extension.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::lucent;

fn text(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The demo with `extension` (payload `payload`) given to its first material by `lucent edit`,
/// saved in `dir`, then listed in `extensionsRequired` too.
fn demo_requiring(dir: &Path, extension: &str, payload: serde_json::Value) -> PathBuf {
    let path = dir.join(format!("{extension}.gltf"));
    let patch = serde_json::json!({"extensions": { extension: payload }});
    let op = format!("set_material 0 {patch}");
    let out = lucent(&["edit", "--demo", "-o", text(&path), "--op", &op]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert!(
        doc["extensionsUsed"]
            .as_array()
            .is_some_and(|u| u.iter().any(|e| e == extension)),
        "the editor lists {extension} as used"
    );
    doc["extensionsRequired"] = serde_json::json!([extension]);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path
}

fn error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    err
}

#[test]
fn required_extensions_are_rendered_or_refused() {
    let dir = std::env::temp_dir().join(format!("lucent-required-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("out.png");
    let render = |file: &Path, renderer: &str| {
        lucent(&[
            "render",
            text(file),
            "--renderer",
            renderer,
            "--size",
            "24x16",
            "--spp",
            "1",
            "-o",
            text(&png),
        ])
    };

    // A material extension nothing renders (here the proposed volume scattering): refused at
    // load, by name, whichever renderer.
    let scatter = demo_requiring(
        &dir,
        "KHR_materials_volume_scatter",
        serde_json::json!({"multiscatterColor": [1, 1, 1]}),
    );
    for renderer in ["raster", "pathtrace"] {
        let err = error_line(&render(&scatter, renderer));
        assert!(
            err.contains("requires extension KHR_materials_volume_scatter"),
            "{err}"
        );
    }

    // Transmission, volume, dispersion and diffuse transmission: both renderers render them.
    for (extension, payload) in [
        (
            "KHR_materials_transmission",
            serde_json::json!({"transmissionFactor": 1}),
        ),
        (
            "KHR_materials_volume",
            serde_json::json!({"thicknessFactor": 1}),
        ),
        (
            "KHR_materials_dispersion",
            serde_json::json!({"dispersion": 1}),
        ),
        (
            "KHR_materials_diffuse_transmission",
            serde_json::json!({"diffuseTransmissionFactor": 1}),
        ),
    ] {
        let file = demo_requiring(&dir, extension, payload);
        for renderer in ["raster", "pathtrace"] {
            let _ = std::fs::remove_file(&png);
            let out = render(&file, renderer);
            assert!(
                out.status.success(),
                "{extension}, {renderer}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(png.exists());
        }
    }

    // Clearcoat is rendered by both.
    let coat = demo_requiring(
        &dir,
        "KHR_materials_clearcoat",
        serde_json::json!({"clearcoatFactor": 1}),
    );
    for renderer in ["raster", "pathtrace"] {
        let out = render(&coat, renderer);
        assert!(
            out.status.success(),
            "{renderer}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
