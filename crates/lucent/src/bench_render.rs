//! `lucent bench render`: raster ms per frame and path-tracing samples per second.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};
use lucent_render::view::{Camera, Environment};
use lucent_render::GpuScene;
use lucent_scene::synthetic::{synthetic_scene, SyntheticParams};
use lucent_scene::Scene;
use serde_json::json;

use crate::gpu::GpuArgs;

#[derive(clap::Args, Debug)]
pub struct RenderBenchArgs {
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1920x1080", value_parser = crate::render::parse_size_arg)]
    pub size: (u32, u32),
    /// Raster frames to time (median reported).
    #[arg(long, default_value_t = 10)]
    pub frames: u32,
    /// Path-tracing samples per pixel of the timed render.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// The shared corpus folder (for DamagedHelmet, 2CylinderEngine, SimpleInstancing, ToyCar).
    #[arg(long, env = "LUCENT_CORPUS", default_value = "../shared/corpus")]
    pub corpus: PathBuf,
    /// Render nodes of the synthetic scene.
    #[arg(long, default_value_t = 100_000)]
    pub synthetic_instances: usize,
    /// Skip the path tracer (raster only).
    #[arg(long)]
    pub raster_only: bool,
    /// Record one draw call per render node instead of indirect batches (to compare).
    #[arg(long)]
    pub direct_draws: bool,
    /// Print JSON lines.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

fn scenes(args: &RenderBenchArgs) -> Vec<(String, Result<Scene>)> {
    let mut out: Vec<(String, Result<Scene>)> = vec![(
        "demo".into(),
        Scene::new(lucent_scene::demo::demo_model()).map_err(Into::into),
    )];
    for (name, rel) in [
        (
            "DamagedHelmet",
            "DamagedHelmet/glTF-Binary/DamagedHelmet.glb",
        ),
        (
            "2CylinderEngine",
            "2CylinderEngine/glTF-Binary/2CylinderEngine.glb",
        ),
        (
            "SimpleInstancing",
            "SimpleInstancing/glTF-Binary/SimpleInstancing.glb",
        ),
        ("ToyCar", "ToyCar/glTF/ToyCar.gltf"),
    ] {
        let path = args.corpus.join(rel);
        out.push((
            name.into(),
            Scene::load(&path, &Default::default()).with_context(|| path.display().to_string()),
        ));
    }
    let nodes = (args.synthetic_instances as f64 / 1.28) as usize;
    let model = synthetic_scene(&SyntheticParams::with_nodes(nodes.max(1)));
    out.push((
        format!("synthetic-{}", args.synthetic_instances),
        Scene::new(model).map_err(Into::into),
    ));
    out
}

pub fn run(args: &RenderBenchArgs) -> Result<()> {
    let ctx = args.gpu.context()?;
    let (width, height) = args.size;
    let mut raster = lucent_raster::RasterRenderer::new(&ctx)?;
    raster.set_indirect_draws(!args.direct_draws);
    for (name, scene) in scenes(args) {
        let mut scene = match scene {
            Ok(s) => s,
            Err(e) => {
                eprintln!("lucent: skipping {name}: {e:#}");
                continue;
            }
        };
        let camera = Camera::from_scene(&scene, 0)
            .unwrap_or_else(|| Camera::framing(&scene, width as f32 / height as f32));
        let gpu = GpuScene::new(&ctx, &mut scene)?;
        let settings = lucent_raster::RasterSettings {
            width,
            height,
            camera,
            environment: Environment::Sky,
            msaa_samples: 4,
            shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
        };
        let raster_ms = raster
            .render_timed(&ctx, &gpu, &scene, &settings, args.frames)
            .map(|(_, ms)| ms);
        let mut pt_rate = None;
        if !args.raster_only && ctx.ray_tracing() {
            let mut pt = lucent_pathtrace::PathTracer::new(&ctx, &gpu)?;
            let pt_settings = lucent_pathtrace::PathTraceSettings {
                width,
                height,
                camera,
                environment: Environment::Sky,
                spp: args.spp,
                max_bounces: 4,
                firefly_clamp: None,
                seed: 1,
                ..Default::default()
            };
            // One sample first so pipeline creation stays out of the timing.
            let warm = lucent_pathtrace::PathTraceSettings {
                spp: 1,
                ..pt_settings.clone()
            };
            pt.render(&ctx, &gpu, &scene, &warm, &mut |_, _| {})?;
            let t = Instant::now();
            pt.render(&ctx, &gpu, &scene, &pt_settings, &mut |_, _| {})?;
            pt_rate =
                Some(width as f64 * height as f64 * args.spp as f64 / t.elapsed().as_secs_f64());
            pt.destroy(&ctx);
        }
        let render_nodes = scene.render_nodes().len();
        gpu.destroy(&ctx);
        let raster_ms = raster_ms?;
        if args.json {
            println!(
                "{}",
                json!({"scene": name, "device": ctx.info().name, "width": width, "height": height, "render_nodes": render_nodes,
                "raster_ms_per_frame": raster_ms, "pathtrace_samples_per_s": pt_rate, "pathtrace_spp": args.spp, "max_bounces": 4})
            );
        } else {
            let pt =
                pt_rate.map_or_else(|| "—".to_owned(), |r| format!("{:.2} Msamples/s", r / 1e6));
            println!("{name:<20} {render_nodes:>8} render nodes   raster {raster_ms:>9.2} ms/frame   path tracing {pt}");
        }
    }
    raster.destroy(&ctx);
    Ok(())
}
