//! Compiles the GLSL shaders under `tests/shaders/` to SPIR-V in `OUT_DIR` with `glslc`.
//!
//! The shaders are used by this crate's integration tests (`include_bytes!(concat!(env!("OUT_DIR"),
//! "/name.ext.spv"))`). Ray-tracing stages need SPIR-V 1.4, hence `--target-env=vulkan1.2`.

use std::path::{Path, PathBuf};
use std::process::Command;

const STAGES: &[&str] = &[
    "vert", "frag", "comp", "rgen", "rmiss", "rchit", "rahit", "rint", "rcall",
];

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-changed={}", dir.display());
    println!("cargo:rerun-if-env-changed=GLSLC");
    let glslc = std::env::var("GLSLC").unwrap_or_else(|_| "glslc".to_owned());

    let mut entries: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(_) => return,
    };
    entries.sort();
    // Every file (shaders and includes) triggers a rebuild when changed.
    for p in &entries {
        println!("cargo:rerun-if-changed={}", p.display());
    }
    let shaders: Vec<&PathBuf> = entries
        .iter()
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| STAGES.contains(&e))
        })
        .collect();
    if shaders.is_empty() {
        return;
    }
    for src in shaders {
        compile(&glslc, src, &out);
    }
}

fn compile(glslc: &str, src: &Path, out: &Path) {
    let name = src.file_name().expect("file name").to_string_lossy();
    let dst = out.join(format!("{name}.spv"));
    let result = Command::new(glslc)
        .arg("--target-env=vulkan1.2")
        .arg("-O")
        .arg("-I")
        .arg(src.parent().expect("parent"))
        .arg(src)
        .arg("-o")
        .arg(&dst)
        .output();
    match result {
        Err(e) => panic!(
            "\n\nlucent-vk: could not run `{glslc}` ({e}).\n\
             The GLSL shaders need glslc (Debian/Ubuntu: `apt-get install glslc`, or the Vulkan SDK).\n\
             Set GLSLC=/path/to/glslc to use another binary.\n\n"
        ),
        Ok(o) if !o.status.success() => panic!(
            "\n\nlucent-vk: glslc failed on {}:\n{}{}\n",
            src.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => {}
    }
}
