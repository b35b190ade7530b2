//! The real `lucent view` window under Xvfb (lavapipe, validation layer on: any message fails
//! the run): picking, an edit and its surgical sync, undo, a screenshot, and real X11 input
//! sent with `xdotool`; and once on Wayland, under weston's headless compositor.
//!
//! Without `xvfb-run` (or `xdotool`, `weston`) the tests say so and pass, except where data is required
//! (`CI=true` or `LUCENT_REQUIRE_DATA=1`): there a missing tool fails them.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use lucent_scene::Scene;
use lucent_view::camera::OrbitCamera;

const W: u32 = 1000;
const H: u32 = 600;

fn have(tool: &str) -> bool {
    let found = Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            !lucent_testdata::data_required(),
            "{tool} is missing (install it with scripts/setup.sh); required because CI=true or LUCENT_REQUIRE_DATA=1"
        );
        eprintln!("SKIPPED: {tool} is not installed (scripts/setup.sh installs it)");
    }
    found
}

/// Builds the `lucent` binary (another package's binary cannot be named from here) and returns
/// its path next to this test's executable.
fn lucent_bin() -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "-q", "-p", "lucent", "--bin", "lucent"])
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building lucent failed");
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe.parent().and_then(Path::parent).expect("target/debug");
    let bin = dir.join("lucent");
    assert!(bin.is_file(), "{} missing", bin.display());
    bin
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn demo() -> Scene {
    Scene::new(lucent_scene::demo::demo_model()).expect("demo")
}

/// Window coordinates of a world point in the viewport of a `W`×`H` window, through the
/// camera the window starts with.
fn project(scene: &Scene, p: Vec3) -> (f32, f32) {
    project_in(scene, p, (W, H))
}

/// The same in a window of `size` (logical pixels).
fn project_in(scene: &Scene, p: Vec3, (w, h): (u32, u32)) -> (f32, f32) {
    let (lo, hi) = scene.world_bounds().expect("bounds");
    let cam = OrbitCamera::framing(lo, hi).camera();
    let vw = w as f32 - lucent_view::TREE_WIDTH - lucent_view::INSPECTOR_WIDTH;
    let vh = h as f32 - lucent_view::STATUS_HEIGHT;
    let clip = cam.projection_matrix(vw / vh) * cam.view() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    (
        lucent_view::TREE_WIDTH + (ndc.x * 0.5 + 0.5) * vw,
        (ndc.y * 0.5 + 0.5) * vh,
    )
}

/// A point on the front wheel's tread, facing the camera.
fn front_wheel_pixel(scene: &Scene) -> (f32, f32) {
    front_wheel_pixel_in(scene, (W, H))
}

fn front_wheel_pixel_in(scene: &Scene, size: (u32, u32)) -> (f32, f32) {
    let node = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("WheelFront".into()))
        .expect("WheelFront");
    let centre = Vec3::from(scene.node_world(node).expect("world").translation);
    project_in(scene, centre + Vec3::new(0.3, -0.22, 0.28), size)
}

fn view(bin: &Path, dir: &Path, script: &serde_json::Value) -> std::process::Output {
    view_file(bin, dir, None, script)
}

/// `lucent view [FILE]` under Xvfb with validation, running `script`.
fn view_file(
    bin: &Path,
    dir: &Path,
    file: Option<&Path>,
    script: &serde_json::Value,
) -> std::process::Output {
    let path = dir.join("steps.json");
    std::fs::write(&path, expand_test_drags(script).to_string()).expect("write script");
    let mut cmd = Command::new("xvfb-run");
    cmd.args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(bin)
        .arg("view");
    if let Some(f) = file {
        cmd.arg(f);
    }
    // The file dialog opens in the working directory.
    cmd.args(["--validate", "--size", &format!("{W}x{H}"), "--script"])
        .arg(&path)
        .current_dir(dir)
        .output()
        .expect("xvfb-run runs")
}

/// Expands the tests' shorthand `{"step": "test_drag", "widget": W, "dx": [a, b]}` into the
/// steps of a mouse drag on widget W: press on it, move `a` then `b` pixels right, a frame
/// after each, release.
fn expand_test_drags(script: &serde_json::Value) -> serde_json::Value {
    let steps = script.as_array().expect("a script is an array");
    let expanded = steps.iter().flat_map(|step| {
        if step["step"] != "test_drag" {
            return vec![step.clone()];
        }
        let (widget, dx) = (&step["widget"], &step["dx"]);
        let mut out = vec![
            serde_json::json!({"step": "move_to_widget", "widget": widget}),
            serde_json::json!({"step": "wait_frames", "frames": 1}),
            serde_json::json!({"step": "mouse_press"}),
        ];
        for d in dx.as_array().expect("dx: [a, b]") {
            out.push(serde_json::json!({"step": "move_to_widget", "widget": widget, "dx": d}));
            out.push(serde_json::json!({"step": "wait_frames", "frames": 1}));
        }
        out.push(serde_json::json!({"step": "mouse_release"}));
        out
    });
    serde_json::Value::Array(expanded.collect())
}

