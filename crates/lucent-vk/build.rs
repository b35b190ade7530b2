//! Compiles the GLSL shaders of this crate's own tests (`tests/shaders/`) to SPIR-V in `OUT_DIR`.

use lucent_glsl::Glsl;

fn main() {
    let tests = Glsl::manifest_dir().join("tests/shaders");
    Glsl::new("lucent-vk").compile_dir(tests);
}
