//! Compiles the window's shaders (`shaders/*.vert`, `*.frag`: the viewport display pass) to
//! SPIR-V in `OUT_DIR`.

use lucent_glsl::Glsl;

fn main() {
    let own = Glsl::manifest_dir().join("shaders");
    Glsl::new("lucent-view").include(&own).compile_dir(&own);
}
