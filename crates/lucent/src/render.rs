//! `lucent render [FILE] -o out.png`: headless rendering with the rasterizer or the path
//! tracer, to PNG (tone-mapped) or EXR (linear), beauty or an AOV.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _, Result};
use glam::Vec3;
use lucent_render::output::{self, Aov, ToneMapper};
use lucent_render::view::{Camera, Environment, Frame, Projection};
use lucent_render::GpuScene;
use lucent_scene::editor::ScriptEdit;
use lucent_scene::Scene;

use crate::gpu::{check_validation, GpuArgs};
use crate::source::SceneArgs;

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Renderer {
    Raster,
    Pathtrace,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output image: .png (tone-mapped sRGB) or .exr (linear float).
    #[arg(short, long, default_value = "out.png")]
    pub output: PathBuf,
    #[arg(long, value_enum, default_value_t = Renderer::Raster)]
    pub renderer: Renderer,
    /// Path-tracing samples per pixel.
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x400", value_parser = parse_size_arg)]
    pub size: (u32, u32),
    /// Use the file's camera number N (in node order); default: the first, else framing.
    #[arg(long)]
    pub camera: Option<usize>,
    /// Place the camera: "EYE_X,EYE_Y,EYE_Z,TARGET_X,TARGET_Y,TARGET_Z".
    #[arg(long, value_parser = parse_look_at)]
    pub look_at: Option<(Vec3, Vec3)>,
    /// Vertical field of view in degrees (perspective cameras).
    #[arg(long)]
    pub fov: Option<f32>,
    /// Environment: `sky`, `black`, `white`, or an equirectangular .hdr/.exr file.
    #[arg(long, default_value = "sky")]
    pub env: String,
    /// Write an AOV instead of the beauty image: id, material, primitive, normal, albedo, depth.
    #[arg(long)]
    pub aov: Option<Aov>,
    /// Apply an edit script (JSON array of edits, as for `lucent edit --script`) first.
    #[arg(long)]
    pub edits: Option<PathBuf>,
    /// Tone mapper for PNG output: neutral (Khronos PBR Neutral), agx, aces.
    #[arg(long, default_value = "neutral")]
    pub tonemap: ToneMapper,
    /// Exposure in stops (EV).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
    /// Path-tracing bounces.
    #[arg(long, default_value_t = 8)]
    pub bounces: u32,
    /// Clamp path samples brighter than this luminance (fireflies).
    #[arg(long)]
    pub clamp: Option<f32>,
    /// Random seed of the path tracer (same inputs and seed give the same image).
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Rasterizer anti-aliasing samples (1 or 4).
    #[arg(long, default_value_t = 4)]
    pub msaa: u32,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

pub fn parse_size_arg(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WIDTHxHEIGHT, e.g. 640x400")?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width {w:?}"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height {h:?}"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err("width and height must be 1..=16384".into());
    }
    Ok((w, h))
}

fn parse_look_at(s: &str) -> Result<(Vec3, Vec3), String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .map_err(|_| format!("bad number {p:?}"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 6 {
        return Err("expected six numbers: eye x,y,z then target x,y,z".into());
    }
    Ok((Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])))
}

/// The camera the options ask for.
pub fn choose_camera(
    scene: &Scene,
    index: Option<usize>,
    look_at: Option<(Vec3, Vec3)>,
    fov: Option<f32>,
    aspect: f32,
) -> Result<Camera> {
    let mut camera = match index {
        Some(i) => Camera::from_scene(scene, i).with_context(|| {
            format!(
                "the scene has no camera {i} (it has {})",
                scene.cameras().len()
            )
        })?,
        None => Camera::from_scene(scene, 0).unwrap_or_else(|| Camera::framing(scene, aspect)),
    };
    if let Some((eye, target)) = look_at {
        let framed = Camera::framing(scene, aspect);
        let (znear, zfar) = match framed.projection {
            Projection::Perspective { znear, zfar, .. } => (znear, zfar),
            Projection::Orthographic { znear, zfar, .. } => (znear, Some(zfar)),
        };
        let distance = (target - eye).length().max(1e-3);
        camera = Camera::look_at(
            eye,
            target,
            45f32.to_radians(),
            (distance * 1e-3).min(znear),
            zfar.map(|f| f.max(distance * 4.0)),
        );
    }
    if let (Some(deg), Projection::Perspective { znear, zfar, .. }) = (fov, camera.projection) {
        if !(1.0..179.0).contains(&deg) {
            bail!("--fov must be between 1 and 179 degrees");
        }
        camera.projection = Projection::Perspective {
            yfov: deg.to_radians(),
            znear,
            zfar,
        };
    }
    Ok(camera)
}

/// Loads `--env`.
pub fn environment(spec: &str) -> Result<Environment> {
    match spec {
        "sky" => Ok(Environment::Sky),
        "black" => Ok(Environment::Uniform([0.0; 3])),
        "white" => Ok(Environment::Uniform([1.0; 3])),
        path => load_equirect(Path::new(path)).with_context(|| format!("environment {path}")),
    }
}

