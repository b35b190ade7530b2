//! Compiles the GLSL shaders under `tests/shaders/` to SPIR-V in `OUT_DIR` with `glslc`
//! (`name.ext.spv`), with `shaders/` (the crate's `scene_types.glsl`) on the include path.
//! Ray-tracing stages need SPIR-V 1.4, hence `--target-env=vulkan1.2`. No `-O`: the optimizer
//! strips the debug names the layout test reflects on.

use std::path::{Path, PathBuf};
use std::process::Command;

const STAGES: &[&str] = &["vert", "frag", "comp", "rgen", "rmiss", "rchit", "rahit"];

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
    let include = root.join("shaders");
    let tests = root.join("tests").join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-env-changed=GLSLC");
    for d in [&include, &tests] {
        println!("cargo:rerun-if-changed={}", d.display());
        for p in list(d) {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    let glslc = std::env::var("GLSLC").unwrap_or_else(|_| "glslc".to_owned());
    for src in list(&tests) {
        let is_stage = src
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| STAGES.contains(&e));
        if is_stage {
            compile(&glslc, &src, &include, &out);
        }
    }
}

fn compile(glslc: &str, src: &Path, include: &Path, out: &Path) {
    let name = src.file_name().expect("file name").to_string_lossy();
    let dst = out.join(format!("{name}.spv"));
    let result = Command::new(glslc)
        .arg("--target-env=vulkan1.2")
        .arg("-I")
        .arg(include)
        .arg(src)
        .arg("-o")
        .arg(&dst)
        .output();
    match result {
        Err(e) => panic!(
            "\n\nlucent-render: could not run `{glslc}` ({e}).\n\
             The test shaders need glslc (Debian/Ubuntu: `apt-get install glslc`, or the Vulkan \
             SDK). Set GLSLC=/path/to/glslc to use another binary.\n\n"
        ),
        Ok(o) if !o.status.success() => panic!(
            "\n\nlucent-render: glslc failed on {}:\n{}{}\n",
            src.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => {}
    }
}
