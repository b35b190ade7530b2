//! `lucent render [FILE] -o out.png`: headless rendering with the rasterizer or the path
//! tracer, to PNG (tone-mapped) or EXR (linear), beauty or an AOV.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};
use glam::Vec3;
use lucent_render::output::{Aov, ToneMapper};
use lucent_render::view::{Camera, Environment, Projection};
use lucent_render::GpuScene;
use lucent_scene::{extensions, Scene};

use crate::gpu::{check_validation, GpuArgs};
use crate::image_out::Format;
use crate::progress::ProgressMode;
pub use crate::render_args::parse_size_arg;
use crate::render_args::{
    parse_duration, parse_finite, parse_fov, parse_look_at, parse_msaa, parse_positive,
    parse_shadow_map_size,
};
use crate::render_frames::{self as frames, FrameRenderer, Job, Sequence};
use crate::sequence::{AnimationArgs, SequenceOutput};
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
    /// Output image: .png or .jpg (tone-mapped sRGB) or .exr (linear float).
    #[arg(short, long, default_value = "out.png")]
    pub output: PathBuf,
    #[arg(long, value_enum, default_value_t = Renderer::Raster)]
    pub renderer: Renderer,
    /// Path-tracing samples per pixel (at least 1).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: u32,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x400", value_parser = parse_size_arg)]
    pub size: (u32, u32),
    /// Use the file's camera number N (in node order); default: the first, else framing.
    #[arg(long)]
    pub camera: Option<usize>,
    /// Frame the scene's bounds even when the file has cameras.
    #[arg(long, conflicts_with_all = ["camera", "look_at"])]
    pub auto_frame: bool,
    /// Place the camera: "EYE_X,EYE_Y,EYE_Z,TARGET_X,TARGET_Y,TARGET_Z".
    #[arg(long, value_parser = parse_look_at)]
    pub look_at: Option<(Vec3, Vec3)>,
    /// Vertical field of view in degrees (perspective cameras), 1 to 179.
    #[arg(long, value_parser = parse_fov)]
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
    /// Exposure in stops (EV), a finite number.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = parse_finite)]
    pub exposure: f32,
    /// Path-tracing bounces.
    #[arg(long, default_value_t = 8)]
    pub bounces: u32,
    /// Clamp path samples brighter than this luminance (fireflies), a positive number.
    #[arg(long, value_parser = parse_positive)]
    pub clamp: Option<f32>,
    /// Random seed of the path tracer (same inputs and seed give the same image).
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Rasterizer anti-aliasing samples: 1 (off) or 4.
    #[arg(long, default_value_t = 4, value_parser = parse_msaa)]
    pub msaa: u32,
    /// Rasterizer shadow maps: texels a side of each light's map (cascade, cone or cube
    /// face); 0 turns shadows off.
    #[arg(long, default_value_t = lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
          value_parser = parse_shadow_map_size)]
    pub shadow_map_size: u32,
    /// How a long render shows progress: auto (a bar on a terminal, else a line every
    /// 10 s), lines (a line at every tenth), none.
    #[arg(long, value_enum, default_value_t = ProgressMode::Auto)]
    pub progress: ProgressMode,
    /// Make the background transparent: PNG alpha is the coverage of the scene (pixels at
    /// the edges keep the background's colour blended in, as the renderers resolve them).
    #[arg(long)]
    pub transparent: bool,
    /// Path tracing: stop accumulating after this long (10s, 500ms, 2m) and write what was
    /// reached, at most --spp samples. In a sequence, each frame gets this long.
    #[arg(long, value_parser = parse_duration)]
    pub time_limit: Option<Duration>,
    /// Render N frames turning the camera once around the vertical axis through the centre
    /// of the scene's bounds, to `-o name_####.png` or `-o name.gif` (at --time, if given).
    #[arg(long, value_name = "N", conflicts_with = "frames",
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub turntable: Option<u32>,
    #[command(flatten)]
    pub animation: AnimationArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