fn check(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "lucent view failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn click_selects_the_wheel_an_edit_uploads_only_its_node_and_undo_restores_it() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-click");
    let scene = demo();
    let (x, y) = front_wheel_pixel(&scene);
    let node = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("WheelFront".into()))
        .expect("WheelFront");
    let t0 = scene.model().doc.nodes[node]
        .translation
        .map_or([0.0; 3], |t| t.map(|v| v as f32));
    let moved = [t0[0] + 0.5, t0[1], t0[2]];
    let own = scene.registry().render_nodes_for_node(node).len();
    let shot = dir.join("shot.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click", "x": x, "y": y},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "WheelFront"},
        {"step": "edit", "edit": {"op": "set_trs", "node": "WheelFront", "translation": moved}},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_trs", "node": "WheelFront", "translation": moved},
        {"step": "assert_last_sync", "render_node_entries": own},
        {"step": "assert_history", "len": 1},
        {"step": "assert_dirty", "dirty": true},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_trs", "node": "WheelFront", "translation": t0, "tolerance": 0.0},
        {"step": "assert_history", "len": 0},
        {"step": "assert_dirty", "dirty": false},
        {"step": "screenshot", "path": shot},
        {"step": "wait_frames", "frames": 1}
    ]);
    let out = view(&bin, &dir, &script);
    check(&out);

    let img = image::open(&shot).expect("screenshot written").to_rgba8();
    assert_eq!((img.width(), img.height()), (W, H));
    // The viewport shows the scene: many colours; the tree panel is UI: few, and different.
    let colours = |x0: u32, x1: u32| {
        let mut set = std::collections::HashSet::new();
        for yy in 0..H - 30 {
            for xx in x0..x1 {
                set.insert(img.get_pixel(xx, yy).0);
            }
        }
        set
    };
    let viewport = colours(
        lucent_view::TREE_WIDTH as u32 + 10,
        W - lucent_view::INSPECTOR_WIDTH as u32 - 10,
    );
    let tree = colours(0, lucent_view::TREE_WIDTH as u32 - 5);
    assert!(
        viewport.len() > 200,
        "viewport has {} colours",
        viewport.len()
    );
    assert!(tree.len() > 2, "the scene tree panel is empty");
    let px = img.get_pixel(x as u32, y as u32).0;
    assert!(
        px[0] < 60 && px[1] < 60 && px[2] < 60,
        "the tyre is dark, got {px:?}"
    );
}

#[test]
fn a_real_x11_click_through_xdotool_selects_the_wheel() {
    if !have("xvfb-run") || !have("xdotool") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-xdotool");
    let scene = demo();
    let (x, y) = front_wheel_pixel(&scene);
    let script = serde_json::json!([
        {"step": "wait_until_selected", "node": "WheelFront", "max_frames": 600},
        {"step": "assert_selection", "node": "WheelFront"}
    ]);
    let path = dir.join("steps.json");
    std::fs::write(&path, script.to_string()).expect("write script");
    // The window says "[ready]" in its title once the scene is on screen; xdotool waits for
    // that, then moves the real X pointer and clicks.
    let inner = format!(
        "'{bin}' view --validate --size {W}x{H} --script '{script}' & app=$!; \
         win=$(xdotool search --sync --name 'ready'); \
         xdotool mousemove --window \"$win\" {x} {y} click 1; \
         wait $app",
        bin = bin.display(),
        script = path.display(),
        x = x.round() as i32,
        y = y.round() as i32,
    );
    let out = Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1280x800x24",
            "timeout",
            "300",
            "sh",
            "-c",
            &inner,
        ])
        .output()
        .expect("xvfb-run runs");
    check(&out);
}

/// The viewport pixel at (`dx`, `dy`) from its top-left corner.
fn viewport_pixel(img: &image::RgbaImage, dx: u32, dy: u32) -> [u8; 4] {
    img.get_pixel(lucent_view::TREE_WIDTH as u32 + dx, dy).0
}

#[test]
fn switching_the_environment_changes_the_background_and_keeps_the_scene() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-environment");
    let (x, y) = front_wheel_pixel(&demo());
    let shots = ["sky", "black", "white"].map(|e| dir.join(format!("{e}.png")));
    let mut script = vec![serde_json::json!({"step": "wait_frames", "frames": 2})];
    for (env, shot) in ["sky", "black", "white"].iter().zip(&shots) {
        script.extend([
            serde_json::json!({"step": "render_settings", "environment": env}),
            serde_json::json!({"step": "wait_frames", "frames": 2}),
            serde_json::json!({"step": "screenshot", "path": shot}),
            serde_json::json!({"step": "wait_frames", "frames": 1}),
        ]);
    }
    check(&view(&bin, &dir, &serde_json::Value::Array(script)));

    let [sky, black, white] = shots.map(|p| image::open(&p).expect("screenshot").to_rgba8());
    // The viewport's top-left corner sees only the background.
    let (s, b, w) = (
        viewport_pixel(&sky, 4, 4),
        viewport_pixel(&black, 4, 4),
        viewport_pixel(&white, 4, 4),
    );
    assert!(b[..3].iter().all(|&c| c < 8), "black background is {b:?}");
    assert!(w[..3].iter().all(|&c| c > 180), "white background is {w:?}");
    assert!(
        s[2] > s[0] && s != b && s != w,
        "the sky is blue and neither black nor white: {s:?}"
    );
    // The tyre stays dark whatever lights it.
    for (name, img) in [("sky", &sky), ("black", &black), ("white", &white)] {
        let px = img.get_pixel(x as u32, y as u32).0;
        assert!(px[..3].iter().all(|&c| c < 90), "{name}: tyre is {px:?}");
    }
}

/// Logical pixels of the status bar at the window's foot, left out of golden comparisons:
/// it shows the measured frame rate, which differs from run to run.
const STATUS_BAR: u32 = 30;

/// The demo window as it opens — panels, viewport, raster image through the display pass —
/// matches its golden screenshot (`tests/golden/window-demo.png`; the renderers' rule: RMSE
/// of 8-bit RGBA within 3, `LUCENT_UPDATE_GOLDEN=1` rewrites it), the status bar left out.
#[test]
fn the_demo_window_matches_its_golden_screenshot() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-golden");
    let shot = dir.join("demo.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 3},
        {"step": "screenshot", "path": shot},
    ]);
    check(&view(&bin, &dir, &script));
    let img = image::open(&shot).expect("screenshot").to_rgba8();
    assert_eq!(img.dimensions(), (W, H), "logical size at scale 1");
    let kept = image::imageops::crop_imm(&img, 0, 0, W, H - STATUS_BAR).to_image();
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/window-demo.png");
    lucent_testdata::golden::check(&golden, kept.as_raw(), W, H - STATUS_BAR, 3.0)
        .unwrap_or_else(|e| panic!("{e}"));
}

