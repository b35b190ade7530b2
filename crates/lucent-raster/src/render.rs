//! [`RasterRenderer`]: owns pipelines, targets, environment maps and descriptors, and records a
//! frame: background, opaque/masked draws, blended draws (colour pass, optionally 4x MSAA),
//! then the same draws again into the AOV attachments.

use std::time::Instant;

use lucent_render::view::{Camera, Environment, Frame, Projection};
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{
    cmd_image_transitions, vk, Access, Buffer, BufferDesc, Context, GraphicsPipeline,
    GraphicsRecorder, Image, ImageDesc, ImageTransition, MemLocation, StagingUploader,
};

use crate::aov;
use crate::draw::{Batch, Draw, DrawLists, ListBatches};
use crate::environment::{self, EnvResources};
use crate::error::{RasterError, Result};
use crate::pipeline::{BindingKey, Bindings, ColorPipelines, Pipelines, ShadowPush, PUSH_STAGES};
use crate::samplers::Samplers;
use crate::shadow::{self, CameraView, ShadowUniforms};
use crate::targets::{
    aov_clear_values, Targets, AFTER_ALL, DEPTH_FORMAT, WRITE_COLOR, WRITE_DEPTH,
};
use crate::uniforms::{CameraMatrices, FrameUniforms};

/// What to render.
#[derive(Debug, Clone, PartialEq)]
pub struct RasterSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera (its projection is fitted to width / height).
    pub camera: Camera,
    /// Background and ambient light.
    pub environment: Environment,
    /// Colour-pass samples: 1 (no anti-aliasing) or 4 (MSAA, resolved). 2 and 8 work where the
    /// device supports them.
    pub msaa_samples: u32,
    /// Texels per side of each punctual light's shadow map (cascade, cube face or cone);
    /// 0 turns shadows off.
    pub shadow_map_size: u32,
}

/// Default [`RasterSettings::shadow_map_size`].
pub const DEFAULT_SHADOW_MAP_SIZE: u32 = 1024;

impl RasterSettings {
    /// `width` x `height` through `camera`, under the procedural sky, with 4x MSAA and
    /// shadow maps of [`DEFAULT_SHADOW_MAP_SIZE`].
    pub fn new(width: u32, height: u32, camera: Camera) -> Self {
        Self {
            width,
            height,
            camera,
            environment: Environment::Sky,
            msaa_samples: 4,
            shadow_map_size: DEFAULT_SHADOW_MAP_SIZE,
        }
    }
}

/// The rasterizer. Create once per context; call [`RasterRenderer::render`] per frame and
/// [`RasterRenderer::destroy`] before the context goes.
pub struct RasterRenderer {
    pipelines: Pipelines,
    uniforms: Buffer,
    uploader: StagingUploader,
    samplers: Samplers,
    brdf_lut: Image,
    env: Option<EnvResources>,
    /// The shadow block of the frame being prepared.
    shadow_uniforms: Buffer,
    /// Depth array of the shadow maps: at least one layer (bound even when no light casts).
    shadow_map: Option<Image>,
    targets: Option<Targets>,
    bindings: Option<Bindings>,
    /// Descriptor sets built so far (one per change of what they point at).
    sets_built: u64,
    /// The frame's indirect draw commands (where the device draws indirect with a first
    /// instance): a few calls per frame instead of one per render node. One buffer serves
    /// every frame because each frame's submission is waited for before the next is
    /// prepared; frames in flight would need one per frame.
    indirect: Option<Buffer>,
    /// Draw indirect where the device can (see [`RasterRenderer::set_indirect_draws`]).
    indirect_wanted: bool,
}

/// Parts of [`RasterRenderer::new`] made so far, freed together on failure.
#[derive(Default)]
struct Partial {
    pipelines: Option<Pipelines>,
    uniforms: Option<Buffer>,
    uploader: Option<StagingUploader>,
    samplers: Option<Samplers>,
    shadow_uniforms: Option<Buffer>,
}

