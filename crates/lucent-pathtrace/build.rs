//! Compiles the path tracer's GLSL (`shaders/`) to SPIR-V in `OUT_DIR` with `glslc`.
//!
//! Include paths: this crate's `shaders/` and lucent-render's `shaders/` (the scene layout
//! `scene_types.glsl` and the procedural sky `sky.glsl`, shared with the rasterizer, are read
//! from there rather than copied so they cannot drift). Ray-tracing stages need SPIR-V 1.4+,
//! hence `--target-env=vulkan1.2`. The any-hit shader is compiled twice: once for primary /
//! bounce rays and once (`-DSHADOW_RAY`) for shadow rays, whose payload differs.

use std::path::{Path, PathBuf};
use std::process::Command;

/// (source, output name, extra defines)
const SHADERS: &[(&str, &str, &[&str])] = &[
    ("pathtrace.rgen", "pathtrace.rgen", &[]),
    ("closest.rchit", "closest.rchit", &[]),
    ("alpha.rahit", "alpha.rahit", &[]),
    ("alpha.rahit", "shadow.rahit", &["SHADOW_RAY"]),
    ("miss.rmiss", "miss.rmiss", &[]),
    ("shadow.rmiss", "shadow.rmiss", &[]),
];

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let own = root.join("shaders");
    let shared = root.join("../lucent-render/shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-env-changed=GLSLC");
    for dir in [&own, &shared] {
        println!("cargo:rerun-if-changed={}", dir.display());
        if let Ok(rd) = std::fs::read_dir(dir) {
            for e in rd.flatten() {
                println!("cargo:rerun-if-changed={}", e.path().display());
            }
        }
    }
    let glslc = std::env::var("GLSLC").unwrap_or_else(|_| "glslc".to_owned());
    for (src, name, defines) in SHADERS {
        compile(
            &glslc,
            &own.join(src),
            name,
            defines,
            &[&own, &shared],
            &out,
        );
    }
}

fn compile(
    glslc: &str,
    src: &Path,
    name: &str,
    defines: &[&str],
    includes: &[&PathBuf],
    out: &Path,
) {
    let dst = out.join(format!("{name}.spv"));
    let mut cmd = Command::new(glslc);
    cmd.arg("--target-env=vulkan1.2").arg("-O");
    for inc in includes {
        cmd.arg("-I").arg(inc);
    }
    for d in defines {
        cmd.arg(format!("-D{d}"));
    }
    // glslc picks the stage from the extension of the source file.
    let result = cmd.arg(src).arg("-o").arg(&dst).output();
    match result {
        Err(e) => panic!(
            "\n\nlucent-pathtrace: could not run `{glslc}` ({e}).\n\
             The path tracer's shaders need glslc (Debian/Ubuntu: `apt-get install glslc`, or \
             the Vulkan SDK). Set GLSLC=/path/to/glslc to use another binary.\n\n"
        ),
        Ok(o) if !o.status.success() => panic!(
            "\n\nlucent-pathtrace: glslc failed on {} ({name}):\n{}{}\n",
            src.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => {}
    }
}