/// The window on Wayland, with no X server at all: weston's headless backend is the
/// compositor and lavapipe presents through shared memory. The window says it is on Wayland,
/// its first frames match the X11 golden screenshot (same rule), and a resize, an edit with
/// its undo and vsync off all work there too.
#[test]
fn the_window_runs_on_wayland_and_matches_the_x11_golden() {
    if !have("weston") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-wayland");
    let runtime = dir.join("runtime");
    std::fs::create_dir_all(&runtime).expect("runtime dir");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700)).expect("chmod");
    let socket = "lucent-test";
    let mut weston = Command::new("weston")
        .args([
            "--backend=headless-backend.so",
            "--width=1280",
            "--height=800",
        ])
        .arg(format!("--socket={socket}"))
        .arg("--idle-time=0")
        .env("XDG_RUNTIME_DIR", &runtime)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join("weston.log")).expect("log"))
        .spawn()
        .expect("weston starts");
    let ready = (0..100).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(100));
        runtime.join(socket).exists()
    });
    let shot = dir.join("wayland.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_window_system", "system": "wayland"},
        {"step": "screenshot", "path": shot},
        {"step": "click_widget", "widget": "tree/Engine"},
        {"step": "wait_frames", "frames": 2},
        {"step": "test_drag", "widget": "inspector/translation/x", "dx": [20, 40]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 0},
        {"step": "resize", "width": 700, "height": 500},
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_vsync", "vsync": true},
    ]);
    let path = dir.join("steps.json");
    std::fs::write(&path, expand_test_drags(&script).to_string()).expect("write script");
    let out = ready.then(|| {
        Command::new(&bin)
            .args([
                "view",
                "--validate",
                "--size",
                &format!("{W}x{H}"),
                "--script",
            ])
            .arg(&path)
            .env("XDG_RUNTIME_DIR", &runtime)
            .env("WAYLAND_DISPLAY", socket)
            .env_remove("DISPLAY")
            .output()
            .expect("lucent runs")
    });
    let _ = weston.kill();
    let _ = weston.wait();
    let log = std::fs::read_to_string(dir.join("weston.log")).unwrap_or_default();
    let out = out.unwrap_or_else(|| panic!("weston did not open its socket:\n{log}"));
    check(&out);
    let img = image::open(&shot).expect("screenshot").to_rgba8();
    assert_eq!(img.dimensions(), (W, H), "logical size at scale 1");
    let kept = image::imageops::crop_imm(&img, 0, 0, W, H - STATUS_BAR).to_image();
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/window-demo.png");
    lucent_testdata::golden::check(&golden, kept.as_raw(), W, H - STATUS_BAR, 3.0)
        .unwrap_or_else(|e| panic!("{e}"));
}

/// The steps that name a file for the open Save as dialog: its file-name field has the focus
/// (Ctrl+A selects the offered name) and Enter saves.
fn save_in_file_dialog(name: &str) -> Vec<serde_json::Value> {
    vec![
        serde_json::json!({"step": "wait_frames", "frames": 3}),
        serde_json::json!({"step": "key", "key": "A", "ctrl": true}),
        serde_json::json!({"step": "text", "text": name}),
        serde_json::json!({"step": "wait_frames", "frames": 1}),
        serde_json::json!({"step": "key", "key": "Enter"}),
        serde_json::json!({"step": "wait_frames", "frames": 3}),
    ]
}

/// The steps that type `name` into the open file dialog's path field (`/` opens it, filled
/// with the dialog's folder) and submit it.
fn type_into_file_dialog(name: &str) -> Vec<serde_json::Value> {
    vec![
        serde_json::json!({"step": "wait_frames", "frames": 3}),
        serde_json::json!({"step": "key", "key": "Slash"}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "text", "text": format!("/{name}")}),
        serde_json::json!({"step": "wait_frames", "frames": 1}),
        serde_json::json!({"step": "key", "key": "Enter"}),
        serde_json::json!({"step": "wait_frames", "frames": 3}),
    ]
}

/// The file dialog: Ctrl+S on the demo, which has no file yet, asks where to save and saves
/// there; the scene row's "…" picks a file, which Merge then appends; a later Ctrl+S saves to
/// the chosen file again.
#[test]
fn the_file_dialog_saves_the_demo_and_picks_a_file_to_merge() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-file-dialog");
    let demo_nodes = demo().model().doc.nodes.len();
    let mut steps = vec![
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "key", "key": "S", "ctrl": true}),
    ];
    steps.extend(save_in_file_dialog("chosen.gltf"));
    steps.extend([
        serde_json::json!({"step": "assert_dirty", "dirty": false}),
        serde_json::json!({"step": "click_widget", "widget": "file/browse"}),
    ]);
    steps.extend(type_into_file_dialog("chosen.gltf"));
    steps.extend([
        serde_json::json!({"step": "click_widget", "widget": "file/merge"}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "assert_node_count", "count": 2 * demo_nodes + 1}),
        serde_json::json!({"step": "key", "key": "S", "ctrl": true}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "assert_dirty", "dirty": false}),
    ]);
    check(&view(&bin, &dir, &serde_json::Value::Array(steps)));
    let (saved_doc, _) = saved(&dir.join("chosen.gltf"));
    let nodes = saved_doc["nodes"].as_array().map_or(0, Vec::len);
    assert_eq!(
        nodes,
        2 * demo_nodes + 1,
        "the file chosen in the dialog holds the demo and its merged copy (under one new root)"
    );
}

/// While the file dialog is open it has the keyboard: Ctrl+Z there does not undo the edit
/// behind it. Ctrl+Shift+S asks where to save even when the document has a file.
#[test]
fn the_file_dialog_keeps_the_keyboard_while_open() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-dialog-keys");
    let mut steps = vec![
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "key", "key": "S", "ctrl": true}),
    ];
    steps.extend(save_in_file_dialog("first.gltf"));
    steps.extend([
        serde_json::json!({"step": "click_widget", "widget": "tree/Engine"}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "test_drag", "widget": "inspector/translation/x", "dx": [20, 40]}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "assert_history", "len": 1}),
        serde_json::json!({"step": "key", "key": "S", "ctrl": true, "shift": true}),
        serde_json::json!({"step": "wait_frames", "frames": 3}),
        serde_json::json!({"step": "key", "key": "Z", "ctrl": true}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "assert_history", "len": 1}),
        serde_json::json!({"step": "assert_dirty", "dirty": true}),
    ]);
    steps.extend(save_in_file_dialog("second.gltf"));
    steps.push(serde_json::json!({"step": "assert_dirty", "dirty": false}));
    check(&view(&bin, &dir, &serde_json::Value::Array(steps)));
    let nodes = |name: &str| saved(&dir.join(name)).0["nodes"].clone();
    assert_ne!(
        nodes("first.gltf"),
        nodes("second.gltf"),
        "Save as wrote the moved engine to the new file"
    );
}

