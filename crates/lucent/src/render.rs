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
    pub animation: AnimationArgs,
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
    let sequence = match args.animation.frames {
        Some(_) => Some(SequenceOutput::for_path(&args.output)?),
        None => None,
    };
    check_output(&args.output, sequence.as_ref())?;
    let mut scene = args.scene.load()?;
    if let Some(edits) = &args.edits {
        apply_edits(&mut scene, edits)?;
    }
    let selection = args.animation.selection(&scene)?;
    let times = match (&args.animation.frames, &selection) {
        (Some(range), _) => range.times(),
        (None, Some(_)) => vec![args.animation.time.unwrap_or(0.0)],
        (None, None) => Vec::new(),
    };
    if let (Some(sel), Some(&t)) = (&selection, times.first()) {
        scene.set_pose(sel, t).context("cannot pose the scene")?;
    }
    let (width, height) = args.size;
    let aspect = width as f32 / height as f32;
    // A framing camera is chosen once (at the first pose), so a sequence does not jitter.
    let framing = choose_camera(&scene, args.camera, args.look_at, args.fov, aspect)?;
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
    let result = FrameRenderer::new(&ctx, &gpu, args.renderer).and_then(|mut renderer| {
        let job = Job {
            args,
            framing,
            environment,
        };
        let r = match (&sequence, &selection) {
            (Some(out), Some(sel)) => render_sequence(
                &ctx,
                &mut gpu,
                &mut scene,
                &mut renderer,
                &job,
                sel,
                &times,
                out,
            ),
            _ => renderer
                .render(&ctx, &gpu, &scene, &job, true)
                .and_then(|(frame, spp)| write_frame(&frame, args, &args.output).map(|_| spp)),
        };
        renderer.destroy(&ctx);
        r
    });
    gpu.destroy(&ctx);
    let samples = result?;
    let elapsed = started.elapsed().as_secs_f64();
    if args.gpu.validate {
        check_validation(&ctx)?;
    }
    let frames = times.len().max(1);
    let rate = (samples as f64 * frames as f64) * width as f64 * height as f64 / elapsed.max(1e-9);
    eprintln!(
        "lucent: {} {}x{} {}{} in {:.2} s ({:.2} Msamples/s) on {} → {}",
        args.scene.label(),
        width,
        height,
        match args.renderer {
            Renderer::Raster => "raster".to_owned(),
            Renderer::Pathtrace => format!("path-traced, {samples} spp"),
        },
        if sequence.is_some() {
            format!(", {frames} frames")
        } else {
            String::new()
        },
        elapsed,
        rate / 1e6,
        ctx.info().name,
        args.output.display()
    );
    Ok(())
}

/// Refuses an output the render could not write, before any work is done.
fn check_output(path: &Path, sequence: Option<&SequenceOutput>) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let allowed = match sequence {
        Some(SequenceOutput::Gif(_)) => true,
        _ => matches!(ext.as_deref(), Some("png" | "exr")),
    };
    if !allowed {
        bail!(
            "{}: the output must end in .png or .exr{}",
            path.display(),
            if sequence.is_some() { " (or .gif)" } else { "" }
        );
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!(
                "{}: the folder {} does not exist",
                path.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

fn write_frame(frame: &Frame, args: &RenderArgs, path: &Path) -> Result<()> {
    match args.aov {
        Some(aov) => output::write_aov(frame, aov, path)?,
        None => output::write_color(frame, path, args.tonemap, args.exposure)?,
    }
    Ok(())
}

/// What every frame of a render shares.
struct Job<'a> {
    args: &'a RenderArgs,
    framing: Camera,
    environment: Environment,
}

impl Job<'_> {
    /// The camera of the current pose: a scene camera follows its (animated) node.
    fn camera(&self, scene: &Scene) -> Camera {
        match self.args.camera {
            Some(i) if self.args.look_at.is_none() => {
                let (w, h) = self.args.size;
                choose_camera(scene, Some(i), None, self.args.fov, w as f32 / h as f32)
                    .unwrap_or(self.framing)
            }
            _ => self.framing,
        }
    }
}