impl Partial {
    fn destroy(self, ctx: &Context) {
        if let Some(p) = self.pipelines {
            p.destroy(ctx);
        }
        if let Some(u) = self.uniforms {
            u.destroy(ctx);
        }
        if let Some(u) = self.uploader {
            u.destroy(ctx);
        }
        if let Some(s) = self.samplers {
            s.destroy(ctx);
        }
        if let Some(u) = self.shadow_uniforms {
            u.destroy(ctx);
        }
    }
}

impl RasterRenderer {
    /// Create the pipelines, the BRDF LUT and the per-frame buffers.
    pub fn new(ctx: &Context) -> Result<Self> {
        let mut parts = Partial::default();
        let lut = match Self::build(ctx, &mut parts) {
            Ok(lut) => lut,
            Err(e) => {
                parts.destroy(ctx);
                return Err(e);
            }
        };
        let samplers = parts.samplers.expect("built");
        let shadow_uniforms = parts.shadow_uniforms.expect("built");
        Ok(Self {
            pipelines: parts.pipelines.expect("built"),
            uniforms: parts.uniforms.expect("built"),
            uploader: parts.uploader.expect("built"),
            samplers,
            brdf_lut: lut,
            env: None,
            shadow_uniforms,
            shadow_map: None,
            targets: None,
            bindings: None,
            sets_built: 0,
            indirect: None,
            indirect_wanted: true,
        })
    }

    fn build(ctx: &Context, parts: &mut Partial) -> Result<Image> {
        parts.pipelines = Some(Pipelines::new(ctx)?);
        parts.uniforms = Some(Buffer::create(
            ctx,
            &BufferDesc::new(
                "raster frame uniforms",
                std::mem::size_of::<FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemLocation::CpuToGpu,
            ),
        )?);
        // Environment uploads are small (pre-filtered maps) except equirect backgrounds, which
        // the uploader streams in chunks.
        let up = parts.uploader.insert(StagingUploader::new(ctx, 4 << 20)?);
        parts.samplers = Some(Samplers::new(ctx)?);
        parts.shadow_uniforms = Some(Buffer::create(
            ctx,
            &BufferDesc::new(
                "raster shadow uniforms",
                std::mem::size_of::<ShadowUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemLocation::CpuToGpu,
            ),
        )?);
        environment::brdf_lut_image(ctx, up)
    }

    /// How many descriptor sets this renderer has built: one more whenever what the set points
    /// at changes (another mirror's or a rebuilt texture array, another environment).
    pub fn descriptor_sets_built(&self) -> u64 {
        self.sets_built
    }

    /// Render one frame and read it back. The GPU scene must be in sync with `scene`
    /// (`GpuScene::update_scene_changes` after edits); its buffers are re-read every call.
    pub fn render(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &RasterSettings,
    ) -> Result<Frame> {
        let recorded = self.prepare(ctx, gpu, scene, settings)?;
        ctx.submit_and_wait(|cmd| self.record(ctx, cmd, &recorded))?;
        aov::read_frame(ctx, self.targets.as_ref().expect("prepared"))
    }