/// The scene panel's file row: Merge appends a file under a new root (one undo step); Open is
/// refused while the document has unsaved changes, and replaces it once it has none.
#[test]
fn the_file_row_merges_and_opens_files_and_keeps_unsaved_changes() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-file");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/Box/Box.gltf");
    let file = file.canonicalize().expect("tests/data/Box");
    let opened = Scene::load(&file, &Default::default()).unwrap();
    let (demo_nodes, box_nodes) = (
        demo().model().doc.nodes.len(),
        opened.model().doc.nodes.len(),
    );
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "file/path"},
        {"step": "wait_frames", "frames": 1},
        {"step": "text", "text": file.display().to_string()},
        {"step": "wait_frames", "frames": 1},
        {"step": "click_widget", "widget": "file/merge"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_node_count", "count": demo_nodes + box_nodes + 1},
        {"step": "assert_history", "len": 1},
        {"step": "assert_dirty", "dirty": true},
        {"step": "click_widget", "widget": "file/open"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_node_count", "count": demo_nodes + box_nodes + 1},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_dirty", "dirty": false},
        {"step": "assert_node_count", "count": demo_nodes},
        {"step": "click_widget", "widget": "file/open"},
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_node_count", "count": box_nodes},
        {"step": "assert_history", "len": 0},
    ]);
    check(&view(&bin, &dir, &script));
}

/// The VSync setting recreates the swapchain: FIFO with it, MAILBOX or IMMEDIATE without
/// (Xvfb's lavapipe surface offers both), and the window keeps presenting frames either way.
#[test]
fn turning_vsync_off_and_on_switches_the_present_mode() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-vsync");
    let shot = dir.join("no-vsync.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_vsync", "vsync": true},
        {"step": "render_settings", "vsync": false},
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_vsync", "vsync": false},
        {"step": "screenshot", "path": shot},
        {"step": "render_settings", "vsync": true},
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_vsync", "vsync": true},
    ]);
    check(&view(&bin, &dir, &script));
    let img = image::open(&shot)
        .expect("a frame presented without vsync")
        .to_rgba8();
    assert_eq!(img.dimensions(), (W, H));
}

/// The demo's sun casts the car's shadow in raster mode; turning shadow maps off (the render
/// panel's setting, here through the script) lights the ground under the car again, so the
/// viewport gets brighter, and only there: the sky above keeps its colour.
#[test]
fn raster_shadow_maps_darken_the_ground_and_can_be_turned_off() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-shadows");
    let shots = ["on", "off"].map(|s| dir.join(format!("shadows-{s}.png")));
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "screenshot", "path": shots[0]},
        {"step": "render_settings", "shadow_map_size": 0},
        {"step": "wait_frames", "frames": 2},
        {"step": "screenshot", "path": shots[1]},
        {"step": "wait_frames", "frames": 1}
    ]);
    check(&view(&bin, &dir, &script));
    let [on, off] = shots.map(|p| image::open(&p).expect("screenshot").to_rgba8());
    let (w, h) = on.dimensions();
    let (left, right) = (
        lucent_view::TREE_WIDTH as u32,
        w - lucent_view::INSPECTOR_WIDTH as u32,
    );
    let mut darker = 0;
    // The viewport only: the panels show the setting itself.
    for y in 0..h - lucent_view::STATUS_HEIGHT as u32 {
        for x in left..right {
            let (a, b) = (on.get_pixel(x, y).0, off.get_pixel(x, y).0);
            let lum = |p: [u8; 4]| p[..3].iter().map(|&c| u32::from(c)).sum::<u32>();
            if lum(a) + 30 < lum(b) {
                darker += 1;
            }
            assert!(
                lum(a) <= lum(b) + 6,
                "pixel {x},{y} is brighter with shadows: {a:?} vs {b:?}"
            );
        }
    }
    assert!(darker > 150, "only {darker} pixels are in the car's shadow");
    assert_eq!(
        viewport_pixel(&on, 4, 4),
        viewport_pixel(&off, 4, 4),
        "the sky changed"
    );
}

#[test]
fn path_tracing_accumulates_restarts_on_an_edit_and_still_picks() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-pathtrace");
    let (x, y) = front_wheel_pixel(&demo());
    let shot = dir.join("traced.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "render_settings", "mode": "path_trace", "spp": 16, "bounces": 4},
        {"step": "wait_spp", "spp": 16, "max_frames": 200},
        {"step": "assert_spp", "spp": 16},
        {"step": "screenshot", "path": shot},
        {"step": "edit", "edit": {"op": "set_trs", "node": "Engine", "translation": [0.0, 1.28, 1.1]}},
        {"step": "wait_frames", "frames": 1},
        {"step": "assert_spp", "spp": 1},
        // Accumulating never holds input up: a click is picked from the traced ids at once.
        {"step": "click", "x": x, "y": y},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "WheelFront"},
        {"step": "wait_spp", "spp": 16, "max_frames": 200},
        {"step": "assert_spp", "spp": 16},
        {"step": "wait_frames", "frames": 3},
        {"step": "assert_spp", "spp": 16}
    ]);
    check(&view(&bin, &dir, &script));
    let img = image::open(&shot).expect("screenshot").to_rgba8();
    let px = img.get_pixel(x as u32, y as u32).0;
    assert!(px[..3].iter().all(|&c| c < 90), "traced tyre is {px:?}");
    let top = viewport_pixel(&img, 4, 4);
    assert!(top[2] > top[0], "the traced sky is blue: {top:?}");
}

