//! Compiles the path tracer's ray-tracing shaders to SPIR-V in `OUT_DIR`, with lucent-render's
//! `shaders/` (scene_types.glsl, sky.glsl) on the include path. The any-hit shader is compiled
//! twice: for path rays, and with `SHADOW_RAY` for shadow rays, so both see the same cut-outs.

use lucent_glsl::Glsl;

const SHADERS: &[(&str, &str, &[&str])] = &[
    ("pathtrace.rgen", "pathtrace.rgen", &[]),
    ("closest.rchit", "closest.rchit", &[]),
    ("alpha.rahit", "alpha.rahit", &[]),
    ("alpha.rahit", "shadow.rahit", &["SHADOW_RAY"]),
    ("miss.rmiss", "miss.rmiss", &[]),
    ("shadow.rmiss", "shadow.rmiss", &[]),
];

fn main() {
    let root = Glsl::manifest_dir();
    let own = root.join("shaders");
    let glsl = Glsl::new("lucent-pathtrace")
        .include(&own)
        .include(root.join("../lucent-render/shaders"));
    for (src, name, defines) in SHADERS {
        glsl.compile(&own.join(src), name, defines);
    }
}