fn load_equirect(path: &Path) -> Result<Environment> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let (width, height, texels) = match ext.as_str() {
        "hdr" => {
            let img = image::open(path)
                .context("cannot read the .hdr image")?
                .to_rgba32f();
            (
                img.width(),
                img.height(),
                img.pixels().map(|p| p.0).collect(),
            )
        }
        "exr" => {
            let img = exr::prelude::read_first_rgba_layer_from_file(
                path,
                |size, _| (size.width(), vec![[0f32; 4]; size.width() * size.height()]),
                |(w, px): &mut (usize, Vec<[f32; 4]>), pos, (r, g, b, a): (f32, f32, f32, f32)| {
                    px[pos.y() * *w + pos.x()] = [r, g, b, a]
                },
            )
            .context("cannot read the .exr image")?;
            let size = img.layer_data.size;
            (
                size.width() as u32,
                size.height() as u32,
                img.layer_data.channel_data.pixels.1,
            )
        }
        _ => bail!("not an environment: use sky, black, white, or an .hdr/.exr file"),
    };
    Ok(Environment::Equirect {
        width,
        height,
        texels,
    })
}

fn apply_edits(scene: &mut Scene, path: &Path) -> Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let edits: Vec<ScriptEdit> = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a valid edit script", path.display()))?;
    for (i, e) in edits.iter().enumerate() {
        scene
            .apply_script(e)
            .with_context(|| format!("{} edit {}", path.display(), i + 1))?;
    }
    Ok(())
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let output_ext = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(output_ext.as_deref(), Some("png" | "exr")) {
        bail!(
            "{}: the output must end in .png or .exr",
            args.output.display()
        );
    }
    let mut scene = args.scene.load()?;
    if let Some(edits) = &args.edits {
        apply_edits(&mut scene, edits)?;
    }
    let (width, height) = args.size;
    let camera = choose_camera(
        &scene,
        args.camera,
        args.look_at,
        args.fov,
        width as f32 / height as f32,
    )?;
    let environment = environment(&args.env)?;
    let ctx = args.gpu.context()?;
    if args.renderer == Renderer::Pathtrace && !ctx.ray_tracing() {
        bail!(
            "{} has no ray tracing ({}); use --renderer raster or choose another --device",
            ctx.info().name,
            ctx.ray_tracing_unavailable_reason()
                .unwrap_or("unsupported")
        );
    }
    let started = Instant::now();
    let mut gpu = GpuScene::new(&ctx, &mut scene).context("cannot build the GPU scene")?;
    let result = render_frame(&ctx, &mut gpu, &mut scene, args, camera, environment);
    gpu.destroy(&ctx);
    let (frame, samples) = result?;
    let elapsed = started.elapsed().as_secs_f64();
    match args.aov {
        Some(aov) => output::write_aov(&frame, aov, &args.output)?,
        None => output::write_color(&frame, &args.output, args.tonemap, args.exposure)?,
    }
    if args.gpu.validate {
        check_validation(&ctx)?;
    }
    let rate = samples as f64 * width as f64 * height as f64 / elapsed.max(1e-9);
    eprintln!(
        "lucent: {} {}x{} {} in {:.2} s ({:.2} Msamples/s) on {} → {}",
        args.scene.label(),
        width,
        height,
        match args.renderer {
            Renderer::Raster => "raster".to_owned(),
            Renderer::Pathtrace => format!("path-traced, {samples} spp"),
        },
        elapsed,
        rate / 1e6,
        ctx.info().name,
        args.output.display()
    );
    Ok(())
}

/// Renders one frame; returns it and the samples per pixel it took.
fn render_frame(
    ctx: &lucent_vk::Context,
    gpu: &mut GpuScene,
    scene: &mut Scene,
    args: &RenderArgs,
    camera: Camera,
    environment: Environment,
) -> Result<(Frame, u32)> {
    let (width, height) = args.size;
    match args.renderer {
        Renderer::Raster => {
            let mut raster =
                lucent_raster::RasterRenderer::new(ctx).context("cannot create the rasterizer")?;
            let settings = lucent_raster::RasterSettings {
                width,
                height,
                camera,
                environment,
                msaa_samples: args.msaa,
            };
            let frame = raster.render(ctx, gpu, scene, &settings);
            raster.destroy(ctx);
            Ok((frame?, 1))
        }
        Renderer::Pathtrace => {
            let mut pt = lucent_pathtrace::PathTracer::new(ctx, gpu)
                .context("cannot create the path tracer")?;
            let settings = lucent_pathtrace::PathTraceSettings {
                width,
                height,
                camera,
                environment,
                spp: args.spp.max(1),
                max_bounces: args.bounces,
                firefly_clamp: args.clamp,
                seed: args.seed,
                ..Default::default()
            };
            let bar = indicatif::ProgressBar::new(settings.spp as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} path tracing [{bar:32}] {pos}/{len} spp, {eta} left",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            let frame = pt.render(ctx, gpu, scene, &settings, &mut |done, _| {
                bar.set_position(done as u64)
            });
            bar.finish_and_clear();
            pt.destroy(ctx);
            Ok((frame?, settings.spp))
        }
    }
}
