//! Strict arguments and one clear line on failure: each test here holds a defect a new user
//! met (issue 13) to its fix, on the built-in demo or corpus files.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{lucent, lucent_with};

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit code 1 and exactly one `lucent: error:` line containing `needle`.
fn fails_with(out: &Output, needle: &str) -> String {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("lucent: error: "), "{err}");
    assert!(err.contains(needle), "expected {needle:?} in: {err}");
    err
}

fn succeeds(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

/// `rel` in the shared corpus (see `lucent_testdata` for when a missing corpus skips).
fn corpus(rel: &str) -> Option<String> {
    lucent_testdata::corpus().map(|c| c.file(rel).to_str().unwrap().to_owned())
}

/// A fresh temporary folder for one test.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lucent-strict-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `lucent edit --demo -o OUT --op ...` for each op.
fn edit_demo(out: &Path, ops: &[&str]) -> Output {
    let mut args = vec!["edit", "--demo", "-o", s(out)];
    for op in ops {
        args.extend(["--op", op]);
    }
    lucent(&args)
}

fn saved_nodes(path: &Path) -> Vec<serde_json::Value> {
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["nodes"].as_array().unwrap().clone()
}

fn node_named<'a>(nodes: &'a [serde_json::Value], name: &str) -> &'a serde_json::Value {
    nodes
        .iter()
        .find(|n| n["name"] == name)
        .unwrap_or_else(|| panic!("no node {name}"))
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).unwrap_or_else(|e| panic!("{v}: {e}"))
}

const OP_NAMES: [&str; 16] = [
    "translate",
    "set_trs",
    "set_matrix",
    "set_visible",
    "rename",
    "duplicate",
    "delete",
    "add_node",
    "reparent",
    "set_material",
    "set_light",
    "set_camera",
    "assign_material",
    "merge_mesh",
    "merge_scene",
    "compact",
];

#[test]
fn help_ops_is_reachable_and_lists_every_operation() {
    let out = lucent(&["edit", "--help-ops"]);
    succeeds(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    for name in OP_NAMES {
        assert!(text.contains(&format!("  {name} ")), "{name}: {text}");
    }
    assert!(text.contains("one at a time"), "{text}");
    // With the other arguments of an edit too: the help wins, nothing is written.
    let out = lucent(&["edit", "in.glb", "-o", "never-written.glb", "--help-ops"]);
    succeeds(&out);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), text);
    assert!(!Path::new("never-written.glb").exists());
}

