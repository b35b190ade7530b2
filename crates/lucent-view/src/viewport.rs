//! The viewport: syncs the GPU scene through the one sync path, renders only when something
//! changed (raster) or while samples are still missing (path tracing, one dispatch per
//! frame), hands the image to the display pass, and picks from the id AOV.

use lucent_render::view::NO_HIT;
use lucent_render::SyncReport;
use lucent_vk::Context;

use crate::camera::OrbitCamera;
use crate::display::Ids;
use crate::editor::Document;
use crate::error::ViewError;
use crate::gfx::{pt_error, Gfx};
use crate::settings::{AovView, RenderMode, RenderSettings};

/// What the viewport shows and what produced it.
pub(crate) struct Viewport {
    /// Size in physical pixels.
    pub size: (u32, u32),
    /// Where it is in the window (logical pixels).
    pub rect: egui::Rect,
    pub camera: OrbitCamera,
    /// The scene, the camera or the settings changed since the last render.
    pub needs_render: bool,
    /// Path tracing: samples per pixel accumulated for the current state.
    pub spp: u32,
    /// The renderer whose targets hold the frame on screen (picking reads from it).
    pub shown: Option<RenderMode>,
    /// Frames rendered (raster frames or path-tracing dispatches).
    pub renders: u64,
    /// The last sync that uploaded anything.
    pub last_upload: Option<SyncReport>,
    /// How long this frame's sync took (`update_scene_changes`, its submission waited for).
    pub sync_time: std::time::Duration,
    /// The window thread's CPU time in that sync (not the wait for the device).
    pub sync_thread_cpu: std::time::Duration,
    /// The node under the pointer (highlighted), and where to look for it next frame.
    pub hovered: Option<usize>,
    pub hover_at: Option<(u32, u32)>,
    /// The settings the frame on screen was made with.
    rendered_with: Option<RenderSettings>,
}

impl Viewport {
    pub fn new(camera: OrbitCamera) -> Viewport {
        Viewport {
            size: (0, 0),
            rect: egui::Rect::NOTHING,
            camera,
            needs_render: true,
            spp: 0,
            shown: None,
            renders: 0,
            last_upload: None,
            sync_time: std::time::Duration::ZERO,
            sync_thread_cpu: std::time::Duration::ZERO,
            hovered: None,
            hover_at: None,
            rendered_with: None,
        }
    }

    /// Whether the next frames will render without new input (path tracing still
    /// accumulating).
    pub fn busy(&self, settings: &RenderSettings) -> bool {
        self.needs_render
            || (settings.mode == RenderMode::PathTrace
                && settings.aov == AovView::Beauty
                && self.spp < settings.spp_target)
    }

    /// Syncs the GPU scene with `doc` and renders the viewport at `size` when needed.
    /// Returns what the sync uploaded (None: nothing).
    pub fn update(
        &mut self,
        ctx: &Context,
        g: &mut Gfx,
        doc: &mut Document,
        settings: &RenderSettings,
        size: (u32, u32),
    ) -> Result<Option<String>, ViewError> {
        let (sync_start, sync_cpu) = (std::time::Instant::now(), cpu_time::ThreadTime::now());
        let report = g.gpu.update_scene_changes(ctx, &mut doc.scene)?;
        self.sync_time = sync_start.elapsed();
        self.sync_thread_cpu = sync_cpu.elapsed();
        let uploaded = report.render_node_entries > 0
            || report.tlas_instances > 0
            || report.blas_built > 0
            || report.geometry_bytes > 0
            || report.material_entries > 0
            || report.light_entries > 0;
        let status = uploaded.then(|| {
            format!(
                "{} B nodes, {} instances, {} BLAS",
                report.render_node_bytes, report.tlas_instances, report.blas_built
            )
        });
        if uploaded {
            self.last_upload = Some(report);
            self.needs_render = true;
        }
        if size != self.size {
            self.size = size;
            self.needs_render = true;
        }
        if !self
            .rendered_with
            .as_ref()
            .is_some_and(|r| r.same_image(settings))
        {
            self.needs_render = true;
        }
        let pathtrace = settings.mode == RenderMode::PathTrace && ctx.ray_tracing();
        let read_back = settings.aov != AovView::Beauty || settings.cpu_display;
        if self.needs_render {
            self.spp = 0;
        }
        if read_back {
            if self.needs_render {
                self.render_aov(ctx, g, doc, settings, pathtrace)?;
            }
        } else if pathtrace {
            if self.spp < settings.spp_target {
                self.trace(ctx, g, doc, settings)?;
            }
        } else if self.needs_render {
            self.raster(ctx, g, doc, settings)?;
        }
        self.needs_render = false;
        self.rendered_with = Some(settings.clone());
        Ok(status)
    }

    fn raster(
        &mut self,
        ctx: &Context,
        g: &mut Gfx,
        doc: &Document,
        settings: &RenderSettings,
    ) -> Result<(), ViewError> {
        let raster_settings = self.raster_settings(settings);
        g.raster
            .render_on_gpu(ctx, &g.gpu, &doc.scene, &raster_settings)?;
        // The display image is about to change: the last frame must be done sampling it.
        g.swapchain.wait_frame(ctx)?;
        if let (Some((image, layout)), Some((ids, id_layout))) =
            (g.raster.color_target(), g.raster.id_target())
        {
            g.display
                .show(ctx, image, layout, Ids::Image(ids, id_layout))?;
        }
        self.shown = Some(RenderMode::Raster);
        self.renders += 1;
        Ok(())
    }