#[test]
fn aov_views_show_the_chosen_aov() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-aov");
    let (x, y) = front_wheel_pixel(&demo());
    let shots = ["id", "normal", "beauty"].map(|a| dir.join(format!("{a}.png")));
    let mut script = vec![serde_json::json!({"step": "wait_frames", "frames": 2})];
    for (aov, shot) in ["id", "normal", "beauty"].iter().zip(&shots) {
        script.extend([
            serde_json::json!({"step": "render_settings", "aov": aov}),
            serde_json::json!({"step": "wait_frames", "frames": 3}),
            serde_json::json!({"step": "screenshot", "path": shot}),
            serde_json::json!({"step": "wait_frames", "frames": 1}),
        ]);
    }
    check(&view(&bin, &dir, &serde_json::Value::Array(script)));
    let [id, normal, beauty] = shots.map(|p| image::open(&p).expect("screenshot").to_rgba8());
    // Misses are black in the id view; the wheel has its id's false colour.
    assert_eq!(viewport_pixel(&id, 4, 4), [0, 0, 0, 255]);
    let scene = demo();
    let wheel = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("WheelFront".into()))
        .expect("WheelFront");
    let own = scene.registry().render_nodes_for_node(wheel);
    let colours: Vec<[u8; 4]> = own
        .map(|rn| lucent_render::output::id_colour(rn as u32))
        .collect();
    let px = id.get_pixel(x as u32, y as u32).0;
    assert!(
        colours.contains(&px),
        "wheel pixel {px:?} is none of {colours:?}"
    );
    // Normals: misses (zero) map to mid grey.
    assert_eq!(viewport_pixel(&normal, 4, 4)[..3], [128, 128, 128]);
    // Back to beauty: the background is the sky again.
    let top = viewport_pixel(&beauty, 4, 4);
    assert!(top[2] > top[0], "beauty shows the sky: {top:?}");
}

#[test]
fn a_benchmark_run_times_frames_and_the_status_bar_reports_fps() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-bench");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(&bin)
        .args([
            "view",
            "--validate",
            "--size",
            "640x360",
            "--bench-frames",
            "4",
        ])
        .output()
        .expect("xvfb-run runs");
    check(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("bench: 4 frames"))
        .unwrap_or_else(|| panic!("no bench line in {stdout:?}"));
    let fps: f64 = line
        .rsplit(", ")
        .next()
        .and_then(|f| f.strip_suffix(" fps"))
        .and_then(|f| f.parse().ok())
        .unwrap_or_else(|| panic!("no frame rate in {line:?}"));
    assert!(fps > 0.0, "{line}");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 200},
        {"step": "assert_fps_reported"}
    ]);
    check(&view(&bin, &dir, &script));
}

#[test]
fn dragging_the_gizmos_x_handle_moves_the_node_along_x_in_one_undo_step() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-gizmo");
    let scene = demo();
    let node = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("WheelFront".into()))
        .expect("WheelFront");
    let origin = Vec3::from(scene.node_world(node).expect("world").translation);
    let (lo, hi) = scene.world_bounds().expect("bounds");
    let eye = OrbitCamera::framing(lo, hi).eye();
    // Grab the X handle between its dead zone and its tip, and drag until the grabbed point
    // would lie 0.5 further along world X.
    let length = lucent_view::GIZMO_SIZE * (eye - origin).length();
    let grab = length * (lucent_view::GIZMO_DEAD + 1.0) * 0.5;
    let from = project(&scene, origin + Vec3::X * grab);
    let mid = project(&scene, origin + Vec3::X * (grab + 0.25));
    let to = project(&scene, origin + Vec3::X * (grab + 0.5));
    let parent = scene.node_parent(node).and_then(|p| scene.node_world(p));
    let local = parent.map_or(Vec3::X * 0.5, |p| {
        p.inverse().transform_vector3(Vec3::X * 0.5)
    });
    let t0 = scene.model().doc.nodes[node]
        .translation
        .map_or([0.0; 3], |t| t.map(|v| v as f32));
    let moved = (Vec3::from(t0) + local).to_array();
    let own = scene.registry().render_nodes_for_node(node).len();
    let (wx, wy) = front_wheel_pixel(&scene);
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click", "x": wx, "y": wy},
        {"step": "wait_until_selected", "node": "WheelFront", "max_frames": 20},
        {"step": "mouse_move", "x": from.0, "y": from.1},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_press"},
        {"step": "mouse_move", "x": mid.0, "y": mid.1},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_move", "x": to.0, "y": to.1},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_release"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_trs", "node": "WheelFront", "translation": moved, "tolerance": 1e-3},
        {"step": "assert_selection", "node": "WheelFront"},
        // Every frame of the drag was an edit; the drag is one undo step.
        {"step": "assert_history", "len": 1},
        {"step": "assert_last_sync", "render_node_entries": own},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_trs", "node": "WheelFront", "translation": t0, "tolerance": 0.0},
        {"step": "assert_history", "len": 0}
    ]);
    check(&view(&bin, &dir, &script));
}

#[test]
fn the_tree_reparents_by_drag_and_deletes_from_its_menu_and_undo_restores_both() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-tree");
    let scene = demo();
    let nodes = scene.model().doc.nodes.len();
    let world = |name: &str| {
        let n = scene
            .resolve_node(&lucent_scene::editor::NodeRef::Name(name.into()))
            .expect("node");
        Vec3::from(scene.node_world(n).expect("world").translation)
    };
    // Under Body the wheel keeps its place in the world.
    let local = (world("WheelFront") - world("Body")).to_array();
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "move_to_widget", "widget": "tree/WheelFront"},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_press"},
        {"step": "move_to_widget", "widget": "tree/WheelFront", "dy": 8},
        {"step": "wait_frames", "frames": 1},
        {"step": "move_to_widget", "widget": "tree/Body"},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_release"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_parent", "node": "WheelFront", "parent": "Body"},
        {"step": "assert_trs", "node": "WheelFront", "translation": local, "tolerance": 1e-5},
        {"step": "assert_history", "len": 1},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_parent", "node": "WheelFront", "parent": "Car"},
        {"step": "click_widget", "widget": "tree/WheelRear", "button": "right"},
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "menu/Delete"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_node_count", "count": nodes - 1},
        {"step": "assert_history", "len": 1},
        {"step": "assert_dirty", "dirty": true},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_node_count", "count": nodes},
        {"step": "assert_parent", "node": "WheelRear", "parent": "Car"},
        {"step": "assert_dirty", "dirty": false}
    ]);
    check(&view(&bin, &dir, &script));
}