    /// Render the same frame `frames` times (one submission and fence wait each, no readback
    /// in between), then read the last one back. Returns it with the median wall time per
    /// frame in milliseconds (command recording, submission and fence wait; draw lists,
    /// uniforms and environment pre-filtering are prepared once, before the loop).
    pub fn render_timed(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &RasterSettings,
        frames: u32,
    ) -> Result<(Frame, f64)> {
        let recorded = self.prepare(ctx, gpu, scene, settings)?;
        let mut times = Vec::with_capacity(frames.max(1) as usize);
        for _ in 0..frames.max(1) {
            let start = Instant::now();
            ctx.submit_and_wait(|cmd| self.record(ctx, cmd, &recorded))?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        let frame = aov::read_frame(ctx, self.targets.as_ref().expect("prepared"))?;
        Ok((frame, median))
    }

    /// Everything before recording: settings checked, environment, targets, descriptors,
    /// uniforms and draw lists up to date.
    fn prepare(
        &mut self,
        ctx: &Context,
        gpu: &GpuScene,
        scene: &Scene,
        settings: &RasterSettings,
    ) -> Result<Prepared> {
        gpu.check_mirrors(scene)?;
        let (w, h, samples) = (settings.width, settings.height, settings.msaa_samples);
        if w == 0 || h == 0 {
            return Err(RasterError::Settings(format!("image size {w}x{h}")));
        }
        self.check_samples(ctx, samples)?;
        if self.env.as_ref().map(|e| &e.key) != Some(&settings.environment) {
            let fresh = EnvResources::build(ctx, &mut self.uploader, &settings.environment)?;
            // The set still points at the old maps: drop it with them.
            if let Some(b) = self.bindings.take() {
                b.destroy(ctx);
            }
            if let Some(old) = self.env.replace(fresh) {
                old.destroy(ctx);
            }
        }
        let stale = self
            .targets
            .as_ref()
            .is_none_or(|t| (t.width, t.height, t.samples) != (w, h, samples));
        if stale {
            let fresh = Targets::new(ctx, w, h, samples)?;
            if let Some(old) = self.targets.replace(fresh) {
                old.destroy(ctx);
            }
        }
        let camera = CameraMatrices::new(&settings.camera, w, h);
        let shadows = plan_shadows(gpu, scene, settings, &camera);
        self.ensure_shadow_map(ctx, settings.shadow_map_size, shadows.layer_count())?;
        let shadow_map = self.shadow_map.as_ref().expect("made above");
        let env = self.env.as_ref().expect("built above");
        let key = BindingKey {
            uniforms: self.uniforms.raw(),
            textures: gpu.texture_generation(),
            env: [
                (env.background.view(), self.samplers.env.raw()),
                (env.specular.view(), self.samplers.env.raw()),
                (self.brdf_lut.view(), self.samplers.lut.raw()),
            ],
            shadow_map: (shadow_map.view(), self.samplers.shadow.raw()),
            scene_copy: (
                self.targets.as_ref().expect("made above").scene_copy.view(),
                self.samplers.scene_copy.raw(),
            ),
        };
        if self.bindings.as_ref().map(|b| &b.key) != Some(&key) {
            let fresh = Bindings::new(
                ctx,
                &self.pipelines.set_layout,
                &self.uniforms,
                &self.shadow_uniforms,
                gpu.textures(),
                key,
            )?;
            if let Some(old) = self.bindings.replace(fresh) {
                old.destroy(ctx);
            }
            self.sets_built += 1;
        }

        let u = FrameUniforms {
            scene: *gpu.scene_table_contents(),
            view_proj: camera.view_proj.to_cols_array(),
            inv_view_proj: camera.view_proj.inverse().to_cols_array(),
            camera_pos: camera
                .position
                .extend(if camera.orthographic { 1.0 } else { 0.0 })
                .to_array(),
            camera_forward: camera.forward.extend(0.0).to_array(),
            env_constant: env.constant,
            sh: env.sh,
            env_kind: env.kind,
            specular_max_lod: env.max_lod(),
            scene_copy_max_lod: (self
                .targets
                .as_ref()
                .expect("made above")
                .scene_copy
                .mip_levels()
                - 1) as f32,
            _pad: 0,
        };
        self.uniforms.write_pod(0, &[u])?;
        self.shadow_uniforms.write_pod(0, &[shadows])?;
        let draws = DrawLists::build(scene, gpu, &camera)?;
        let batches = self.write_indirect(ctx, &draws)?;
        let color = *self.pipelines.color(ctx, samples)?;
        Ok(Prepared {
            draws,
            batches,
            color,
            shadow_layers: shadows.layer_count(),
        })
    }

    /// Record each frame's draws as a few indirect calls (on, the default, where the device
    /// has `multiDrawIndirect` and `drawIndirectFirstInstance`) or one call per render node
    /// (off: to compare, and on devices without them).
    pub fn set_indirect_draws(&mut self, on: bool) {
        self.indirect_wanted = on;
    }

    /// Whether frames draw indirect on `ctx`.
    pub fn draws_indirect(&self, ctx: &Context) -> bool {
        let f = ctx.enabled_features();
        self.indirect_wanted && f.multi_draw_indirect && f.draw_indirect_first_instance
    }

    /// Writes the draws' indirect commands (growing the buffer when they do not fit) and
    /// returns their batches; `None` where the device cannot draw indirect with a first
    /// instance (the draws are then recorded one by one).
    fn write_indirect(&mut self, ctx: &Context, draws: &DrawLists) -> Result<Option<ListBatches>> {
        if !self.draws_indirect(ctx) {
            return Ok(None);
        }
        let (commands, batches) = draws.indirect();
        let bytes = std::mem::size_of_val(commands.as_slice()) as u64;
        if bytes == 0 {
            return Ok(Some(batches));
        }
        if self.indirect.as_ref().is_none_or(|b| b.size() < bytes) {
            let size = bytes.max(64 << 10).next_power_of_two();
            let fresh = Buffer::create(
                ctx,
                &BufferDesc::new(
                    "raster indirect draws",
                    size,
                    vk::BufferUsageFlags::INDIRECT_BUFFER,
                    MemLocation::CpuToGpu,
                ),
            )?;
            if let Some(old) = self.indirect.replace(fresh) {
                old.destroy(ctx);
            }
        }
        if let Some(b) = &mut self.indirect {
            b.write_pod(0, &commands)?;
        }
        Ok(Some(batches))
    }

    /// List `list` of the frame (0 opaque, 1 transmissive, 2 blend) with `pipelines`:
    /// indirect batches where the frame has them, else one draw at a time.
    fn draw_list(
        &self,
        rec: &GraphicsRecorder<'_>,
        p: &Prepared,
        list: usize,
        pipelines: &[GraphicsPipeline; 3],
    ) {
        match (&p.batches, &self.indirect) {
            (Some(batches), Some(buffer)) => {
                draw_batches(rec, &batches.lists[list], buffer.raw(), pipelines)
            }
            _ => draw_each(rec, p.draws.list(list), pipelines),
        }
    }

    /// Every triangle draw of the frame into the shadow layer being rendered (pipeline and
    /// raster state already bound): indirect batches where the frame has them.
    fn draw_shadow_casters(&self, rec: &GraphicsRecorder<'_>, p: &Prepared) {
        const STRIDE: u64 = std::mem::size_of::<vk::DrawIndexedIndirectCommand>() as u64;
        let mut bound = Bound::default();
        if let (Some(batches), Some(buffer)) = (&p.batches, &self.indirect) {
            for b in &batches.shadow {
                bound.bind_index(rec, (b.index_buffer, 0));
                rec.draw_indexed_indirect(buffer.raw(), b.first as u64 * STRIDE, b.count);
            }
            return;
        }
        for d in p.draws.depth_writers().chain(&p.draws.blend) {
            if d.topology != 2 {
                continue;
            }
            bound.bind_index(rec, (d.index_buffer, d.index_offset));
            rec.draw_indexed(d.index_count, d.node);
        }
    }

    /// A shadow map of `size` (1 when off) with at least `layers` layers (one when none),
    /// re-made (with the descriptor set that points at it) when it is too small or of
    /// another size.
    fn ensure_shadow_map(&mut self, ctx: &Context, size: u32, layers: u32) -> Result<()> {
        let size = size.max(1);
        let fits = self
            .shadow_map
            .as_ref()
            .is_some_and(|m| m.width() == size && m.layers() >= layers.max(1));
        if fits {
            return Ok(());
        }
        let fresh = Image::create(
            ctx,
            &ImageDesc::new(
                "raster shadow maps",
                size,
                size,
                DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            )
            .with_layers(layers.max(1)),
        )?;
        if let Some(b) = self.bindings.take() {
            b.destroy(ctx);
        }
        if let Some(old) = self.shadow_map.replace(fresh) {
            old.destroy(ctx);
        }
        Ok(())
    }

    fn check_samples(&self, ctx: &Context, samples: u32) -> Result<()> {
        if !matches!(samples, 1 | 2 | 4 | 8) {
            return Err(RasterError::Settings(format!(
                "msaa_samples must be 1 or 4 (got {samples})"
            )));
        }
        let limits = lucent_vk::framebuffer_sample_counts(ctx);
        if samples > 1 && !limits.contains(vk::SampleCountFlags::from_raw(samples)) {
            return Err(RasterError::Settings(format!(
                "{samples}x MSAA is not supported by this device"
            )));
        }
        Ok(())
    }

    fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, p: &Prepared) {
        let t = self.targets.as_ref().expect("prepared");
        let set = self.bindings.as_ref().expect("prepared").set;
        let layout = self.pipelines.layout.raw();
        let rec = GraphicsRecorder::new(ctx, cmd);
        self.record_shadows(ctx, &rec, set, p);
        t.cmd_begin_frame(ctx, cmd);
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D {
                width: t.width,
                height: t.height,
            },
        };
        let depth_clear = vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        };
        let transparent = vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        };

        // Colour pass: render into the MSAA image and resolve into `color`, or straight into it.
        // With transmission it is two passes: the opaque scene, copied (with mips) for the
        // transmissive surfaces to see through, then those surfaces and the blended ones.
        let split = p.draws.has_transmission;
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let color_pass = |load: vk::AttachmentLoadOp| {
            let keep = if split && load == vk::AttachmentLoadOp::CLEAR {
                vk::AttachmentStoreOp::STORE
            } else {
                vk::AttachmentStoreOp::DONT_CARE
            };
            let color = vk::RenderingAttachmentInfo::default()
                .image_layout(attach)
                .load_op(load)
                .clear_value(transparent);
            let color = match &t.msaa_color {
                Some(m) => color
                    .image_view(m.view())
                    .store_op(keep)
                    .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                    .resolve_image_view(t.color.view())
                    .resolve_image_layout(attach),
                None => color
                    .image_view(t.color.view())
                    .store_op(vk::AttachmentStoreOp::STORE),
            };
            let depth = vk::RenderingAttachmentInfo::default()
                .image_view(t.depth.view())
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(load)
                .store_op(keep)
                .clear_value(depth_clear);
            let colors = [color];
            rec.begin_rendering(
                &vk::RenderingInfo::default()
                    .render_area(area)
                    .layer_count(1)
                    .color_attachments(&colors)
                    .depth_attachment(&depth),
            );
            rec.set_viewport(t.width, t.height);
            rec.bind_set(layout, set);
        };
        color_pass(vk::AttachmentLoadOp::CLEAR);
        rec.bind_pipeline(p.color.background);
        rec.set_raster_state(vk::CullModeFlags::NONE, vk::FrontFace::COUNTER_CLOCKWISE);
        rec.draw(3);
        self.draw_list(&rec, p, 0, &p.color.opaque);
        if split {
            rec.end_rendering();
            self.copy_opaque_scene(ctx, &rec, t);
            color_pass(vk::AttachmentLoadOp::LOAD);
        }
        self.draw_list(&rec, p, 1, &p.color.opaque);
        self.draw_list(&rec, p, 2, &p.color.blend);
        rec.end_rendering();

        // AOV pass: not multisampled; blended surfaces count where alpha >= 0.5 (aov.frag).
        let clears = aov_clear_values();
        let aovs: Vec<vk::RenderingAttachmentInfo> = t
            .aovs
            .iter()
            .zip(clears)
            .map(|(img, clear)| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(img.view())
                    .image_layout(attach)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(clear)
            })
            .collect();
        let aov_depth = vk::RenderingAttachmentInfo::default()
            .image_view(t.aov_depth.view())
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(depth_clear);
        rec.begin_rendering(
            &vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&aovs)
                .depth_attachment(&aov_depth),
        );
        rec.set_viewport(t.width, t.height);
        for list in 0..3 {
            self.draw_list(&rec, p, list, &self.pipelines.aov);
        }
        rec.end_rendering();
        t.cmd_end_frame(ctx, cmd);
    }

    /// Copy the resolved colour of the opaque draws into the scene copy's mip chain and hand
    /// the colour target back to the second colour pass.
    fn copy_opaque_scene(&self, ctx: &Context, rec: &GraphicsRecorder<'_>, t: &Targets) {
        let attach = vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL;
        let transfer = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        let color = |old, new, src, dst| ImageTransition::whole(&t.color, old, new, src, dst);
        cmd_image_transitions(
            ctx,
            rec.cmd(),
            &[color(attach, transfer, WRITE_COLOR, Access::TRANSFER_READ)],
        );
        // The first pass's shaders bound the copy (unread, in its first layout): wait for them.
        let shaders = Access::new(
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::NONE,
        );
        rec.blit_mip_chain(&t.color, shaders, &t.scene_copy);
        cmd_image_transitions(
            ctx,
            rec.cmd(),
            &[color(transfer, attach, Access::TRANSFER_READ, WRITE_COLOR)],
        );
    }

    /// Render the frame's shadow layers and leave the whole map readable by fragment shaders.
    fn record_shadows(
        &self,
        ctx: &Context,
        rec: &GraphicsRecorder<'_>,
        set: vk::DescriptorSet,
        p: &Prepared,
    ) {
        let map = self.shadow_map.as_ref().expect("prepared");
        let layout = self.pipelines.layout.raw();
        let attachment = vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL;
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let to = |old, new, src, dst| ImageTransition::whole(map, old, new, src, dst);
        cmd_image_transitions(
            ctx,
            rec.cmd(),
            &[to(
                vk::ImageLayout::UNDEFINED,
                attachment,
                AFTER_ALL,
                WRITE_DEPTH,
            )],
        );
        let size = map.width();
        for layer in 0..p.shadow_layers {
            let depth = vk::RenderingAttachmentInfo::default()
                .image_view(map.layer_view(layer).expect("a layered attachment"))
                .image_layout(attachment)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                });
            rec.begin_rendering(
                &vk::RenderingInfo::default()
                    .render_area(vk::Rect2D {
                        offset: vk::Offset2D { x: 0, y: 0 },
                        extent: vk::Extent2D {
                            width: size,
                            height: size,
                        },
                    })
                    .layer_count(1)
                    .depth_attachment(&depth),
            );
            rec.set_viewport(size, size);
            rec.bind_set(layout, set);
            rec.bind_pipeline(self.pipelines.shadow);
            // Both sides cast: a single-sided wall still blocks the light behind it.
            rec.set_raster_state(vk::CullModeFlags::NONE, vk::FrontFace::COUNTER_CLOCKWISE);
            rec.push_constants(
                layout,
                PUSH_STAGES,
                &ShadowPush {
                    layer,
                    _pad: [0; 3],
                },
            );
            self.draw_shadow_casters(rec, p);
            rec.end_rendering();
        }
        let sampled = Access::new(
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
        );
        cmd_image_transitions(
            ctx,
            rec.cmd(),
            &[to(attachment, read, WRITE_DEPTH, sampled)],
        );
    }

    /// Destroy every GPU object. Waits for the GPU first.
    pub fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        if let Some(b) = self.bindings {
            b.destroy(ctx);
        }
        if let Some(t) = self.targets {
            t.destroy(ctx);
        }
        if let Some(e) = self.env {
            e.destroy(ctx);
        }
        if let Some(m) = self.shadow_map {
            m.destroy(ctx);
        }
        self.shadow_uniforms.destroy(ctx);
        self.brdf_lut.destroy(ctx);
        self.samplers.destroy(ctx);
        self.uploader.destroy(ctx);
        self.uniforms.destroy(ctx);
        if let Some(b) = self.indirect {
            b.destroy(ctx);
        }
        self.pipelines.destroy(ctx);
    }
}

