//! `compact` is a real prune (issue 13): after deleting meshes from 2CylinderEngine, whose
//! accessors all share two buffer views, only the bytes the kept accessors read remain, the
//! scene renders the same, and the Khronos glTF-Validator finds the file valid.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod common;
use common::lucent;

fn succeeds(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lucent-compact-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The JSON chunk and the length of the binary chunk of a GLB, read by hand.
fn glb_parts(path: &Path) -> (Value, usize) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin_len = if bin_at < bytes.len() {
        word(bin_at)
    } else {
        0
    };
    (json, bin_len)
}

/// Bytes an accessor's elements occupy (tightly packed, as in this file), by the glTF
/// specification's component sizes and element counts.
fn accessor_bytes(a: &Value) -> u64 {
    let component = match a["componentType"].as_u64().unwrap() {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        other => panic!("componentType {other}"),
    };
    let components = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        other => panic!("type {other}"),
    };
    a["count"].as_u64().unwrap() * component * components
}

/// The Khronos glTF-Validator's error count and codes for `path` (tools/validator, installed
/// by scripts/setup.sh). `None` when it cannot run, which fails where data is required
/// (`CI=true`, `LUCENT_REQUIRE_DATA=1`) or `LUCENT_REQUIRE_VALIDATOR=1`.
fn khronos_validator(path: &Path) -> Option<Value> {
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/validator");
    let required = lucent_testdata::data_required()
        || std::env::var("LUCENT_REQUIRE_VALIDATOR").is_ok_and(|v| v == "1");
    let installed = tool
        .join("node_modules/gltf-validator/package.json")
        .exists();
    let out = installed
        .then(|| {
            Command::new("node")
                .arg(tool.join("validate.mjs"))
                .arg(path)
                .output()
                .ok()
        })
        .flatten();
    match out {
        Some(out) if !out.stdout.is_empty() => {
            Some(serde_json::from_slice(&out.stdout).expect("validate.mjs prints one JSON line"))
        }
        _ if required => panic!("the glTF-Validator must run here but cannot (scripts/setup.sh)"),
        _ => {
            eprintln!("skipped: the glTF-Validator is not installed (run scripts/setup.sh)");
            None
        }
    }
}

#[test]
fn compact_prunes_bytes_inside_shared_buffer_views() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let engine = corpus.file("2CylinderEngine/glTF-Binary/2CylinderEngine.glb");
    let engine = s(&engine);
    let (original, _) = glb_parts(Path::new(engine));
    assert_eq!(
        original["bufferViews"].as_array().unwrap().len(),
        2,
        "every accessor shares one of two views"
    );
    let dir = temp("engine");
    let (deleted, compacted) = (dir.join("deleted.glb"), dir.join("compacted.glb"));
    // Node 13 holds the crankshaft and pistons: a subtree with meshes of its own.
    succeeds(&lucent(&[
        "edit",
        engine,
        "-o",
        s(&deleted),
        "--op",
        "delete 13",
    ]));
    let err = succeeds(&lucent(&[
        "edit",
        s(&deleted),
        "-o",
        s(&compacted),
        "--op",
        "compact",
    ]));
    let (before, before_bin) = glb_parts(&deleted);
    let (after, after_bin) = glb_parts(&compacted);
    assert!(
        after["meshes"].as_array().unwrap().len() < before["meshes"].as_array().unwrap().len(),
        "meshes only the deleted nodes used are gone"
    );

    // Only referenced bytes remain: the buffer holds the kept accessors' elements and the
    // alignment padding between them (at most 3 bytes per accessor, 15 per view), no more.
    let accessors = after["accessors"].as_array().unwrap();
    let views = after["bufferViews"].as_array().unwrap().len() as u64;
    let needed: u64 = accessors.iter().map(accessor_bytes).sum();
    let length = after["buffers"][0]["byteLength"].as_u64().unwrap();
    assert!(
        length >= needed && length <= needed + 3 * accessors.len() as u64 + 15 * views,
        "buffer of {length} bytes for {needed} bytes of kept accessors"
    );
    let removed = before_bin - after_bin;
    assert!(
        removed as u64 * 4 > before["buffers"][0]["byteLength"].as_u64().unwrap(),
        "a quarter of the bytes went: {removed} of {before_bin}"
    );
    assert!(
        err.contains(&format!(
            "{} buffer bytes",
            before["buffers"][0]["byteLength"].as_u64().unwrap() - length
        )),
        "the note gives the bytes removed: {err}"
    );

    // The kept geometry is intact: the same image as before compacting.
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    for (file, png) in [(&deleted, &a), (&compacted, &b)] {
        succeeds(&lucent(&[
            "render",
            "--validate",
            s(file),
            "--size",
            "96x64",
            "-o",
            s(png),
        ]));
    }
    let (a, b) = (image::open(&a).unwrap(), image::open(&b).unwrap());
    assert_eq!(a.to_rgba8(), b.to_rgba8());

    if let Some(report) = khronos_validator(&compacted) {
        assert_eq!(report["errors"], 0, "{report}");
        assert!(report["fatal"].is_null(), "{report}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
