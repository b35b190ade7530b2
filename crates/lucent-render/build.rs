//! Compiles this crate's own compute shaders (`shaders/deform.comp`: the deformation pass;
//! `shaders/validate/`: the validator's TLAS probe)
//! and the GLSL probe shaders of its tests (`tests/shaders/`) to SPIR-V in `OUT_DIR`, with
//! `shaders/` (scene_types.glsl, sky.glsl) on the include path. The test shaders are built
//! without `-O`: the layout test reflects on names the optimizer would strip.

use lucent_glsl::Glsl;

fn main() {
    let root = Glsl::manifest_dir();
    Glsl::new("lucent-render")
        .include(root.join("shaders"))
        .compile_dir(root.join("shaders/validate"));
    Glsl::new("lucent-render")
        .include(root.join("shaders"))
        .compile(&root.join("shaders/deform.comp"), "deform.comp", &[]);
    Glsl::new("lucent-render")
        .include(root.join("shaders"))
        .optimize(false)
        .compile_dir(root.join("tests/shaders"));
}
