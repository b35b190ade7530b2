//! The `lucent` binary behaves like a good Unix tool: help, JSON that scripts can rely on,
//! one clear error line and exit code 1 on bad input.

use std::path::PathBuf;

mod common;
use common::lucent;

/// `rel` in the shared corpus; `None` (skipped) only where `lucent_testdata` allows it, and a
/// file the corpus lacks fails.
fn corpus(rel: &str) -> Option<PathBuf> {
    lucent_testdata::corpus().map(|c| c.file(rel))
}

#[test]
fn help_lists_the_commands() {
    let out = lucent(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for command in [
        "info", "render", "edit", "convert", "validate", "view", "devices", "bench",
    ] {
        assert!(text.contains(&format!("  {command} ")), "{command}: {text}");
    }
}

#[test]
fn info_on_the_demo_prints_counts_and_render_nodes() {
    let out = lucent(&["info"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("render nodes 6"), "{text}");
    assert!(text.contains("node 4 \"Engine\" primitive 1"), "{text}");
}

#[test]
fn info_json_has_exactly_the_documented_shape() {
    let out = lucent(&["info", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let top: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        top,
        [
            "file",
            "scene",
            "counts",
            "extensions",
            "variants",
            "materials",
            "textures",
            "render_primitives",
            "render_nodes",
            "animations",
            "deformations"
        ]
    );
    let counts: Vec<&str> = v["counts"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let expected = [
        "nodes",
        "meshes",
        "primitives",
        "render_nodes",
        "render_primitives",
        "materials",
        "lights",
        "cameras",
        "animations",
        "skins",
    ];
    assert_eq!(counts, expected);
    assert_eq!(v["counts"]["render_nodes"], 6);
    assert_eq!(v["scene"], 0);
    let rn = &v["render_nodes"][3];
    let keys: Vec<&str> = rn.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(
        keys,
        [
            "node",
            "name",
            "primitive",
            "instance",
            "material",
            "render_prim",
            "skin",
            "visible",
            "world",
            "bounds"
        ]
    );
    assert_eq!(rn["skin"], serde_json::Value::Null);
    assert_eq!(rn["world"].as_array().unwrap().len(), 16);
    assert_eq!(rn["world"][15], 1.0);
    let rp = &v["render_primitives"][0];
    let keys: Vec<&str> = rp.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["mesh", "primitive", "vertex_count", "index_count"]);
    assert_eq!(rp["vertex_count"], 24);
    assert_eq!(rp["index_count"], 36);
}

#[test]
fn info_on_a_corpus_file_matches_its_manifest() {
    let Some(path) = corpus("SimpleInstancing/glTF-Binary/SimpleInstancing.glb") else {
        return;
    };
    let out = lucent(&["info", "--json", "--tree", path.to_str().unwrap()]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["counts"]["render_nodes"], 125);
    assert_eq!(v["render_nodes"][124]["instance"], 124);
    assert!(v["tree"].is_array());
}

#[test]
fn a_missing_file_is_one_error_line_and_exit_code_1() {
    let out = lucent(&["info", "/nonexistent/model.glb"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("/nonexistent/model.glb") && err.contains("No such file"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn garbage_and_unsupported_files_fail_cleanly() {
    let dir = std::env::temp_dir().join(format!("lucent-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbage = dir.join("garbage.gltf");
    std::fs::write(
        &garbage,
        b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [{\"children\": [0]}]}",
    )
    .unwrap();
    let out = lucent(&["info", garbage.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("garbage.gltf") && err.contains("node 0"),
        "{err}"
    );
    assert!(!err.contains("panicked") && !err.contains("backtrace"));

    let bin = dir.join("random.glb");
    std::fs::write(
        &bin,
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let out = lucent(&["info", bin.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    std::fs::remove_dir_all(&dir).unwrap();

    if let Some(p) = corpus("AG_Compatibility_05/Compatibility_05.gltf") {
        let out = lucent(&["info", p.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains("FAKE_materials_quantumRendering"), "{err}");
    }
}

#[test]
fn bad_options_are_usage_errors() {
    let out = lucent(&["info", "--scene", "notanumber"]);
    assert_eq!(out.status.code(), Some(2));
    let out = lucent(&["info", "--scene", "5"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("no scene 5"));
}

#[test]
fn bench_scene_reports_json() {
    let out = lucent(&[
        "bench",
        "scene",
        "--nodes",
        "2000",
        "--iterations",
        "3",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["nodes"], 2000);
    let rn = v["render_nodes"].as_u64().unwrap();
    assert!(
        rn > 1000 && rn < 4000,
        "about 60% of nodes with 1-3 primitives: {rn}"
    );
    assert!(v["parse_scene_ms"].as_f64().unwrap() > 0.0);
    assert!(v["render_nodes_marked_per_edit"].as_f64().unwrap() >= 1.0);
}

#[test]
fn render_writes_png_exr_and_aovs_and_refuses_bad_requests() {
    let dir = std::env::temp_dir().join(format!("lucent-render-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("demo.png");
    let out = lucent(&[
        "render",
        "--size",
        "64x40",
        "--validate",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (64, 40));
    let summary = String::from_utf8_lossy(&out.stderr);
    assert!(
        summary.contains("raster") && summary.contains("64x40"),
        "{summary}"
    );

    let exr = dir.join("pt.exr");
    let out = lucent(&[
        "render",
        "--renderer",
        "pathtrace",
        "--spp",
        "2",
        "--size",
        "32x20",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&exr).unwrap().len() > 0);

    let id = dir.join("id.png");
    let out = lucent(&[
        "render",
        "--aov",
        "id",
        "--size",
        "32x20",
        "-o",
        id.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let ids = image::open(&id).unwrap().to_rgba8();
    let distinct: std::collections::HashSet<[u8; 4]> = ids.pixels().map(|p| p.0).collect();
    assert!(
        distinct.len() >= 3,
        "sky, ground and car have different id colours"
    );

    for (args, needle) in [
        (vec!["render", "-o", "x.bmp"], ".png, .jpg or .exr"),
        (
            vec!["render", "--camera", "9", "-o", "x.png"],
            "no camera 9",
        ),
        (
            vec!["render", "/nonexistent.glb", "-o", "x.png"],
            "No such file",
        ),
        (
            vec!["render", "--env", "nope.txt", "-o", "x.png"],
            "environment",
        ),
    ] {
        let out = lucent(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert_eq!(lucent(&["render", "--size", "0x10"]).status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn edit_applies_ops_and_writes_nothing_on_error() {
    let dir = std::env::temp_dir().join(format!("lucent-edit-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_path = dir.join("car.glb");
    let out = lucent(&[
        "edit",
        "--demo",
        "-o",
        out_path.to_str().unwrap(),
        "--op",
        r#"duplicate "WheelFront""#,
        "--op",
        "translate WheelFront.001 0 0 1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = lucent(&["info", "--json", out_path.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(v["counts"]["render_nodes"], 7);

    let bad = dir.join("bad.glb");
    let out = lucent(&[
        "edit",
        "--demo",
        "-o",
        bad.to_str().unwrap(),
        "--op",
        "delete Nowhere",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("\"Nowhere\""));
    assert!(!bad.exists(), "nothing is written when an edit fails");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// BoxAnimated moves its box: an animation sequence renders one numbered PNG per frame
/// (first and last differ, frames at the same time agree), an animated GIF holds every
/// frame, `info` lists the animation, and an unknown animation is refused by name.
#[test]
fn animations_render_as_sequences_and_are_listed() {
    let Some(file) = corpus("BoxAnimated/glTF-Binary/BoxAnimated.glb") else {
        return;
    };
    let file = file.to_str().unwrap();
    let out = lucent(&["info", file]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("animations:") && text.contains("channel(s)"),
        "{text}"
    );

    let dir = std::env::temp_dir().join(format!("lucent-anim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pattern = dir.join("box_##.png");
    let render = |extra: &[&str]| {
        // A fixed camera: a framing camera is chosen at the first pose rendered.
        let mut args = vec![
            "render",
            file,
            "--size",
            "48x32",
            "--validate",
            "--look-at",
            "0,3,12,0,0,0",
        ];
        args.extend_from_slice(extra);
        let out = lucent(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    render(&["--frames", "0:2:1", "-o", pattern.to_str().unwrap()]);
    let frame = |k: usize| {
        image::open(dir.join(format!("box_{k:02}.png")))
            .unwrap()
            .to_rgba8()
    };
    assert!(
        !dir.join("box_03.png").exists(),
        "three frames: 0, 1 and 2 s"
    );
    assert!(frame(0) != frame(2), "the box moved");
    let single = dir.join("at_two.png");
    render(&["--time", "2", "-o", single.to_str().unwrap()]);
    assert!(
        image::open(&single).unwrap().to_rgba8() == frame(2),
        "--time 2 renders the sequence's frame at 2 s"
    );

    let gif = dir.join("box.gif");
    render(&[
        "--animation",
        "0",
        "--frames",
        "0:2:1",
        "-o",
        gif.to_str().unwrap(),
    ]);
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let frames = image::AnimationDecoder::into_frames(decoder)
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 3);

    let out = lucent(&[
        "render",
        file,
        "--animation",
        "nope",
        "-o",
        single.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nope"), "{err}");
    let out = lucent(&[
        "render",
        file,
        "--frames",
        "0:1:2",
        "-o",
        single.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "a sequence needs #### or .gif");
    let _ = std::fs::remove_dir_all(&dir);
}
