//! The GPU objects that live as long as the window: surface and swapchain, the UI renderer
//! and its allocator, the GPU scene, both renderers and the display pass. Created when the
//! window exists, destroyed (in reverse order) before the context.

use std::sync::{Arc, Mutex};

use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::gpu_allocator::vulkan::Allocator;
use lucent_vk::{Context, Swapchain, SwapchainDesc};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::Window;

use crate::display::Display;
use crate::error::ViewError;

pub(crate) type UiRenderer =
    egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>;

pub(crate) struct Gfx {
    pub window: Arc<Window>,
    pub swapchain: Swapchain,
    pub renderer: Option<UiRenderer>,
    ui_alloc: Option<Arc<Mutex<Allocator>>>,
    pub gpu: GpuScene,
    pub raster: lucent_raster::RasterRenderer,
    pub pathtracer: Option<lucent_pathtrace::PathTracer>,
    pub display: Display,
}

/// What is made so far, torn down together when a later step fails.
#[derive(Default)]
struct Partial {
    swapchain: Option<Swapchain>,
    ui: Option<(UiRenderer, Arc<Mutex<Allocator>>)>,
    gpu: Option<GpuScene>,
    raster: Option<lucent_raster::RasterRenderer>,
}

impl Partial {
    fn destroy(mut self, ctx: &Context) {
        drop(self.ui.take());
        if let Some(r) = self.raster.take() {
            r.destroy(ctx);
        }
        if let Some(g) = self.gpu.take() {
            g.destroy(ctx);
        }
        if let Some(mut s) = self.swapchain.take() {
            s.destroy(ctx);
        }
    }
}

impl Gfx {
    /// Everything for `window`, with `scene` uploaded.
    pub fn new(
        ctx: &Context,
        window: Arc<Window>,
        scene: &mut Scene,
        vsync: bool,
    ) -> Result<Gfx, ViewError> {
        let mut parts = Partial::default();
        match Self::build(ctx, &window, scene, vsync, &mut parts) {
            Ok(display) => {
                let (renderer, alloc) = parts.ui.take().expect("built");
                Ok(Gfx {
                    window,
                    swapchain: parts.swapchain.take().expect("built"),
                    renderer: Some(renderer),
                    ui_alloc: Some(alloc),
                    gpu: parts.gpu.take().expect("built"),
                    raster: parts.raster.take().expect("built"),
                    pathtracer: None,
                    display,
                })
            }
            Err(e) => {
                parts.destroy(ctx);
                Err(e)
            }
        }
    }

    fn build(
        ctx: &Context,
        window: &Window,
        scene: &mut Scene,
        vsync: bool,
        parts: &mut Partial,
    ) -> Result<Display, ViewError> {
        let window_err =
            |e: winit::raw_window_handle::HandleError| ViewError::Window(e.to_string());
        let display = window.display_handle().map_err(window_err)?.as_raw();
        let handle = window.window_handle().map_err(window_err)?.as_raw();
        let size = window.inner_size();
        let swapchain = parts.swapchain.insert(Swapchain::new(
            ctx,
            display,
            handle,
            &SwapchainDesc {
                width: size.width,
                height: size.height,
                vsync,
            },
        )?);
        let alloc = lucent_vk::ui_allocator(ctx)?;
        let renderer = UiRenderer::with_gpu_allocator(
            alloc.clone(),
            ctx.device().clone(),
            egui_ash_renderer::RenderMode::RenderPass(swapchain.render_pass()),
            egui_ash_renderer::Options {
                in_flight_frames: 1,
                srgb_framebuffer: false,
                ..Default::default()
            },
        )?;
        parts.ui = Some((renderer, alloc));
        let gpu = parts.gpu.insert(GpuScene::new(ctx, scene)?);
        gpu.update_scene_changes(ctx, scene)?;
        parts.raster = Some(lucent_raster::RasterRenderer::new(ctx)?);
        Display::new(ctx, swapchain.render_pass(), swapchain.format())
    }

    /// The path tracer, made on first use (a field, so callers can borrow the GPU scene
    /// beside it).
    pub fn ensure_path_tracer(&mut self, ctx: &Context) -> Result<(), ViewError> {
        if self.pathtracer.is_none() {
            let pt = lucent_pathtrace::PathTracer::new(ctx, &self.gpu).map_err(pt_error)?;
            self.pathtracer = Some(pt);
        }
        Ok(())
    }

    /// Replaces the GPU scene (a file was opened); the path tracer is rebuilt on next use.
    pub fn replace_scene(&mut self, ctx: &Context, gpu: GpuScene) {
        let _ = ctx.wait_idle();
        std::mem::replace(&mut self.gpu, gpu).destroy(ctx);
        if let Some(p) = self.pathtracer.take() {
            p.destroy(ctx);
        }
    }

    /// Destroys everything, UI renderer first (it frees through its own allocator).
    pub fn destroy(mut self, ctx: &Context) {
        let _ = ctx.wait_idle();
        drop(self.renderer.take());
        drop(self.ui_alloc.take());
        self.display.destroy(ctx);
        self.raster.destroy(ctx);
        if let Some(p) = self.pathtracer.take() {
            p.destroy(ctx);
        }
        self.gpu.destroy(ctx);
        self.swapchain.destroy(ctx);
        drop(self.window);
    }
}

/// A path-tracer error as the window reports it.
pub(crate) fn pt_error(e: lucent_pathtrace::PathTraceError) -> ViewError {
    ViewError::Window(format!("path tracer: {e}"))
}

/// The window system `window` lives on (`x11` or `wayland`; None for any other).
pub(crate) fn window_system(window: &Window) -> Option<&'static str> {
    use winit::raw_window_handle::RawDisplayHandle;
    match window.display_handle().ok()?.as_raw() {
        RawDisplayHandle::Xlib(_) | RawDisplayHandle::Xcb(_) => Some("x11"),
        RawDisplayHandle::Wayland(_) => Some("wayland"),
        _ => None,
    }
}
