//! [`PathTracer`]: owns the pipeline and the render targets, and renders a [`Frame`] from a
//! [`GpuScene`] in batches of samples (one dispatch each, progress reported in between, one
//! readback at the end).

use std::mem::size_of;
use std::time::{Duration, Instant};

use bytemuck::{Pod, Zeroable};
use lucent_render::view::{Frame, NO_HIT};
use lucent_render::{GpuScene, TEXTURE_LAYOUT};
use lucent_scene::Scene;
use lucent_vk::{
    cmd_memory_barrier, cmd_transition_image, vk, write_descriptor_set, Access, Buffer, BufferDesc,
    Context, DescriptorWrite, Image, ImageDesc, MemLocation,
};

use crate::environment::EnvResources;
use crate::error::{PathTraceError, Result};
use crate::pipeline::{self, texture_capacity, TracePipeline};
use crate::settings::{GpuGlobals, PathTraceSettings};

/// One pixel of the AOV buffer (`Aov` in `shaders/common.glsl`, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct GpuAov {
    id: u32,
    material: u32,
    primitive: u32,
    depth: f32,
    normal: [f32; 4],
    albedo: [f32; 4],
}

const _: () = assert!(size_of::<GpuAov>() == 48);

/// Timing of the last render.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderStats {
    /// Samples per pixel rendered.
    pub spp: u32,
    /// Dispatches (batches) used.
    pub batches: u32,
    /// Wall time of the dispatches (GPU work and waits), without setup and readback.
    pub trace_time: Duration,
    /// Wall time of the whole `render` call.
    pub total_time: Duration,
    /// Pixel samples (paths) per second of trace time.
    pub samples_per_second: f64,
}

/// Render targets of one image size.
struct Targets {
    width: u32,
    height: u32,
    accum: Image,
    aov: Buffer,
}