/// The camera the options ask for.
pub fn choose_camera(
    scene: &Scene,
    index: Option<usize>,
    look_at: Option<(Vec3, Vec3)>,
    fov: Option<f32>,
    aspect: f32,
    auto_frame: bool,
) -> Result<Camera> {
    let mut camera = match index {
        _ if auto_frame => Camera::framing(scene, aspect),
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

pub(crate) fn load_equirect(path: &Path) -> Result<Environment> {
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

/// Says so when the image will show nothing of the scene: a user would otherwise get an
/// empty or black picture and exit code 0 without a word.
fn warn_if_empty(scene: &Scene, args: &RenderArgs) {
    let label = args.scene.label();
    let doc = &scene.model().doc;
    if doc.scenes.is_empty() {
        eprintln!("lucent: warning: {label}: the file has no scenes: the image shows only the environment");
    } else if scene.render_nodes().is_empty() {
        eprintln!("lucent: warning: {label}: the scene has no meshes: the image shows only the environment");
    }
    let black = args.env == "black";
    let glows = doc.materials.iter().any(|m| {
        m.emissive_factor().iter().any(|&c| c > 0.0)
            || lucent_scene::doc::extension(&m.extensions, extensions::KHR_MATERIALS_UNLIT)
                .is_some()
    });
    if black && scene.lights().is_empty() && !glows && !scene.render_nodes().is_empty() {
        eprintln!(
            "lucent: warning: {label}: the scene has no lights and no emissive or unlit \
             materials, and --env black gives no light: the image will be black"
        );
    }
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let sequence = match (args.animation.frames, args.turntable) {
        (None, None) => None,
        _ => Some(SequenceOutput::for_path(&args.output)?),
    };
    check_output(args, sequence.as_ref())?;
    if args.time_limit.is_some() && args.renderer == Renderer::Raster {
        bail!("--time-limit is for --renderer pathtrace: the rasterizer draws one frame");
    }
    let mut scene = args.scene.load()?;
    if let Some(path) = &args.edits {
        crate::edits::apply_all(&mut scene, &crate::edits::read_script(path)?)?;
    }
    warn_if_empty(&scene, args);
    let selection = args.animation.selection(&scene)?;
    let times = match (&args.animation.frames, &selection) {
        (Some(range), _) => range.times(),
        (None, Some(_)) => vec![args.animation.time.unwrap_or(0.0)],
        (None, None) => Vec::new(),
    };
    if let (Some(sel), Some(&t)) = (&selection, times.first()) {
        scene.set_pose(sel, t).context("cannot pose the scene")?;
    }
    let shots = frames::shots(args, &times);
    let (width, height) = args.size;
    let aspect = width as f32 / height as f32;
    // A framing camera is chosen once (at the first pose), so a sequence does not jitter.
    let framing = if args.auto_frame {
        choose_camera(&scene, None, None, args.fov, aspect, true)?
    } else {
        choose_camera(&scene, args.camera, args.look_at, args.fov, aspect, false)?
    };
    let job = Job {
        args,
        framing,
        environment: environment(&args.env)?,
        centre: scene
            .world_bounds()
            .map_or(Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5),
    };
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
    let result = FrameRenderer::new(&ctx, &gpu, args.renderer).and_then(|mut renderer| {
        // The speed is that of the frames, without the scene's upload and pipeline set-up.
        let frames_started = Instant::now();
        let r = match &sequence {
            Some(out) => {
                let seq = Sequence {
                    out,
                    selection: selection.as_ref(),
                    shots: &shots,
                };
                frames::render_sequence(&ctx, &mut gpu, &mut scene, &mut renderer, &job, &seq)
            }
            None => {
                let shot = frames::Shot {
                    time: times.first().copied(),
                    turn: 0.0,
                };
                renderer
                    .render(&ctx, &gpu, &scene, &job, shot, true)
                    .and_then(|(frame, spp)| {
                        frames::write_frame(&frame, args, &args.output).map(|_| spp as u64)
                    })
            }
        };
        let frame_seconds = frames_started.elapsed().as_secs_f64();
        renderer.destroy(&ctx);
        r.map(|spp| (spp, frame_seconds))
    });
    gpu.destroy(&ctx);
    let (samples, frame_seconds) = result?;
    let elapsed = started.elapsed().as_secs_f64();
    if args.gpu.validate {
        check_validation(&ctx)?;
    }
    let frames = shots.len().max(1);
    eprintln!(
        "lucent: {} {}x{} {}{} in {:.2} s ({}) on {} → {}",
        args.scene.label(),
        width,
        height,
        match args.renderer {
            Renderer::Raster => "raster".to_owned(),
            Renderer::Pathtrace if frames > 1 => format!("path-traced, {samples} spp in all"),
            Renderer::Pathtrace => format!("path-traced, {samples} spp"),
        },
        if sequence.is_some() {
            format!(", {frames} frames")
        } else {
            String::new()
        },
        elapsed,
        speed(args, samples, frames, frame_seconds),
        ctx.info().name,
        args.output.display()
    );
    Ok(())
}

/// The speed of a render as its renderer is measured: the rasterizer draws frames (one
/// sample per pixel says nothing of it), the path tracer accumulates samples.
fn speed(args: &RenderArgs, samples: u64, frames: usize, seconds: f64) -> String {
    match args.renderer {
        Renderer::Raster => format!("{:.1} ms per frame", seconds * 1e3 / frames as f64),
        Renderer::Pathtrace => {
            let (w, h) = args.size;
            let total = samples as f64 * w as f64 * h as f64;
            format!("{:.2} Msamples/s", total / seconds.max(1e-9) / 1e6)
        }
    }
}

/// Refuses an output the render could not write, before any work is done.
fn check_output(args: &RenderArgs, sequence: Option<&SequenceOutput>) -> Result<()> {
    let path = &args.output;
    // A folder, or a file in a missing folder, whatever its extension.
    crate::source::check_output_folder(path)?;
    let format = Format::of(path);
    match (sequence, format) {
        (Some(SequenceOutput::Gif(_)), _) if args.transparent => {
            bail!(
                "{}: --transparent needs .png or .exr output",
                path.display()
            )
        }
        (Some(SequenceOutput::Gif(_)), _) => {}
        (_, None) => bail!(
            "{}: the output must end in .png, .jpg or .exr{}",
            path.display(),
            if sequence.is_some() { " (or .gif)" } else { "" }
        ),
        (_, Some(Format::Jpeg)) if args.aov.is_some() => {
            bail!("{}: AOVs are written as .png or .exr", path.display())
        }
        (_, Some(Format::Jpeg)) if args.transparent => {
            bail!(
                "{}: JPEG has no alpha; --transparent needs .png or .exr",
                path.display()
            )
        }
        _ => {}
    }
    Ok(())
}
