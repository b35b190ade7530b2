//! The commands and options people reach for: `convert`, `validate`, JPEG and transparent
//! output, progress lines for a log, on the demo and corpus files.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::lucent;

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
    assert!(
        out.stderr.is_empty() && out.stdout.is_empty(),
        "quiet success"
    );
    assert_eq!(&std::fs::read(&glb).unwrap()[..4], b"glTF");
    succeeds(&lucent(&["convert", s(&glb), s(&gltf)]));
    assert!(
        dir.join("back.bin").exists(),
        "the GLB's binary chunk became a file"
    );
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
        let mut args = vec!["render", "--validate", "--size", "64x40"];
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
        "--validate",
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

/// The default progress over a pipe (a log, a CI job): plain lines every 10 s, no bar. The
/// time limit makes the render last at least 11 s whatever the machine's speed, and the
/// progress is reported before the limit is checked, so a line is due by the last batch.
#[test]
fn default_progress_writes_lines_when_stderr_is_not_a_terminal() {
    let dir = temp("progress-auto");
    let out = lucent(&[
        "render",
        "--renderer",
        "pathtrace",
        "--spp",
        "1000000",
        "--time-limit",
        "11s",
        "--size",
        "16x10",
        "-o",
        s(&dir.join("pt.png")),
    ]);
    succeeds(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err
        .lines()
        .find(|l| l.starts_with("lucent: path tracing "))
        .unwrap_or_else(|| panic!("a progress line: {err}"));
    assert!(
        line.contains("/1000000 spp") && line.contains("s elapsed"),
        "{line}"
    );
    assert!(
        !err.contains('\r') && !err.contains('\u{1b}'),
        "no bar: {err:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--validate` on every render: any validation-layer message fails the command.
fn render_ok(extra: &[&str]) -> Output {
    let mut args = vec!["render", "--validate"];
    args.extend(extra);
    let out = lucent(&args);
    succeeds(&out);
    out
}

fn rgba(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

/// A file's extensions, cameras and lights in the tree, render-node names and world
/// bounds, and texture sizes as the image files themselves give them.
#[test]
fn info_lists_what_the_file_holds() {
    let Some(lamp) = corpus("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf") else {
        return;
    };
    let v = lucent_json(&["info", "--json", "--tree", &lamp]);
    let used = v["extensions"]["used"].as_array().unwrap();
    assert!(used.contains(&"KHR_lights_punctual".into()), "{used:?}");
    let lights: Vec<u64> = v["tree"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n["light"].as_u64())
        .collect();
    assert_eq!(lights, [0, 1, 2, 3, 4]);
    let folder = Path::new(&lamp).parent().unwrap();
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&lamp).unwrap()).unwrap();
    let textures = v["textures"].as_array().unwrap();
    assert_eq!(textures.len(), 7);
    for t in textures {
        let image = t["image"].as_u64().unwrap() as usize;
        let file = folder.join(doc["images"][image]["uri"].as_str().unwrap());
        let (w, h) = image::image_dimensions(&file).unwrap();
        assert_eq!(
            (t["width"].as_u64(), t["height"].as_u64()),
            (Some(w.into()), Some(h.into()))
        );
    }
    let text = String::from_utf8(lucent(&["info", "--tree", &lamp]).stdout).unwrap();
    assert!(
        text.contains("light 4") && text.contains("textures:"),
        "{text}"
    );

    let Some(cameras) = corpus("Cameras/glTF/Cameras.gltf") else {
        return;
    };
    let v = lucent_json(&["info", "--json", "--tree", &cameras]);
    let placed: Vec<(u64, u64)> = v["tree"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| Some((n["node"].as_u64()?, n["camera"].as_u64()?)))
        .collect();
    assert_eq!(placed, [(1, 0), (2, 1)]);

    // Box: a unit cube about the origin under a rotation that keeps it one.
    let bx = corpus("Box/glTF/Box.gltf").unwrap();
    let v = lucent_json(&["info", "--json", &bx]);
    let rn = &v["render_nodes"][0];
    assert_eq!(rn["name"], serde_json::Value::Null);
    for (key, sign) in [("min", -1.0), ("max", 1.0)] {
        for c in rn["bounds"][key].as_array().unwrap() {
            assert!((c.as_f64().unwrap() - sign * 0.5).abs() < 1e-5, "{rn}");
        }
    }
    let demo = lucent_json(&["info", "--json", "--tree"]);
    let engine = demo["render_nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "Engine")
        .expect("the demo's engine");
    let (lo, hi) = (&engine["bounds"]["min"], &engine["bounds"]["max"]);
    assert!((0..3).all(|k| lo[k].as_f64() < hi[k].as_f64()), "{engine}");
}

#[test]
fn info_lists_variants_by_name() {
    let Some(shoe) = corpus("MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf") else {
        return;
    };
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&shoe).unwrap()).unwrap();
    let names: Vec<&serde_json::Value> = doc["extensions"]["KHR_materials_variants"]["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| &v["name"])
        .collect();
    let v = lucent_json(&["info", "--json", &shoe]);
    let listed: Vec<&serde_json::Value> = v["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| &v["name"])
        .collect();
    assert_eq!(listed, names);
    let text = String::from_utf8(lucent(&["info", &shoe]).stdout).unwrap();
    assert!(text.contains("variants: 0 \"midnight\""), "{text}");
}

fn lucent_json(args: &[&str]) -> serde_json::Value {
    let out = lucent(args);
    succeeds(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Data URIs out to files and back in: the scene is the same at every step.
#[test]
fn convert_extracts_and_embeds_buffers_and_images() {
    let Some(boxed) = corpus("BoxTextured/glTF-Embedded/BoxTextured.gltf") else {
        return;
    };
    let dir = temp("extract");
    let (apart, together) = (dir.join("apart"), dir.join("together"));
    std::fs::create_dir_all(&apart).unwrap();
    std::fs::create_dir_all(&together).unwrap();
    let split = apart.join("box.gltf");
    succeeds(&lucent(&["convert", "--extract", &boxed, s(&split)]));
    assert_eq!(files_in(&apart), ["box.bin", "box.gltf", "image0.png"]);
    let text = std::fs::read_to_string(&split).unwrap();
    assert!(!text.contains("data:"), "{text}");
    let info = lucent_json(&["info", "--json", s(&split)]);
    let (w, h) = image::image_dimensions(apart.join("image0.png")).unwrap();
    assert_eq!(info["textures"][0]["width"], w);
    assert_eq!(info["textures"][0]["height"], h);

    let joined = together.join("box.gltf");
    succeeds(&lucent(&["convert", "--embed", s(&split), s(&joined)]));
    assert_eq!(files_in(&together), ["box.gltf"]);
    let back: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&joined).unwrap()).unwrap();
    assert!(back["buffers"][0]["uri"]
        .as_str()
        .unwrap()
        .starts_with("data:"));
    assert!(back["images"][0]["uri"]
        .as_str()
        .unwrap()
        .starts_with("data:image/png;base64,"));
    let original = lucent_json(&["info", "--json", &boxed]);
    for v in [&info, &lucent_json(&["info", "--json", s(&joined)])] {
        assert_eq!(v["counts"], original["counts"]);
        assert_eq!(v["render_nodes"], original["render_nodes"]);
        assert_eq!(v["textures"], original["textures"]);
    }
    let glb = dir.join("box.glb");
    let out = lucent(&["convert", "--embed", &boxed, s(&glb)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!glb.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--auto-frame` ignores the file's cameras: the image is that of the same file with its
/// camera nodes deleted.
#[test]
fn auto_frame_frames_the_scene_even_with_cameras() {
    let Some(cameras) = corpus("Cameras/glTF/Cameras.gltf") else {
        return;
    };
    let dir = temp("frame");
    let bare = dir.join("bare.gltf");
    succeeds(&lucent(&[
        "edit",
        &cameras,
        "-o",
        s(&bare),
        "--op",
        "delete 2",
        "--op",
        "delete 1",
    ]));
    assert_eq!(
        lucent_json(&["info", "--json", s(&bare)])["counts"]["nodes"],
        1
    );
    let (framed, plain, own) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    render_ok(&[
        &cameras,
        "--auto-frame",
        "--size",
        "48x32",
        "-o",
        s(&framed),
    ]);
    render_ok(&[s(&bare), "--size", "48x32", "-o", s(&plain)]);
    render_ok(&[&cameras, "--size", "48x32", "-o", s(&own)]);
    assert_eq!(rgba(&framed), rgba(&plain));
    assert_ne!(
        rgba(&framed),
        rgba(&own),
        "the file's camera sees otherwise"
    );
    let out = lucent(&["render", &cameras, "--auto-frame", "--camera", "0"]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// N frames turning about the scene: the first is the plain render, the half turn differs.
#[test]
fn turntable_renders_numbered_frames() {
    let dir = temp("turntable");
    let pattern = dir.join("turn_##.png");
    let out = render_ok(&["--turntable", "4", "--size", "40x24", "-o", s(&pattern)]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("4 frames"));
    assert_eq!(
        files_in(&dir),
        ["turn_00.png", "turn_01.png", "turn_02.png", "turn_03.png"]
    );
    let plain = dir.join("plain.png");
    render_ok(&["--size", "40x24", "-o", s(&plain)]);
    assert_eq!(rgba(&dir.join("turn_00.png")), rgba(&plain));
    assert_ne!(rgba(&dir.join("turn_02.png")), rgba(&plain));
    let out = lucent(&["render", "--turntable", "4", "-o", s(&dir.join("one.png"))]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("####"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A time limit stops accumulating and writes: far fewer samples than asked for.
#[test]
fn time_limit_stops_the_path_tracer_and_writes() {
    let dir = temp("time-limit");
    let png = dir.join("pt.png");
    let out = render_ok(&[
        "--renderer",
        "pathtrace",
        "--spp",
        "1000000",
        "--time-limit",
        "1s",
        "--size",
        "32x20",
        "--progress",
        "none",
        "-o",
        s(&png),
    ]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let spp: u64 = err
        .split("path-traced, ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no spp in {err}"));
    assert!((1..1_000_000).contains(&spp), "{err}");
    assert_eq!(rgba(&png).dimensions(), (32, 20));
    let out = lucent(&["render", "--time-limit", "1s", "-o", s(&png)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pathtrace"));
    let out = lucent(&["render", "--time-limit", "soon", "-o", s(&png)]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// EXR AOVs carry channel names compositing tools read: `Z`, and an integer `id`.
#[test]
fn exr_aovs_have_named_channels() {
    use exr::prelude::*;
    let dir = temp("aov");
    let read = |path: &Path| {
        read_all_flat_layers_from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    };
    let depth = dir.join("depth.exr");
    render_ok(&["--aov", "depth", "--size", "32x20", "-o", s(&depth)]);
    let image = read(&depth);
    let channels = &image.layer_data[0].channel_data.list;
    let names: Vec<String> = channels.iter().map(|c| c.name.to_string()).collect();
    assert_eq!(names, ["Z"]);
    let FlatSamples::F32(z) = &channels[0].sample_data else {
        panic!("depth is 32-bit float");
    };
    assert!(z[0].is_infinite(), "the sky corner is at infinity");
    assert!(z[10 * 32 + 16].is_finite() && z[10 * 32 + 16] > 0.0);

    let id = dir.join("id.exr");
    render_ok(&["--aov", "id", "--size", "32x20", "-o", s(&id)]);
    let image = read(&id);
    let channels = &image.layer_data[0].channel_data.list;
    assert_eq!(channels.len(), 1);
    assert_eq!(channels[0].name.to_string(), "id");
    let FlatSamples::U32(ids) = &channels[0].sample_data else {
        panic!("ids are 32-bit integers");
    };
    assert_eq!(ids[0], u32::MAX, "nothing hit in the corner");
    assert!(
        ids[10 * 32 + 16] < 6,
        "a render node of the demo in the middle"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