impl Targets {
    fn new(ctx: &Context, width: u32, height: u32) -> Result<Self> {
        let accum = Image::create(
            ctx,
            &ImageDesc::new(
                "path tracer accumulation",
                width,
                height,
                vk::Format::R32G32B32A32_SFLOAT,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        let aov = Buffer::create(
            ctx,
            &BufferDesc::new(
                "path tracer AOVs",
                width as u64 * height as u64 * size_of::<GpuAov>() as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
                MemLocation::GpuOnly,
            ),
        );
        match aov {
            Ok(aov) => Ok(Self {
                width,
                height,
                accum,
                aov,
            }),
            Err(e) => {
                accum.destroy(ctx);
                Err(e.into())
            }
        }
    }

    fn destroy(self, ctx: &Context) {
        self.accum.destroy(ctx);
        self.aov.destroy(ctx);
    }
}

/// The path tracer. Create once per context; render any number of frames of any
/// [`GpuScene`] (what depends on the scene's buffers is re-read every render).
pub struct PathTracer {
    pipeline: TracePipeline,
    globals: Buffer,
    targets: Option<Targets>,
    env: Option<EnvResources>,
    stats: RenderStats,
}

impl PathTracer {
    /// Builds the pipeline. Fails with [`PathTraceError::RayTracingUnavailable`] when the
    /// context has no ray tracing.
    pub fn new(ctx: &Context, gpu: &GpuScene) -> Result<PathTracer> {
        if !ctx.ray_tracing() {
            return Err(PathTraceError::RayTracingUnavailable(
                ctx.ray_tracing_unavailable_reason()
                    .unwrap_or("ray tracing disabled")
                    .to_owned(),
            ));
        }
        let pipeline = TracePipeline::new(ctx, texture_capacity(gpu.textures().len()))?;
        let globals = Buffer::create(
            ctx,
            &BufferDesc::new(
                "path tracer globals",
                size_of::<GpuGlobals>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemLocation::CpuToGpu,
            ),
        );
        match globals {
            Ok(globals) => Ok(Self {
                pipeline,
                globals,
                targets: None,
                env: None,
                stats: RenderStats::default(),
            }),
            Err(e) => {
                pipeline.destroy(ctx);
                Err(e.into())
            }
        }
    }

    /// Timing of the last successful render.
    pub fn last_stats(&self) -> RenderStats {
        self.stats
    }

    /// Renders `settings.spp` samples per pixel of `gpu` (the mirror of `scene`, in sync).
    /// `progress(done, total)` is called after every batch of samples.
    pub fn render(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &PathTraceSettings,
        progress: &mut dyn FnMut(u32, u32),
    ) -> Result<Frame> {
        let start = Instant::now();
        settings.validate()?;
        gpu.check_mirrors(scene)?;
        self.bind_scene(ctx, gpu, settings)?;
        let targets = self.targets.as_ref().expect("prepared");

        let (w, h) = (settings.width, settings.height);
        let batch = settings.batch_size();
        let trace_start = Instant::now();
        let mut done = 0u32;
        let mut batches = 0u32;
        while done < settings.spp {
            let count = batch.min(settings.spp - done);
            self.trace_batch(ctx, done, count, w, h)?;
            done += count;
            batches += 1;
            progress(done, settings.spp);
            if settings
                .time_limit
                .is_some_and(|limit| trace_start.elapsed() >= limit)
            {
                break;
            }
        }
        let trace_time = trace_start.elapsed();

        let color_bytes = ctx.read_image_raw(&targets.accum, 0, vk::ImageLayout::GENERAL)?;
        let aov_bytes = ctx.read_buffer(&targets.aov, 0, targets.aov.size())?;
        let frame = assemble_frame(w, h, &color_bytes, &aov_bytes);
        let pixel_samples = w as f64 * h as f64 * done as f64;
        self.stats = RenderStats {
            spp: done,
            batches,
            trace_time,
            total_time: start.elapsed(),
            samples_per_second: pixel_samples / trace_time.as_secs_f64().max(1e-9),
        };
        Ok(frame)
    }

    /// Brings pipeline, targets, environment and globals up to date.
    fn prepare(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        settings: &PathTraceSettings,
    ) -> Result<()> {
        if gpu.textures().len() > self.pipeline.texture_capacity as usize {
            let grown = TracePipeline::new(ctx, texture_capacity(gpu.textures().len()))?;
            std::mem::replace(&mut self.pipeline, grown).destroy(ctx);
        }
        let size_ok = self
            .targets
            .as_ref()
            .is_some_and(|t| t.width == settings.width && t.height == settings.height);
        if !size_ok {
            if let Some(t) = self.targets.take() {
                t.destroy(ctx);
            }
            self.targets = Some(Targets::new(ctx, settings.width, settings.height)?);
        }
        if !self
            .env
            .as_ref()
            .is_some_and(|e| e.matches(&settings.environment))
        {
            if let Some(e) = self.env.take() {
                e.destroy(ctx);
            }
            self.env = Some(EnvResources::new(ctx, &settings.environment)?);
        }
        let env = self.env.as_ref().expect("created");
        let globals = GpuGlobals::new(settings, [env.kind, env.size[0], env.size[1]], env.color);
        self.globals.write_pod(0, &[globals])?;
        Ok(())
    }

    /// Prepares the targets and scene resources for `settings` and writes the descriptor set.
    /// The set is not in use (every submission of this tracer is waited for), so it is
    /// rewritten each call: the TLAS and textures may have been re-created by a sync.
    fn bind_scene(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        settings: &PathTraceSettings,
    ) -> Result<()> {
        let tlas = gpu.tlas().ok_or(PathTraceError::NoTlas)?;
        self.prepare(ctx, gpu, settings)?;
        let targets = self.targets.as_ref().expect("prepared");
        let env = self.env.as_ref().expect("prepared");
        let p = &self.pipeline;

        let mut writes = vec![
            DescriptorWrite::AccelerationStructure {
                binding: pipeline::B_TLAS,
                accel: tlas,
            },
            DescriptorWrite::StorageImage {
                binding: pipeline::B_ACCUM,
                view: targets.accum.view(),
                layout: vk::ImageLayout::GENERAL,
            },
            DescriptorWrite::StorageBuffer {
                binding: pipeline::B_AOV,
                buffer: &targets.aov,
            },
            DescriptorWrite::UniformBuffer {
                binding: pipeline::B_GLOBALS,
                buffer: &self.globals,
            },
            DescriptorWrite::StorageBuffer {
                binding: pipeline::B_SCENE,
                buffer: gpu.scene_table(),
            },
            DescriptorWrite::SampledImage {
                binding: pipeline::B_ENV_MAP,
                element: 0,
                view: env.image.view(),
                sampler: env.sampler.raw(),
                layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            },
            DescriptorWrite::StorageBuffer {
                binding: pipeline::B_ENV_CDF,
                buffer: &env.cdf,
            },
        ];
        for (i, t) in gpu.textures().iter().enumerate() {
            writes.push(DescriptorWrite::SampledImage {
                binding: pipeline::B_TEXTURES,
                element: i as u32,
                view: t.view,
                sampler: t.sampler,
                layout: TEXTURE_LAYOUT,
            });
        }
        write_descriptor_set(ctx, p.set, &writes);
        Ok(())
    }

    /// Adds samples `first .. first + count` to the accumulation in one dispatch, waited for
    /// (`first == 0` starts over). The descriptor set must be bound ([`Self::bind_scene`]).
    fn trace_batch(&self, ctx: &Context, first: u32, count: u32, w: u32, h: u32) -> Result<()> {
        let targets = self.targets.as_ref().expect("prepared");
        let p = &self.pipeline;
        let push: [u32; 2] = [first, count.max(1)];
        ctx.submit_and_wait(|cmd| {
            if first == 0 {
                // Every pixel is written by sample 0: the old contents do not matter.
                cmd_transition_image(
                    ctx,
                    cmd,
                    &targets.accum,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::GENERAL,
                );
            } else {
                // Earlier samples' image and AOV writes (and any reader since) before this
                // dispatch's reads.
                cmd_memory_barrier(ctx, cmd, Access::ALL, Access::ALL);
            }
            p.pipeline.pipeline().cmd_bind(
                ctx,
                cmd,
                &p.layout,
                &[p.set],
                bytemuck::bytes_of(&push),
                vk::ShaderStageFlags::RAYGEN_KHR,
            );
            p.sbt.cmd_trace_rays(ctx, cmd, w, h, 1)
        })??;
        Ok(())
    }

    /// Destroys every GPU resource (the GPU must be idle: `render` always waits).
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
        self.globals.destroy(ctx);
        if let Some(t) = self.targets {
            t.destroy(ctx);
        }
        if let Some(e) = self.env {
            e.destroy(ctx);
        }
    }
}

fn assemble_frame(width: u32, height: u32, color: &[u8], aov: &[u8]) -> Frame {
    let color: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(color);
    let aov: Vec<GpuAov> = bytemuck::pod_collect_to_vec(aov);
    let n = width as usize * height as usize;
    let mut frame = Frame {
        width,
        height,
        color,
        id: Vec::with_capacity(n),
        material: Vec::with_capacity(n),
        primitive: Vec::with_capacity(n),
        normal: Vec::with_capacity(n),
        albedo: Vec::with_capacity(n),
        depth: Vec::with_capacity(n),
    };
    for a in &aov[..n] {
        frame.id.push(a.id);
        frame.material.push(a.material);
        frame.primitive.push(a.primitive);
        let hit = a.id != NO_HIT;
        frame.normal.push(if hit {
            [a.normal[0], a.normal[1], a.normal[2]]
        } else {
            [0.0; 3]
        });
        frame.albedo.push(if hit {
            [a.albedo[0], a.albedo[1], a.albedo[2]]
        } else {
            [0.0; 3]
        });
        frame.depth.push(if hit { a.depth } else { f32::INFINITY });
    }
    frame
}

// Progressive tracing for an interactive viewport (no readback); a child module so it reuses
// `prepare` and the targets.
mod progressive;