#[test]
fn dragging_an_inspector_field_edits_live_in_one_undo_step() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-inspector");
    let scene = demo();
    let node = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("Engine".into()))
        .expect("Engine");
    let t0 = scene.model().doc.nodes[node]
        .translation
        .map_or([0.0; 3], |t| t.map(|v| v as f32));
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "tree/Engine"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "Engine"},
        {"step": "test_drag", "widget": "inspector/translation/y", "dx": [20, 30]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        {"step": "assert_trs", "node": "Engine", "translation": [t0[0], t0[1] + 0.3, t0[2]], "tolerance": 0.02},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_trs", "node": "Engine", "translation": t0, "tolerance": 0.0}
    ]);
    check(&view(&bin, &dir, &script));
}

/// A drag inside the base-colour picker is one undo step (egui reports a change on every frame
/// of it), a second visit to the picker is a second one, and undoing both restores the
/// authored colour.
#[test]
fn a_colour_picker_visit_is_one_undo_step() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-colour");
    let scene = demo();
    let materials = &scene.model().doc.materials;
    let block = materials
        .iter()
        .position(|m| m.name.as_deref() == Some("EngineBlock"))
        .expect("the engine's material");
    let authored = serde_json::json!(materials[block].pbr().base_color_factor());
    let button = format!("inspector/material/{block}/baseColorFactor");
    let picker = format!("{button}/picker");
    let (picked, undone) = (dir.join("picked.gltf"), dir.join("undone.gltf"));
    let pick = |dx: [i32; 2]| {
        serde_json::json!([
            {"step": "click_widget", "widget": button},
            {"step": "wait_frames", "frames": 2},
            {"step": "test_drag", "widget": picker, "dx": dx},
            {"step": "wait_frames", "frames": 2},
            // A click on the tree closes the picker.
            {"step": "click_widget", "widget": "tree/Engine"},
            {"step": "wait_frames", "frames": 2},
        ])
    };
    let mut steps = vec![
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "click_widget", "widget": "tree/Engine"}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
    ];
    steps.extend(pick([20, 40]).as_array().cloned().unwrap_or_default());
    steps.push(serde_json::json!({"step": "assert_history", "len": 1}));
    steps.push(serde_json::json!({"step": "save_as", "path": picked}));
    steps.extend(pick([-30, -50]).as_array().cloned().unwrap_or_default());
    steps.extend([
        serde_json::json!({"step": "assert_history", "len": 2}),
        serde_json::json!({"step": "key", "key": "Z", "ctrl": true}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "key", "key": "Z", "ctrl": true}),
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "assert_history", "len": 0}),
        serde_json::json!({"step": "save_as", "path": undone}),
    ]);
    check(&view(&bin, &dir, &serde_json::Value::Array(steps)));
    let base = |path: &Path| {
        let doc = saved(path).0;
        doc["materials"][block]["pbrMetallicRoughness"]["baseColorFactor"].clone()
    };
    assert_ne!(base(&picked), authored, "the pick changed the colour");
    assert_eq!(
        base(&undone),
        authored,
        "two undos restore the authored colour"
    );
}

/// The inspector shows the material extensions' factors: dragging ClearCoatTest's clearcoat
/// roughness is one undo step that the saved file shows under
/// `extensions.KHR_materials_clearcoat`, and undo restores the authored value.
#[test]
fn dragging_a_material_extension_factor_edits_it_in_one_undo_step() {
    if !have("xvfb-run") {
        return;
    }
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let model = corpus.file("ClearCoatTest/glTF-Binary/ClearCoatTest.glb");
    let bin = lucent_bin();
    let dir = scratch("view-material-extension");
    let (edited, undone) = (dir.join("edited.gltf"), dir.join("undone.gltf"));
    let field = "inspector/material/1/KHR_materials_clearcoat/clearcoatRoughnessFactor";
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "tree/ClearCoatSample"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "ClearCoatSample"},
        // The material's extension groups lie below the fold: scroll the inspector down.
        {"step": "move_to_widget", "widget": "inspector/translation/x"},
        {"step": "scroll", "delta": -10},
        {"step": "wait_frames", "frames": 2},
        {"step": "test_drag", "widget": field, "dx": [20, 40]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        {"step": "save_as", "path": edited},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 0},
        {"step": "save_as", "path": undone},
    ]);
    check(&view_file(&bin, &dir, Some(&model), &script));
    let roughness = |path: &Path| {
        saved(path).0["materials"][1]["extensions"]["KHR_materials_clearcoat"]
            ["clearcoatRoughnessFactor"]
            .as_f64()
            .expect("a clearcoat roughness")
    };
    let after = roughness(&edited);
    assert!(
        after > 0.2,
        "the drag raised the clearcoat roughness from 0.03 to {after}"
    );
    assert_eq!(roughness(&undone), 0.03, "undo restores the authored value");
}

/// Without ray tracing (`--no-ray-tracing`, as on a device that has none) the window runs in
/// raster, path tracing is greyed out: clicking it changes nothing, and edits still sync.
#[test]
fn without_ray_tracing_path_tracing_is_greyed_out_and_raster_still_edits() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-no-rt");
    let path = dir.join("steps.json");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "render/path_tracing"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_render_mode", "mode": "raster"},
        {"step": "click_widget", "widget": "tree/WheelFront"},
        {"step": "wait_frames", "frames": 2},
        {"step": "test_drag", "widget": "inspector/translation/x", "dx": [20, 40]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        // Only the wheel's render node is written.
        {"step": "assert_last_sync", "render_node_entries": 1},
    ]);
    std::fs::write(&path, expand_test_drags(&script).to_string()).expect("write script");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(&bin)
        .args([
            "view",
            "--validate",
            "--no-ray-tracing",
            "--size",
            &format!("{W}x{H}"),
        ])
        .arg("--script")
        .arg(&path)
        .output()
        .expect("xvfb-run runs");
    check(&out);
}

