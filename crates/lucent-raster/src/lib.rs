//! Lucent's rasterizer: renders a [`lucent_render::GpuScene`] with Vulkan dynamic rendering
//! into offscreen targets and reads back a [`lucent_render::view::Frame`] (linear radiance and
//! AOVs), matching the path tracer's conventions.
//!
//! - One draw per visible render node: render node `i` is drawn with `firstInstance = i`, so
//!   `gl_InstanceIndex` is its index in `renderNodes[]` (as TLAS instance `i`). Vertices are
//!   pulled through the device addresses of the render-primitive table; the index buffer is the
//!   primitive's index stream in its geometry chunk.
//! - The glTF material model shared with the path tracer (lucent-render's GLSL library),
//!   punctual lights with shadow maps (cascades for directional lights, a cone for spots, cube
//!   faces for points; 3x3 filtered comparisons), environment light from CPU pre-filtering
//!   (SH9 irradiance, GGX mip chain, split-sum LUT).
//! - Colour pass with optional 4× MSAA (resolved), then a non-multisampled AOV pass over the
//!   same draws (id, material, primitive, normal, albedo, view depth).

#![warn(missing_docs)]

mod aov;
mod draw;
mod environment;
pub mod error;
mod pipeline;
pub mod prefilter;
mod render;
mod samplers;
mod shaders;
mod shadow;
mod targets;
mod uniforms;

pub use error::{RasterError, Result};

pub use pipeline::MAX_TEXTURES;
pub use prefilter::{equirect_dir, equirect_uv, sky_radiance};
pub use render::{RasterRenderer, RasterSettings, DEFAULT_SHADOW_MAP_SIZE};