    /// One dispatch of `samples_per_frame` samples at the path-tracing resolution.
    fn trace(
        &mut self,
        ctx: &Context,
        g: &mut Gfx,
        doc: &Document,
        settings: &RenderSettings,
    ) -> Result<(), ViewError> {
        let pt_settings = self.trace_settings(settings, settings.trace_size(self.size));
        g.ensure_path_tracer(ctx)?;
        let pt = g.pathtracer.as_mut().expect("made above");
        let count = settings
            .samples_per_frame
            .min(settings.spp_target - self.spp)
            .max(1);
        pt.trace_progressive(ctx, &g.gpu, &doc.scene, &pt_settings, self.spp, count)
            .map_err(pt_error)?;
        self.spp += count;
        g.swapchain.wait_frame(ctx)?;
        let pt = g.pathtracer.as_ref();
        if let (Some((image, layout)), Some((buffer, width, height, stride))) = (
            pt.and_then(|p| p.accumulation()),
            pt.and_then(|p| p.aov_buffer()),
        ) {
            let ids = Ids::Buffer {
                buffer,
                width,
                height,
                stride,
            };
            g.display.show(ctx, image, layout, ids)?;
        }
        self.shown = Some(RenderMode::PathTrace);
        self.renders += 1;
        Ok(())
    }

    /// Renders one frame with its AOVs read back and shows the chosen one (or the beauty
    /// tone-mapped on the CPU, `cpu_display`) through the display pass, as it is: the
    /// colours on screen are exactly those of the headless PNG writer.
    fn render_aov(
        &mut self,
        ctx: &Context,
        g: &mut Gfx,
        doc: &Document,
        settings: &RenderSettings,
        pathtrace: bool,
    ) -> Result<(), ViewError> {
        let frame = if pathtrace {
            let (w, h) = settings.trace_size(self.size);
            let pt_settings = self.trace_settings(settings, (w, h));
            g.ensure_path_tracer(ctx)?;
            let pt = g.pathtracer.as_mut().expect("made above");
            pt.render(ctx, &g.gpu, &doc.scene, &pt_settings, &mut |_, _| {})
                .map_err(pt_error)?
        } else {
            let raster_settings = self.raster_settings(settings);
            g.raster.render(ctx, &g.gpu, &doc.scene, &raster_settings)?
        };
        let rgba = match settings.aov.aov() {
            Some(aov) => lucent_render::output::aov_rgba8(&frame, aov),
            None => lucent_render::output::to_rgba8(
                &frame,
                lucent_render::output::ToneMapper::PbrNeutral,
                0.0,
            ),
        };
        // The display images are about to change: the last frame must be done sampling them.
        g.swapchain.wait_frame(ctx)?;
        let size = (frame.width, frame.height);
        let ids = if pathtrace {
            g.pathtracer.as_ref().and_then(|p| p.aov_buffer()).map(
                |(buffer, width, height, stride)| Ids::Buffer {
                    buffer,
                    width,
                    height,
                    stride,
                },
            )
        } else {
            g.raster.id_target().map(|(i, l)| Ids::Image(i, l))
        };
        if let Some(ids) = ids {
            g.display.show_rgba8(ctx, size, &rgba, ids)?;
        }
        self.spp = u32::from(pathtrace);
        self.shown = Some(if pathtrace {
            RenderMode::PathTrace
        } else {
            RenderMode::Raster
        });
        self.renders += 1;
        Ok(())
    }

    fn raster_settings(&self, settings: &RenderSettings) -> lucent_raster::RasterSettings {
        lucent_raster::RasterSettings {
            width: self.size.0,
            height: self.size.1,
            camera: self.camera.camera(),
            environment: settings.environment.get().clone(),
            msaa_samples: settings.msaa,
            shadow_map_size: settings.shadow_map_size,
        }
    }

    fn trace_settings(
        &self,
        settings: &RenderSettings,
        (width, height): (u32, u32),
    ) -> lucent_pathtrace::PathTraceSettings {
        lucent_pathtrace::PathTraceSettings {
            width,
            height,
            camera: self.camera.camera(),
            environment: settings.environment.get().clone(),
            spp: 1,
            max_bounces: settings.bounces,
            seed: 1,
            ..Default::default()
        }
    }

    /// The node under viewport pixel (`x`, `y`) (physical pixels from the viewport's corner),
    /// from the id AOV of the frame on screen.
    pub fn pick(
        &self,
        ctx: &Context,
        g: &Gfx,
        doc: &Document,
        settings: &RenderSettings,
        (x, y): (u32, u32),
    ) -> Result<Option<usize>, ViewError> {
        let id = match self.shown {
            Some(RenderMode::Raster) => g.raster.read_id(ctx, x, y)?,
            Some(RenderMode::PathTrace) => {
                let (tw, th) = settings.trace_size(self.size);
                let sx = (x as u64 * tw as u64 / self.size.0.max(1) as u64) as u32;
                let sy = (y as u64 * th as u64 / self.size.1.max(1) as u64) as u32;
                match g.pathtracer.as_ref() {
                    Some(p) => p.read_id(ctx, sx, sy).map_err(pt_error)?,
                    None => None,
                }
            }
            None => None,
        };
        Ok(id
            .filter(|&id| id != NO_HIT)
            .and_then(|id| doc.scene.render_nodes().get(id as usize))
            .map(|rn| rn.node as usize))
    }
}
