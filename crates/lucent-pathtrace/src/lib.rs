//! Lucent's path tracer: Vulkan hardware ray tracing over the GPU mirror of a scene
//! ([`lucent_render::GpuScene`]).
//!
//! One ray-tracing pipeline (`shaders/`): the ray generation shader runs whole paths
//! (next-event estimation to `KHR_lights_punctual` lights and to the environment, multiple
//! importance sampling with the BSDF, Russian roulette), the closest-hit shader reconstructs
//! the surface from the render primitive's vertex streams (device addresses) and the
//! material's textures, the any-hit shader applies alpha MASK / BLEND for path and shadow
//! rays alike. Samples accumulate as a running mean in an RGBA32F storage image; the primary
//! pixel-centre ray fills the AOVs of [`lucent_render::view::Frame`].
//!
//! ```no_run
//! # fn demo(ctx: &lucent_vk::Context, gpu: &lucent_render::GpuScene, scene: &lucent_scene::Scene)
//! # -> lucent_pathtrace::Result<()> {
//! use lucent_pathtrace::{PathTraceSettings, PathTracer};
//! let mut pt = PathTracer::new(ctx, gpu)?;
//! let settings = PathTraceSettings { width: 96, height: 64, spp: 4, ..Default::default() };
//! let frame = pt.render(ctx, gpu, scene, &settings, &mut |done, total| {
//!     eprintln!("{done}/{total} samples");
//! })?;
//! # let _ = frame;
//! pt.destroy(ctx);
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

pub mod environment;
pub mod error;
mod pipeline;
mod render;
pub mod settings;

pub use error::{PathTraceError, Result};
pub use render::{PathTracer, RenderStats};
pub use settings::{PathTraceSettings, AUTO_BATCH_PATHS};