/// Poses, syncs, renders and writes every frame of a sequence; returns the spp per frame.
#[allow(clippy::too_many_arguments)]
fn render_sequence(
    ctx: &lucent_vk::Context,
    gpu: &mut GpuScene,
    scene: &mut Scene,
    renderer: &mut FrameRenderer,
    job: &Job<'_>,
    selection: &lucent_scene::anim::AnimationSelection,
    times: &[f32],
    out: &SequenceOutput,
) -> Result<u32> {
    let bar = indicatif::ProgressBar::new(times.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} rendering [{bar:32}] frame {pos}/{len}, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut gif = match out {
        SequenceOutput::Gif(path) => Some(GifWriter::create(path, job.args)?),
        SequenceOutput::Numbered(_) => None,
    };
    let mut spp = 1;
    for (k, &t) in times.iter().enumerate() {
        scene
            .set_pose(selection, t)
            .with_context(|| format!("cannot pose the scene at {t} s"))?;
        gpu.update_scene_changes(ctx, scene)
            .with_context(|| format!("frame {k}: GPU sync"))?;
        let (frame, s) = renderer.render(ctx, gpu, scene, job, false)?;
        spp = s;
        match (out, &mut gif) {
            (SequenceOutput::Numbered(pattern), _) => {
                let path = SequenceOutput::frame_path(pattern, k);
                write_frame(&frame, job.args, &path)
                    .with_context(|| format!("frame {k}: {}", path.display()))?;
            }
            (SequenceOutput::Gif(_), Some(g)) => g.push(&frame, job.args)?,
            (SequenceOutput::Gif(_), None) => unreachable!("created above"),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(g) = gif {
        g.finish()?;
    }
    Ok(spp)
}

/// An animated GIF written frame by frame (tone-mapped like PNG output), atomically.
struct GifWriter {
    encoder: image::codecs::gif::GifEncoder<std::io::BufWriter<std::fs::File>>,
    temporary: PathBuf,
    path: PathBuf,
    delay: image::Delay,
}

impl GifWriter {
    fn create(path: &Path, args: &RenderArgs) -> Result<GifWriter> {
        if args.aov.is_some() {
            bail!("a .gif holds tone-mapped colour: use numbered .png frames for an AOV");
        }
        let fps = args.animation.frames.map_or(24.0, |f| f.fps);
        let temporary = path.with_extension("gif.partial");
        let file = std::fs::File::create(&temporary)
            .with_context(|| format!("cannot create {}", temporary.display()))?;
        let mut encoder = image::codecs::gif::GifEncoder::new(std::io::BufWriter::new(file));
        encoder.set_repeat(image::codecs::gif::Repeat::Infinite)?;
        Ok(GifWriter {
            encoder,
            temporary,
            path: path.to_owned(),
            delay: image::Delay::from_numer_denom_ms(1000, (fps.round() as u32).max(1)),
        })
    }

    fn push(&mut self, frame: &Frame, args: &RenderArgs) -> Result<()> {
        let rgba = output::to_rgba8(frame, args.tonemap, args.exposure);
        let image = image::RgbaImage::from_raw(frame.width, frame.height, rgba)
            .context("frame size does not match its pixels")?;
        self.encoder
            .encode_frame(image::Frame::from_parts(image, 0, 0, self.delay))
            .context("cannot encode a GIF frame")?;
        Ok(())
    }

    fn finish(self) -> Result<()> {
        drop(self.encoder);
        std::fs::rename(&self.temporary, &self.path)
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// The renderer of a job, created once for every frame.
enum FrameRenderer {
    Raster(Box<lucent_raster::RasterRenderer>),
    Pathtrace(Box<lucent_pathtrace::PathTracer>),
}

impl FrameRenderer {
    fn new(ctx: &lucent_vk::Context, gpu: &GpuScene, kind: Renderer) -> Result<FrameRenderer> {
        Ok(match kind {
            Renderer::Raster => FrameRenderer::Raster(Box::new(
                lucent_raster::RasterRenderer::new(ctx).context("cannot create the rasterizer")?,
            )),
            Renderer::Pathtrace => FrameRenderer::Pathtrace(Box::new(
                lucent_pathtrace::PathTracer::new(ctx, gpu)
                    .context("cannot create the path tracer")?,
            )),
        })
    }

    /// Renders one frame of the current pose; returns it and its samples per pixel.
    fn render(
        &mut self,
        ctx: &lucent_vk::Context,
        gpu: &GpuScene,
        scene: &Scene,
        job: &Job<'_>,
        progress: bool,
    ) -> Result<(Frame, u32)> {
        let args = job.args;
        let (width, height) = args.size;
        let camera = job.camera(scene);
        match self {
            FrameRenderer::Raster(raster) => {
                let settings = lucent_raster::RasterSettings {
                    width,
                    height,
                    camera,
                    environment: job.environment.clone(),
                    msaa_samples: args.msaa,
                };
                Ok((raster.render(ctx, gpu, scene, &settings)?, 1))
            }
            FrameRenderer::Pathtrace(pt) => {
                let settings = lucent_pathtrace::PathTraceSettings {
                    width,
                    height,
                    camera,
                    environment: job.environment.clone(),
                    spp: args.spp.max(1),
                    max_bounces: args.bounces,
                    firefly_clamp: args.clamp,
                    // The same seed every frame: a sequence's noise does not flicker.
                    seed: args.seed,
                    ..Default::default()
                };
                let bar = if progress {
                    indicatif::ProgressBar::new(settings.spp as u64)
                } else {
                    indicatif::ProgressBar::hidden()
                };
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
                Ok((frame?, settings.spp))
            }
        }
    }

    fn destroy(self, ctx: &lucent_vk::Context) {
        match self {
            FrameRenderer::Raster(r) => (*r).destroy(ctx),
            FrameRenderer::Pathtrace(p) => (*p).destroy(ctx),
        }
    }
}