/// The inspector edits the selected node's light and camera: dragging the sun's intensity is
/// one live edit (one undo step) that the saved file shows, Ctrl+Z restores the authored
/// value, and dragging the camera's field of view widens it.
#[test]
fn dragging_the_light_and_camera_fields_edits_them_in_one_undo_step() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-light");
    let (edited, undone) = (dir.join("edited.gltf"), dir.join("undone.gltf"));
    let camera = dir.join("camera.gltf");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "tree/Sun"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "Sun"},
        {"step": "test_drag", "widget": "inspector/light/intensity", "dx": [20, 40]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        {"step": "save_as", "path": edited},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 0},
        {"step": "save_as", "path": undone},
        {"step": "click_widget", "widget": "tree/Camera"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_selection", "node": "Camera"},
        {"step": "test_drag", "widget": "inspector/camera/yfov", "dx": [30, 60]},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 1},
        {"step": "save_as", "path": camera},
    ]);
    check(&view(&bin, &dir, &script));
    let intensity = |path: &Path| {
        saved(path).0["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"]
            .as_f64()
            .expect("an intensity")
    };
    let after = intensity(&edited);
    assert!(
        after > 3.5,
        "the drag raised the intensity from 3 to {after}"
    );
    assert_eq!(intensity(&undone), 3.0, "undo restores the authored value");
    let yfov = saved(&camera).0["cameras"][0]["perspective"]["yfov"]
        .as_f64()
        .expect("a yfov");
    assert!(
        yfov > 0.75 + 0.02,
        "the drag widened the field of view from 0.75 to {yfov}"
    );
}

/// Fly mode: with the right button held in the viewport, W flies forward and D right; a
/// right-drag turns the view about the eye, which stays put; the keys do nothing to the
/// camera once the button is up.
#[test]
fn holding_the_right_button_flies_the_camera_with_the_keys_and_looks_around() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-fly");
    let (x, y) = front_wheel_pixel(&demo());
    let fly = |key: &str| {
        serde_json::json!([
            {"step": "mark_camera"},
            {"step": "mouse_press", "button": "right"},
            {"step": "wait_frames", "frames": 1},
            {"step": "key_down", "key": key},
            {"step": "wait_frames", "frames": 4},
            {"step": "key_up", "key": key},
            {"step": "mouse_release", "button": "right"},
            {"step": "wait_frames", "frames": 1},
        ])
    };
    let mut steps = vec![
        serde_json::json!({"step": "wait_frames", "frames": 2}),
        serde_json::json!({"step": "mouse_move", "x": x, "y": y}),
    ];
    for (key, along) in [("W", "forward"), ("D", "right"), ("Q", "down")] {
        steps.extend(fly(key).as_array().unwrap().iter().cloned());
        steps.push(serde_json::json!({"step": "assert_camera_moved", "along": along}));
    }
    steps.extend(
        serde_json::json!([
            {"step": "mark_camera"},
            {"step": "mouse_press", "button": "right"},
            {"step": "wait_frames", "frames": 1},
            {"step": "mouse_move", "x": x + 60.0, "y": y},
            {"step": "wait_frames", "frames": 1},
            {"step": "mouse_move", "x": x + 120.0, "y": y + 20.0},
            {"step": "wait_frames", "frames": 1},
            {"step": "mouse_release", "button": "right"},
            {"step": "wait_frames", "frames": 1},
            {"step": "assert_camera_moved", "along": "none"},
            {"step": "mark_camera"},
            {"step": "key", "key": "W"},
            {"step": "wait_frames", "frames": 2},
            {"step": "assert_camera_moved", "along": "none"},
        ])
        .as_array()
        .unwrap()
        .iter()
        .cloned(),
    );
    check(&view(&bin, &dir, &serde_json::Value::Array(steps)));
}

#[test]
fn a_resized_window_renders_and_picks_at_its_new_size() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-resize");
    let scene = demo();
    let small = (820, 520);
    let (x, y) = front_wheel_pixel_in(&scene, small);
    let shot = dir.join("resized.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        // Waits (in frames) until the window has the new size and the viewport was
        // rendered at it.
        {"step": "resize", "width": small.0, "height": small.1},
        {"step": "click", "x": x, "y": y},
        {"step": "wait_until_selected", "node": "WheelFront", "max_frames": 20},
        {"step": "screenshot", "path": shot},
        {"step": "wait_frames", "frames": 1}
    ]);
    check(&view(&bin, &dir, &script));
    let img = image::open(&shot).expect("screenshot").to_rgba8();
    assert_eq!((img.width(), img.height()), small);
    let px = img.get_pixel(x as u32, y as u32).0;
    assert!(
        px[..3].iter().all(|&c| c < 60),
        "the tyre is dark, got {px:?}"
    );
    let top = viewport_pixel(&img, 4, 4);
    assert!(
        top[2] > top[0],
        "the sky fills the resized viewport: {top:?}"
    );
}

/// The saved glTF's JSON and its binary buffer.
fn saved(path: &Path) -> (serde_json::Value, Vec<u8>) {
    let text = std::fs::read_to_string(path).expect("saved .gltf");
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let bin = json["buffers"][0]["uri"]
        .as_str()
        .map(|uri| std::fs::read(path.with_file_name(uri)).expect("saved .bin"))
        .unwrap_or_default();
    (json, bin)
}