/// A frame ready to record.
struct Prepared {
    draws: DrawLists,
    /// The draws' indirect batches (see `RasterRenderer::write_indirect`).
    batches: Option<ListBatches>,
    color: ColorPipelines,
    /// Layers of the shadow map this frame renders.
    shadow_layers: u32,
}

/// The shadow layers of the punctual lights (as the mirror holds them) over `scene`, as
/// `settings` sees them.
fn plan_shadows(
    gpu: &GpuScene,
    scene: &Scene,
    settings: &RasterSettings,
    camera: &CameraMatrices,
) -> ShadowUniforms {
    let lights = gpu.lights();
    let size = settings.shadow_map_size;
    let bounds = if lights.is_empty() || size == 0 {
        None
    } else {
        scene.world_bounds()
    };
    let (znear, zfar) = match settings.camera.projection {
        Projection::Perspective { znear, zfar, .. } => (znear, zfar),
        Projection::Orthographic { znear, zfar, .. } => (znear, Some(zfar)),
    };
    let view = CameraView {
        view_proj: camera.view_proj,
        position: camera.position,
        forward: camera.forward,
        znear,
        zfar,
    };
    shadow::plan(lights, bounds, &view, size)
}

/// The pipeline, raster state and index buffer a list last bound, so that each is bound
/// only when it changes.
#[derive(Default)]
struct Bound {
    pipeline: Option<GraphicsPipeline>,
    state: Option<(vk::CullModeFlags, vk::FrontFace)>,
    index: Option<(vk::Buffer, u64)>,
}

