//! Compiles the GLSL probe shaders of this crate's tests (`tests/shaders/`) to SPIR-V in
//! `OUT_DIR`, with `shaders/` (scene_types.glsl, sky.glsl) on the include path. Without `-O`:
//! the layout test reflects on names the optimizer would strip.

use lucent_glsl::Glsl;

fn main() {
    let root = Glsl::manifest_dir();
    Glsl::new("lucent-render")
        .include(root.join("shaders"))
        .optimize(false)
        .compile_dir(root.join("tests/shaders"));
}
