//! The commands and options people reach for: `convert`, `validate`, JPEG and transparent
//! output, progress lines for a log, on the demo and corpus files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lucent(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lucent"))
        .args(args)
        .env_remove("LUCENT_LOG")
        .output()
        .expect("run lucent")
}

fn succeeds(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn corpus(rel: &str) -> Option<String> {
    lucent_testdata::corpus().map(|c| c.file(rel).to_str().unwrap().to_owned())
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lucent-cmd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn info_json(path: &str) -> serde_json::Value {
    let out = lucent(&["info", "--json", path]);
    succeeds(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// .gltf → .glb → .gltf keeps what the file holds: counts and render nodes are equal.
#[test]
fn convert_round_trips_between_containers() {
    let Some(truck) = corpus("CesiumMilkTruck/glTF/CesiumMilkTruck.gltf") else {
        return;
    };
    let dir = temp("convert");
    let glb = dir.join("truck.glb");
    let gltf = dir.join("back.gltf");
    let out = lucent(&["convert", &truck, s(&glb)]);
    succeeds(&out);
    assert!(out.stderr.is_empty() && out.stdout.is_empty(), "quiet success");
    assert_eq!(&std::fs::read(&glb).unwrap()[..4], b"glTF");
    succeeds(&lucent(&["convert", s(&glb), s(&gltf)]));
    assert!(dir.join("back.bin").exists(), "the GLB's binary chunk became a file");
    let (a, b) = (info_json(&truck), info_json(s(&gltf)));
    assert_eq!(a["counts"], b["counts"]);
    assert_eq!(a["render_nodes"], b["render_nodes"]);

    let out = lucent(&["convert", &truck, s(&dir.join("x.obj"))]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!dir.join("x.obj").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn validate_reports_errors_with_pointers_and_exit_code() {
    let dir = temp("validate");
    let bad = dir.join("cycle.gltf");
    std::fs::write(
        &bad,
        r#"{"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}]}"#,
    )
    .unwrap();
    let out = lucent(&["validate", "--json", s(&bad)]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["valid"], false);
    assert_eq!(v["errors"], 1);
    let issue = &v["issues"][0];
    assert_eq!(issue["severity"], "error");
    assert!(
        issue["pointer"].as_str().unwrap().starts_with("/nodes/"),
        "{issue}"
    );

    let schema = dir.join("mode.gltf");
    std::fs::write(
        &schema,
        r#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {}, "mode": 9}]}]}"#,
    )
    .unwrap();
    let out = lucent(&["validate", s(&schema)]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("error   /meshes/0/primitives/0/mode"),
        "{text}"
    );

    let Some(duck) = corpus("Duck/glTF-Quantized/Duck.gltf") else {
        return;
    };
    let out = lucent(&["validate", "--json", &duck]);
    succeeds(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["valid"], true);
    assert_eq!(v["issues"], serde_json::json!([]));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// JPEG output, and a transparent PNG whose alpha is the coverage: the sky corner is
/// transparent, the car in the middle opaque.
#[test]
fn render_writes_jpeg_and_transparent_png() {
    let dir = temp("formats");
    let jpg = dir.join("demo.jpg");
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "--size", "64x40"];
        args.extend(extra);
        let out = lucent(&args);
        succeeds(&out);
        out
    };
    render(&["-o", s(&jpg)]);
    let img = image::open(&jpg).unwrap();
    assert_eq!(img.color(), image::ColorType::Rgb8);
    assert_eq!((img.width(), img.height()), (64, 40));

    let png = dir.join("alpha.png");
    render(&["--transparent", "-o", s(&png)]);
    let rgba = image::open(&png).unwrap().to_rgba8();
    assert_eq!(rgba.get_pixel(0, 0)[3], 0, "the sky is transparent");
    assert_eq!(rgba.get_pixel(32, 20)[3], 255, "the demo's car is opaque");
    let opaque = dir.join("opaque.png");
    render(&["-o", s(&opaque)]);
    let plain = image::open(&opaque).unwrap().to_rgba8();
    assert!(plain.pixels().all(|p| p[3] == 255));
    assert_eq!(
        plain.get_pixel(32, 20).0[..3],
        rgba.get_pixel(32, 20).0[..3],
        "the same colour where covered"
    );

    let out = lucent(&["render", "--transparent", "-o", s(&jpg)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no alpha"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn progress_lines_for_a_log() {
    let dir = temp("progress");
    let out = lucent(&[
        "render",
        "--renderer",
        "pathtrace",
        "--spp",
        "4",
        "--size",
        "32x20",
        "--progress",
        "lines",
        "-o",
        s(&dir.join("pt.png")),
    ]);
    succeeds(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("lucent: path tracing "))
        .collect();
    assert!(
        lines.last().is_some_and(|l| l.contains("4/4 spp (100%)")),
        "{err}"
    );
    assert!(!err.contains('\r'), "no bar redraws: {err:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
