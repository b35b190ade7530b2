//! Frame timings of the demo scene (which has a sun) without validation, with and without
//! shadow maps: `cargo run -p lucent-raster --example raster_bench [frames]`.

use lucent_raster::{RasterRenderer, RasterSettings};
use lucent_render::view::Camera;
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{Context, ContextConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let frames: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let ctx = Context::new(&ContextConfig::default())?;
    println!("device: {}", ctx.info().name);
    let mut scene = Scene::new(lucent_scene::demo::demo_model())?;
    let gpu = GpuScene::new(&ctx, &mut scene)?;
    let mut raster = RasterRenderer::new(&ctx)?;
    let camera = Camera::from_scene(&scene, 0).ok_or("demo camera")?;
    for (w, h) in [(96, 64), (256, 256), (1280, 720)] {
        for samples in [1, 4] {
            for shadows in [0, 1024, 2048] {
                let settings = RasterSettings {
                    msaa_samples: samples,
                    shadow_map_size: shadows,
                    ..RasterSettings::new(w, h, camera)
                };
                let (_, ms) = raster.render_timed(&ctx, &gpu, &scene, &settings, frames)?;
                println!(
                    "demo {w}x{h} msaa {samples} shadow maps {shadows}: {ms:.2} ms/frame \
                     (median of {frames})"
                );
            }
        }
    }
    raster.destroy(&ctx);
    gpu.destroy(&ctx);
    Ok(())
}
