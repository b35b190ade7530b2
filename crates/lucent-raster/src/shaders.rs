//! The embedded SPIR-V of `shaders/` (compiled by build.rs).

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

pub(crate) const MESH_VERT: &[u8] = spirv!("mesh.vert");
pub(crate) const SHADE_FRAG: &[u8] = spirv!("shade.frag");
pub(crate) const AOV_FRAG: &[u8] = spirv!("aov.frag");
pub(crate) const BACKGROUND_VERT: &[u8] = spirv!("background.vert");
pub(crate) const BACKGROUND_FRAG: &[u8] = spirv!("background.frag");
pub(crate) const SHADOW_VERT: &[u8] = spirv!("shadow.vert");
pub(crate) const SHADOW_FRAG: &[u8] = spirv!("shadow.frag");
