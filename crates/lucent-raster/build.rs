//! Compiles the rasterizer's GLSL shaders (`shaders/*.vert`, `shaders/*.frag`) to SPIR-V in
//! `OUT_DIR` with `glslc` (`name.ext.spv`, embedded by `src/shaders.rs`). The include path has
//! this crate's `shaders/` and lucent-render's `shaders/` (scene_types.glsl, sky.glsl), so the
//! rasterizer reads the scene with the same declarations and shows the same sky as the path
//! tracer.

use std::path::{Path, PathBuf};
use std::process::Command;

const STAGES: &[&str] = &["vert", "frag", "comp"];

fn list(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let own = root.join("shaders");
    let render = root.join("..").join("lucent-render").join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-env-changed=GLSLC");
    for d in [&own, &render] {
        println!("cargo:rerun-if-changed={}", d.display());
        for p in list(d) {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    let glslc = std::env::var("GLSLC").unwrap_or_else(|_| "glslc".to_owned());
    for src in list(&own) {
        let is_stage = src
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| STAGES.contains(&e));
        if is_stage {
            compile(&glslc, &src, &[&own, &render], &out);
        }
    }
}

fn compile(glslc: &str, src: &Path, includes: &[&Path], out: &Path) {
    let name = src.file_name().expect("file name").to_string_lossy();
    let dst = out.join(format!("{name}.spv"));
    let mut cmd = Command::new(glslc);
    cmd.arg("--target-env=vulkan1.3").arg("-O");
    for i in includes {
        cmd.arg("-I").arg(i);
    }
    let result = cmd.arg(src).arg("-o").arg(&dst).output();
    match result {
        Err(e) => panic!(
            "\n\nlucent-raster: could not run `{glslc}` ({e}).\n\
             The rasterizer's shaders need glslc (Debian/Ubuntu: `apt-get install glslc`, or the \
             Vulkan SDK). Set GLSLC=/path/to/glslc to use another binary.\n\n"
        ),
        Ok(o) if !o.status.success() => panic!(
            "\n\nlucent-raster: glslc failed on {}:\n{}{}\n",
            src.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => {}
    }
}
