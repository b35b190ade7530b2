//! Compiles the rasterizer's shaders (`shaders/*.vert`, `*.frag`) to SPIR-V in `OUT_DIR`, with
//! lucent-render's `shaders/` (scene_types.glsl, sky.glsl) on the include path, so the
//! rasterizer reads the scene with the same declarations and shows the same sky as the path
//! tracer.

use lucent_glsl::Glsl;

fn main() {
    let root = Glsl::manifest_dir();
    let own = root.join("shaders");
    Glsl::new("lucent-raster")
        .target_env("vulkan1.3")
        .include(&own)
        .include(root.join("../lucent-render/shaders"))
        .compile_dir(&own);
}