impl Bound {
    fn bind(
        &mut self,
        rec: &GraphicsRecorder<'_>,
        pipeline: GraphicsPipeline,
        state: (vk::CullModeFlags, vk::FrontFace),
        index: (vk::Buffer, u64),
    ) {
        if self.pipeline != Some(pipeline) {
            rec.bind_pipeline(pipeline);
            self.pipeline = Some(pipeline);
        }
        if self.state != Some(state) {
            rec.set_raster_state(state.0, state.1);
            self.state = Some(state);
        }
        self.bind_index(rec, index);
    }

    /// Only the index buffer (`buffer` at byte `offset`), where the pass set the rest.
    fn bind_index(&mut self, rec: &GraphicsRecorder<'_>, index: (vk::Buffer, u64)) {
        if self.index != Some(index) {
            rec.bind_index_buffer(index.0, index.1);
            self.index = Some(index);
        }
    }
}

/// Record `batches` (commands in `buffer`) with the pipeline of each one's topology.
fn draw_batches(
    rec: &GraphicsRecorder<'_>,
    batches: &[Batch],
    buffer: vk::Buffer,
    pipelines: &[GraphicsPipeline; 3],
) {
    const STRIDE: u64 = std::mem::size_of::<vk::DrawIndexedIndirectCommand>() as u64;
    let mut bound = Bound::default();
    for b in batches {
        let state = (b.cull, b.front);
        bound.bind(rec, pipelines[b.topology], state, (b.index_buffer, 0));
        rec.draw_indexed_indirect(buffer, b.first as u64 * STRIDE, b.count);
    }
}

/// Record `draws` one by one with the pipeline of each draw's topology.
fn draw_each(rec: &GraphicsRecorder<'_>, draws: &[Draw], pipelines: &[GraphicsPipeline; 3]) {
    let mut bound = Bound::default();
    for d in draws {
        let state = (d.cull, d.front);
        bound.bind(
            rec,
            pipelines[d.topology],
            state,
            (d.index_buffer, d.index_offset),
        );
        rec.draw_indexed(d.index_count, d.node);
    }
}

// Rendering for an interactive viewport (no readback); a child module so it reuses
// `prepare` and `record`.
mod viewport;
