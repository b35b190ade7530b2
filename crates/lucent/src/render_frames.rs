//! The images of one `lucent render`: the renderer created once, each shot (a pose time and
//! a turn of the camera) rendered and written as a file, a numbered frame or a GIF frame.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use glam::{Mat4, Vec3};
use lucent_render::output;
use lucent_render::view::{Camera, Environment, Frame};
use lucent_render::GpuScene;
use lucent_scene::anim::AnimationSelection;
use lucent_scene::Scene;

use crate::image_out::{self, Format, Look};
use crate::progress::{Progress, ProgressMode};
use crate::render::{choose_camera, RenderArgs, Renderer};
use crate::sequence::SequenceOutput;

/// One image of a sequence: the pose time (when an animation plays) and the angle, in
/// radians about the vertical axis through the framed bounds, the camera is turned by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shot {
    pub time: Option<f32>,
    pub turn: f32,
}

/// The shots of a sequence: the frames of `--frames`, or `--turntable N` turns at one pose.
pub fn shots(args: &RenderArgs, times: &[f32]) -> Vec<Shot> {
    match args.turntable {
        Some(n) => (0..n)
            .map(|k| Shot {
                time: times.first().copied(),
                turn: std::f32::consts::TAU * k as f32 / n as f32,
            })
            .collect(),
        None => times
            .iter()
            .map(|&t| Shot {
                time: Some(t),
                turn: 0.0,
            })
            .collect(),
    }
}

/// What every frame of a render shares.
pub struct Job<'a> {
    pub args: &'a RenderArgs,
    pub framing: Camera,
    pub environment: Environment,
    /// The centre of the scene's bounds, which a turntable turns about.
    pub centre: Vec3,
}

impl Job<'_> {
    /// The camera of the current pose (a scene camera follows its animated node), turned.
    fn camera(&self, scene: &Scene, turn: f32) -> Camera {
        let mut camera = match self.args.camera {
            Some(i) if self.args.look_at.is_none() => {
                let (w, h) = self.args.size;
                choose_camera(
                    scene,
                    Some(i),
                    None,
                    self.args.fov,
                    w as f32 / h as f32,
                    false,
                )
                .unwrap_or(self.framing)
            }
            _ => self.framing,
        };
        if turn != 0.0 {
            let about = Mat4::from_translation(self.centre)
                * Mat4::from_rotation_y(turn)
                * Mat4::from_translation(-self.centre);
            camera.world_from_camera = about * camera.world_from_camera;
        }
        camera
    }
}

/// The renderer of a job, created once for every frame.
pub enum FrameRenderer {
    Raster(Box<lucent_raster::RasterRenderer>),
    Pathtrace(Box<lucent_pathtrace::PathTracer>),
}