#[test]
fn extra_words_and_unknown_operations_are_refused() {
    let dir = temp("words");
    let out_path = dir.join("x.glb");
    let err = fails_with(
        &edit_demo(&out_path, &["delete 4 3"]),
        "takes no more words",
    );
    assert!(err.contains("\"3\""), "{err}");
    let err = fails_with(&edit_demo(&out_path, &["explode 3"]), "explode");
    for name in OP_NAMES {
        assert!(err.contains(name), "{name}: {err}");
    }
    assert!(!out_path.exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Edits run one at a time: a number that a delete before it renumbered is refused (it
/// would name another node), names keep working across deletes.
#[test]
fn node_numbers_renumbered_by_an_earlier_delete_are_refused() {
    let dir = temp("renumber");
    let out_path = dir.join("x.gltf");
    let err = fails_with(
        &edit_demo(&out_path, &["delete 1", "delete 2"]),
        "renumbered",
    );
    assert!(err.contains("--op \"delete 2\""), "{err}");
    assert!(!out_path.exists());
    let err = fails_with(
        &edit_demo(
            &out_path,
            &["compact", r#"set_material 0 {"doubleSided": true}"#],
        ),
        "put compact last",
    );
    assert!(err.contains("--op \"compact\""), "{err}");
    assert!(!out_path.exists());
    succeeds(&edit_demo(
        &out_path,
        &["delete WheelFront", "translate Engine 0 1 0"],
    ));
    let nodes = saved_nodes(&out_path);
    assert!(nodes.iter().all(|n| n["name"] != "WheelFront"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `translate` adds, `set_trs` sets, the JSON form has the same names, and the old `rotate`
/// (which set while `translate` added) points to `set_trs`.
#[test]
fn verbs_add_or_set_as_their_names_say() {
    let dir = temp("verbs");
    let out_path = dir.join("x.gltf");
    fails_with(
        &edit_demo(&out_path, &["rotate Engine 0 0 0 1"]),
        "set_trs NODE rotation",
    );
    succeeds(&edit_demo(&out_path, &["set_trs Engine translation 1 2 3"]));
    assert_eq!(
        floats(&node_named(&saved_nodes(&out_path), "Engine")["translation"]),
        [1.0, 2.0, 3.0]
    );
    succeeds(&edit_demo(
        &out_path,
        &[
            "set_trs Engine translation 1 2 3 rotation 0 0.6 0 0.8",
            "translate Engine 1 0 0",
            r#"{"op": "translate", "node": "Engine", "offset": [1, 0, 0]}"#,
        ],
    ));
    let engine = node_named(&saved_nodes(&out_path), "Engine").clone();
    assert_eq!(floats(&engine["translation"]), [3.0, 2.0, 3.0]);
    let r = floats(&engine["rotation"]);
    assert!(
        (r[1] - 0.6).abs() < 1e-6 && (r[3] - 0.8).abs() < 1e-6,
        "{r:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn edit_output_and_input_are_checked_first() {
    let dir = temp("edit-io");
    fails_with(
        &lucent(&["edit", "-o", s(&dir.join("x.glb")), "--op", "compact"]),
        "no input file",
    );
    let missing = dir.join("missing");
    fails_with(
        &edit_demo(&missing.join("x.glb"), &["compact"]),
        "does not exist",
    );
    assert!(!missing.exists(), "no folder is created");
    let obj = dir.join("x.obj");
    let err = fails_with(&edit_demo(&obj, &["compact"]), ".gltf or .glb");
    assert_eq!(err.matches("x.obj").count(), 1, "the path once: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--variant` takes an index or a name and refuses what the file does not have.
#[test]
fn variants_by_index_or_name_and_nothing_else() {
    let Some(shoe) = corpus("MaterialsVariantsShoe/glTF/MaterialsVariantsShoe.gltf") else {
        return;
    };
    let material = |variant: &str| {
        let out = lucent(&["info", "--json", &shoe, "--variant", variant]);
        succeeds(&out);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["render_nodes"][0]["material"].clone()
    };
    assert_eq!(material("beach"), material("1"));
    assert_eq!(material("street"), serde_json::json!(2));
    fails_with(&lucent(&["info", &shoe, "--variant", "9"]), "3 variant(s)");
    let err = fails_with(&lucent(&["info", &shoe, "--variant", "nope"]), "nope");
    assert!(err.contains("midnight") && err.contains("street"), "{err}");
    let Some(bx) = corpus("Box/glTF/Box.gltf") else {
        return;
    };
    fails_with(
        &lucent(&["info", &bx, "--variant", "0"]),
        "no KHR_materials_variants",
    );
}

#[test]
fn bench_scene_runs_on_small_scenes() {
    for n in ["1", "2", "10", "500", "1012"] {
        let out = lucent(&[
            "bench",
            "scene",
            "--nodes",
            n,
            "--iterations",
            "1",
            "--json",
        ]);
        succeeds(&out);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["nodes"].to_string(), n);
    }
}

/// Values that used to render something else with exit code 0 are usage errors.
#[test]
fn render_refuses_values_it_cannot_honour() {
    for (args, needle) in [
        (vec!["--spp", "0"], "--spp"),
        (vec!["--exposure", "nan"], "finite"),
        (vec!["--exposure", "inf"], "finite"),
        (vec!["--exposure", "-inf"], "finite"),
        (vec!["--look-at", "1,2,3,1,2,3"], "same point"),
        (vec!["--msaa", "2"], "1 (off) or 4"),
    ] {
        let mut all = vec!["render", "-o", "never-written.png"];
        all.extend(&args);
        let out = lucent(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = stderr(&out);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!Path::new("never-written.png").exists());
    }
}

/// The output is checked before the input is even read.
#[test]
fn render_output_is_checked_before_anything_else() {
    let dir = temp("render-out");
    fails_with(
        &lucent(&["render", "/nonexistent.glb", "-o", s(&dir)]),
        "is a folder",
    );
    fails_with(
        &lucent(&[
            "render",
            "/nonexistent.glb",
            "-o",
            s(&dir.join("missing/x.png")),
        ]),
        "does not exist",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_json_syntax_error_is_said_once() {
    let dir = temp("json");
    let bad = dir.join("bad.gltf");
    std::fs::write(
        &bad,
        "{\"asset\": {\"version\": \"2.0\"},\n \"nodes\": [,]}",
    )
    .unwrap();
    let err = fails_with(&lucent(&["info", s(&bad)]), "bad.gltf");
    assert_eq!(err.matches("line 2 column").count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn log_lines_have_no_colour_codes_when_redirected() {
    let dir = temp("log");
    let png = dir.join("x.png");
    // Creating the Vulkan context logs an INFO line.
    let out = lucent_with(
        &["render", "--size", "8x8", "-o", s(&png)],
        &[("LUCENT_LOG", "info")],
    );
    succeeds(&out);
    std::fs::remove_dir_all(&dir).unwrap();
    let err = stderr(&out);
    assert!(err.contains("INFO"), "a log line: {err}");
    assert!(!err.contains('\u{1b}'), "no escape codes: {err:?}");
}

#[test]
fn renders_that_show_nothing_are_warned_about() {
    let dir = temp("dark");
    let png = dir.join("x.png");
    let empty = dir.join("empty.gltf");
    std::fs::write(&empty, r#"{"asset": {"version": "2.0"}}"#).unwrap();
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "--validate", "--size", "32x20", "-o", s(&png)];
        args.extend(extra);
        let out = lucent(&args);
        succeeds(&out);
        stderr(&out)
    };
    let err = render(&[s(&empty)]);
    assert!(
        err.contains("warning") && err.contains("no scenes"),
        "{err}"
    );
    let err = render(&["--env", "black"]);
    assert!(!err.contains("warning"), "the demo has a sun: {err}");
    assert!(
        err.contains("ms per frame") && !err.contains("Msamples"),
        "{err}"
    );
    let Some(bx) = corpus("Box/glTF/Box.gltf") else {
        return;
    };
    let err = render(&[&bx, "--env", "black"]);
    assert!(
        err.contains("warning") && err.contains("no lights"),
        "{err}"
    );
    let err = render(&[&bx]);
    assert!(!err.contains("warning"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `set_light` and `set_camera` from the command line: the saved file carries the patched
/// values, and a patch that leaves a camera unusable fails naming it, writing nothing.
#[test]
fn light_and_camera_edits_from_the_command_line() {
    let dir = temp("light-camera");
    let out_path = dir.join("lit.gltf");
    succeeds(&edit_demo(
        &out_path,
        &[
            r#"set_light 0 {"intensity": 6, "color": [1, 0, 0]}"#,
            r#"set_camera 0 {"perspective": {"yfov": 0.5}}"#,
        ],
    ));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    let light = &doc["extensions"]["KHR_lights_punctual"]["lights"][0];
    assert_eq!(light["intensity"], 6.0);
    assert_eq!(floats(&light["color"]), vec![1.0, 0.0, 0.0]);
    assert_eq!(doc["cameras"][0]["perspective"]["yfov"], 0.5);
    let refused = dir.join("refused.gltf");
    fails_with(
        &edit_demo(&refused, &[r#"set_camera 0 {"perspective": {"znear": 0}}"#]),
        "camera 0",
    );
    assert!(!refused.exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).unwrap();
}