#[test]
fn the_recorded_edits_replayed_by_lucent_edit_give_the_same_file() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-record");
    let scene = demo();
    let node = scene
        .resolve_node(&lucent_scene::editor::NodeRef::Name("WheelFront".into()))
        .expect("WheelFront");
    let origin = Vec3::from(scene.node_world(node).expect("world").translation);
    let (lo, hi) = scene.world_bounds().expect("bounds");
    let eye = OrbitCamera::framing(lo, hi).eye();
    let length = lucent_view::GIZMO_SIZE * (eye - origin).length();
    let grab = length * (lucent_view::GIZMO_DEAD + 1.0) * 0.5;
    let from = project(&scene, origin + Vec3::X * grab);
    let to = project(&scene, origin + Vec3::X * (grab + 0.37));
    let (wx, wy) = front_wheel_pixel(&scene);
    std::fs::create_dir_all(dir.join("view")).expect("dir");
    std::fs::create_dir_all(dir.join("edit")).expect("dir");
    let from_view = dir.join("view").join("scene.gltf");
    let from_edit = dir.join("edit").join("scene.gltf");
    let record = dir.join("recorded.json");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "click", "x": wx, "y": wy},
        {"step": "wait_until_selected", "node": "WheelFront", "max_frames": 20},
        {"step": "mouse_move", "x": from.0, "y": from.1},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_press"},
        {"step": "mouse_move", "x": to.0, "y": to.1},
        {"step": "wait_frames", "frames": 1},
        {"step": "mouse_release"},
        {"step": "wait_frames", "frames": 1},
        {"step": "edit", "edit": {"op": "set_visible", "node": "Engine", "visible": false}},
        {"step": "wait_frames", "frames": 1},
        // Deleted and undone: not part of the recording.
        {"step": "click_widget", "widget": "tree/WheelRear", "button": "right"},
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "menu/Delete"},
        {"step": "wait_frames", "frames": 2},
        {"step": "key", "key": "Z", "ctrl": true},
        {"step": "wait_frames", "frames": 1},
        {"step": "click_widget", "widget": "tree/Body", "button": "right"},
        {"step": "wait_frames", "frames": 2},
        {"step": "click_widget", "widget": "menu/Duplicate"},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_history", "len": 3},
        {"step": "save_as", "path": from_view},
        {"step": "assert_dirty", "dirty": false}
    ]);
    let path = dir.join("steps.json");
    std::fs::write(&path, script.to_string()).expect("write script");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(&bin)
        .args([
            "view",
            "--validate",
            "--size",
            &format!("{W}x{H}"),
            "--script",
        ])
        .arg(&path)
        .arg("--record")
        .arg(&record)
        .output()
        .expect("xvfb-run runs");
    check(&out);

    let recorded: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&record).expect("record written"))
            .expect("a JSON array");
    let ops: Vec<&str> = recorded.iter().filter_map(|e| e["op"].as_str()).collect();
    assert_eq!(ops, ["set_trs", "set_visible", "duplicate"], "{recorded:?}");

    let replay = Command::new(&bin)
        .args(["edit", "--demo", "--script"])
        .arg(&record)
        .arg("-o")
        .arg(&from_edit)
        .output()
        .expect("lucent edit runs");
    assert!(
        replay.status.success(),
        "lucent edit failed: {}",
        String::from_utf8_lossy(&replay.stderr)
    );
    let (view_json, view_bin) = saved(&from_view);
    let (edit_json, edit_bin) = saved(&from_edit);
    assert_eq!(view_json, edit_json, "the saved documents differ");
    assert_eq!(view_bin, edit_bin, "the saved buffers differ");
    // The edits are in the file: the gizmo moved the wheel, the engine is hidden, Body has
    // a copy.
    let nodes = view_json["nodes"].as_array().expect("nodes");
    assert_eq!(
        nodes.len(),
        scene.model().doc.nodes.len() + {
            let body = scene
                .resolve_node(&lucent_scene::editor::NodeRef::Name("Body".into()))
                .expect("Body");
            1 + count_below(&scene, body)
        }
    );
    let t0 = scene.model().doc.nodes[node]
        .translation
        .unwrap_or([0.0; 3]);
    let t1: [f64; 3] = serde_json::from_value(nodes[node]["translation"].clone()).expect("TRS");
    assert_ne!(t1, t0, "the wheel did not move");
    assert_eq!(nodes[node]["name"], "WheelFront");
}

/// The number of nodes below `node`.
fn count_below(scene: &Scene, node: usize) -> usize {
    let doc = &scene.model().doc;
    let mut stack = vec![node];
    let mut n = 0;
    while let Some(i) = stack.pop() {
        for c in &doc.nodes[i].children {
            n += 1;
            stack.push(c.value());
        }
    }
    n
}

#[test]
fn an_edit_is_on_screen_in_the_frame_that_applies_it() {
    if !have("xvfb-run") {
        return;
    }
    let bin = lucent_bin();
    let dir = scratch("view-latency");
    let (x, y) = front_wheel_pixel(&demo());
    let before = dir.join("before.png");
    let after = dir.join("after.png");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "screenshot", "path": before},
        {"step": "wait_frames", "frames": 1},
        // The edit is queued and the screenshot taken in the same frame: the frame that
        // applies the edit is the one captured.
        {"step": "edit", "edit": {"op": "set_visible", "node": "WheelFront", "visible": false}},
        {"step": "screenshot", "path": after},
        {"step": "wait_frames", "frames": 1}
    ]);
    check(&view(&bin, &dir, &script));
    let before = image::open(&before).expect("screenshot").to_rgba8();
    let after = image::open(&after).expect("screenshot").to_rgba8();
    let (b, a) = (
        before.get_pixel(x as u32, y as u32).0,
        after.get_pixel(x as u32, y as u32).0,
    );
    assert!(
        b[..3].iter().all(|&c| c < 60),
        "the tyre is dark before: {b:?}"
    );
    let lum = |p: [u8; 4]| p[..3].iter().map(|&c| u32::from(c)).sum::<u32>();
    assert!(
        lum(a) > lum(b) + 60,
        "the hidden wheel still shows in the frame that hid it: {b:?} -> {a:?}"
    );
}

/// Choosing a `KHR_materials_variants` variant re-materials exactly the render nodes whose
/// material the variant changes (counted here from two flattenings), and is a view, not an
/// edit: no history, the document stays unmodified.
#[test]
fn a_variant_changes_the_materials_it_maps_and_is_not_an_edit() {
    if !have("xvfb-run") {
        return;
    }
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let file = corpus.file("MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf");
    let materials = |variant: Option<usize>| -> Vec<u32> {
        let mut scene = Scene::load(&file, &Default::default()).expect("the shoe loads");
        scene
            .set_options(lucent_scene::FlattenOptions {
                active_variant: variant,
                ..scene.options()
            })
            .expect("flattens");
        scene.render_nodes().iter().map(|r| r.material).collect()
    };
    let (authored, second) = (materials(None), materials(Some(1)));
    let changed = authored.iter().zip(&second).filter(|(a, b)| a != b).count();
    assert!(changed > 0, "variant 1 changes no material");
    let bin = lucent_bin();
    let dir = scratch("view-variant");
    let script = serde_json::json!([
        {"step": "wait_frames", "frames": 2},
        {"step": "set_variant", "variant": 1},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_last_sync", "render_node_entries": changed},
        {"step": "assert_history", "len": 0},
        {"step": "assert_dirty", "dirty": false},
        {"step": "set_variant", "variant": null},
        {"step": "wait_frames", "frames": 2},
        {"step": "assert_last_sync", "render_node_entries": changed},
        {"step": "quit"}
    ]);
    check(&view_file(&bin, &dir, Some(&file), &script));
}