impl FrameRenderer {
    pub fn new(ctx: &lucent_vk::Context, gpu: &GpuScene, kind: Renderer) -> Result<FrameRenderer> {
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

    /// Renders one frame of the current pose; returns it and the samples per pixel it holds
    /// (fewer than `--spp` when `--time-limit` stopped it).
    pub fn render(
        &mut self,
        ctx: &lucent_vk::Context,
        gpu: &GpuScene,
        scene: &Scene,
        job: &Job<'_>,
        shot: Shot,
        progress: bool,
    ) -> Result<(Frame, u32)> {
        let args = job.args;
        let (width, height) = args.size;
        let camera = job.camera(scene, shot.turn);
        match self {
            FrameRenderer::Raster(raster) => {
                let settings = lucent_raster::RasterSettings {
                    width,
                    height,
                    camera,
                    environment: job.environment.clone(),
                    msaa_samples: args.msaa,
                    shadow_map_size: args.shadow_map_size,
                };
                Ok((raster.render(ctx, gpu, scene, &settings)?, 1))
            }
            FrameRenderer::Pathtrace(pt) => {
                let mut settings = lucent_pathtrace::PathTraceSettings {
                    width,
                    height,
                    camera,
                    environment: job.environment.clone(),
                    spp: args.spp,
                    max_bounces: args.bounces,
                    firefly_clamp: args.clamp,
                    // The same seed every frame: a sequence's noise does not flicker.
                    seed: args.seed,
                    time_limit: args.time_limit,
                    ..Default::default()
                };
                if args.time_limit.is_some() {
                    // Smaller batches: the limit is checked between them.
                    settings.samples_per_batch = Some((settings.batch_size() / 8).max(1));
                }
                // A sequence reports frames, not the samples of each.
                let mode = if progress {
                    args.progress
                } else {
                    ProgressMode::None
                };
                let mut bar = Progress::new(mode, "path tracing", "spp", settings.spp as u64);
                let frame = pt.render(ctx, gpu, scene, &settings, &mut |done, _| {
                    bar.set(done as u64)
                });
                bar.finish();
                Ok((frame?, pt.last_stats().spp))
            }
        }
    }

    pub fn destroy(self, ctx: &lucent_vk::Context) {
        match self {
            FrameRenderer::Raster(r) => (*r).destroy(ctx),
            FrameRenderer::Pathtrace(p) => (*p).destroy(ctx),
        }
    }
}

/// Writes a frame as the output's extension asks: the beauty image or the `--aov`.
pub fn write_frame(frame: &Frame, args: &RenderArgs, path: &Path) -> Result<()> {
    let look = Look {
        tonemap: args.tonemap,
        exposure: args.exposure,
        transparent: args.transparent,
    };
    match (args.aov, Format::of(path)) {
        // Channels named as compositing tools expect them (Z, an integer id).
        (Some(aov), Some(Format::Exr)) => image_out::write_aov_exr(frame, aov, path)?,
        (Some(aov), _) => output::write_aov(frame, aov, path)?,
        (None, Some(Format::Jpeg)) => image_out::write(frame, path, Format::Jpeg, look)?,
        (None, Some(Format::Png)) if args.transparent => {
            image_out::write(frame, path, Format::Png, look)?
        }
        // EXR keeps the coverage in its alpha channel either way.
        (None, _) => output::write_color(frame, path, args.tonemap, args.exposure)?,
    }
    Ok(())
}

/// Where a sequence goes, and what plays in it.
pub struct Sequence<'a> {
    pub out: &'a SequenceOutput,
    pub selection: Option<&'a AnimationSelection>,
    pub shots: &'a [Shot],
}

/// Poses, syncs, renders and writes every frame of a sequence; returns the samples per
/// pixel of all frames together.
pub fn render_sequence(
    ctx: &lucent_vk::Context,
    gpu: &mut GpuScene,
    scene: &mut Scene,
    renderer: &mut FrameRenderer,
    job: &Job<'_>,
    seq: &Sequence<'_>,
) -> Result<u64> {
    let count = seq.shots.len() as u64;
    let mut bar = Progress::new(job.args.progress, "rendering", "frames", count);
    let mut gif = match seq.out {
        SequenceOutput::Gif(path) => Some(GifWriter::create(path, job.args)?),
        SequenceOutput::Numbered(_) => None,
    };
    let mut samples = 0u64;
    for (k, &shot) in seq.shots.iter().enumerate() {
        if let (Some(sel), Some(t)) = (seq.selection, shot.time) {
            scene
                .set_pose(sel, t)
                .with_context(|| format!("cannot pose the scene at {t} s"))?;
            gpu.update_scene_changes(ctx, scene)
                .with_context(|| format!("frame {k}: GPU sync"))?;
        }
        let (frame, spp) = renderer.render(ctx, gpu, scene, job, shot, false)?;
        samples += spp as u64;
        match (seq.out, &mut gif) {
            (SequenceOutput::Numbered(pattern), _) => {
                let path = SequenceOutput::frame_path(pattern, k);
                write_frame(&frame, job.args, &path)
                    .with_context(|| format!("frame {k}: {}", path.display()))?;
            }
            (SequenceOutput::Gif(_), Some(g)) => g.push(&frame, job.args)?,
            (SequenceOutput::Gif(_), None) => unreachable!("created above"),
        }
        bar.set(k as u64 + 1);
    }
    bar.finish();
    if let Some(g) = gif {
        g.finish()?;
    }
    Ok(samples)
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
