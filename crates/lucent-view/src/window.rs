//! The window loop: winit events and script steps become egui input; each frame applies the
//! pending edits, syncs the GPU scene through `update_scene_changes`, renders the viewport when
//! something changed, and presents the UI.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use egui::{Key, KeyboardShortcut, Modifiers};
use glam::Vec3;
use lucent_render::output::{self, ToneMapper};
use lucent_render::view::{Environment, Frame, NO_HIT};
use lucent_render::{GpuScene, SyncReport};
use lucent_scene::editor::NodeRef;
use lucent_scene::{LoadOptions, Scene};
use lucent_vk::gpu_allocator::vulkan::Allocator;
use lucent_vk::{vk, Context, ContextConfig, DeviceSelector, Swapchain, SwapchainDesc};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key as WKey, NamedKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

use crate::camera::OrbitCamera;
use crate::editor::Document;
use crate::error::ViewError;
use crate::input::{Button, Input};
use crate::script::{self, Step};
use crate::ui::{self, RenderMode, Status, UiState};

type UiRenderer = egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>;

/// What `lucent view` was asked to do.
pub struct ViewOptions {
    /// The scene (already loaded).
    pub scene: Scene,
    /// Its file (Ctrl+S saves there); `None` for the demo.
    pub path: Option<PathBuf>,
    /// A label for the title bar.
    pub label: String,
    /// The Vulkan device.
    pub device: DeviceSelector,
    /// Validation layer on; any message fails the run.
    pub validate: bool,
    /// A scripted run: the steps, and the file they came from.
    pub script: Option<Vec<Step>>,
    /// Write the session's edits as a `lucent edit --script` file.
    pub record: Option<PathBuf>,
    /// Quit without asking, even with unsaved changes.
    pub no_prompt: bool,
    /// Window size, logical pixels.
    pub size: (u32, u32),
    /// Start with vsync on.
    pub vsync: bool,
}

/// Opens the window and runs until it is closed (or the script ends).
pub fn run(options: ViewOptions) -> Result<(), ViewError> {
    let ctx = Context::new(&ContextConfig {
        app_name: "lucent view".into(),
        validation: options.validate,
        device: options.device.clone(),
        window: true,
        ..Default::default()
    })?;
    let event_loop = EventLoop::new().map_err(|e| ViewError::Window(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(ctx, options);
    let ran = event_loop
        .run_app(&mut app)
        .map_err(|e| ViewError::Window(e.to_string()));
    let outcome = app.finish();
    ran?;
    outcome
}

/// GPU objects that exist while the window does (destroyed before the context).
struct Gfx {
    window: Arc<Window>,
    swapchain: Swapchain,
    renderer: Option<UiRenderer>,
    ui_alloc: Option<Arc<Mutex<Allocator>>>,
    gpu: GpuScene,
    raster: Option<lucent_raster::RasterRenderer>,
    pathtracer: Option<lucent_pathtrace::PathTracer>,
}

/// The last viewport image and what produced it.
struct Viewport {
    texture: Option<egui::TextureHandle>,
    frame: Option<Frame>,
    size: (u32, u32),
    camera: OrbitCamera,
    needs_render: bool,
    /// Path tracing: the running sum of samples and how many.
    accum: Vec<[f32; 4]>,
    spp: u32,
}

struct ScriptRunner {
    steps: Vec<Step>,
    next: usize,
    wait: u32,
    release: Option<Button>,
    tries: u32,
}

/// The options a running window keeps.
struct Settings {
    label: String,
    validate: bool,
    record: Option<PathBuf>,
    no_prompt: bool,
    size: (u32, u32),
}

struct App {
    ctx: Option<Context>,
    options: Settings,
    doc: Document,
    gfx: Option<Gfx>,
    egui: egui::Context,
    events: Vec<egui::Event>,
    modifiers: Modifiers,
    pointer: egui::Pos2,
    ui: UiState,
    view: Viewport,
    script: Option<ScriptRunner>,
    error: Option<ViewError>,
    quit: bool,
    started: Instant,
    frames: u64,
    fps_since: (Instant, u64),
    last_upload: Option<SyncReport>,
    capture: Option<PathBuf>,
    dropped: Vec<PathBuf>,
    resize_to: Option<(u32, u32)>,
    ready: bool,
}

impl App {
    fn new(ctx: Context, options: ViewOptions) -> App {
        let ViewOptions {
            scene,
            path,
            label,
            device: _,
            validate,
            script,
            record,
            no_prompt,
            size,
            vsync,
        } = options;
        let options = Settings {
            label,
            validate,
            record,
            no_prompt,
            size,
        };
        let (lo, hi) = scene
            .world_bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let ui = UiState {
            mode: RenderMode::Raster,
            pathtrace_unavailable: ctx
                .ray_tracing_unavailable_reason()
                .map(str::to_owned)
                .or_else(|| (!ctx.ray_tracing()).then(|| "no ray tracing".to_owned())),
            renaming: None,
            status: Status {
                device: ctx.info().name.clone(),
                ..Default::default()
            },
            vsync,
            confirm_quit: false,
        };
        let script = script.map(|steps| ScriptRunner {
            steps,
            next: 0,
            wait: 0,
            release: None,
            tries: 0,
        });
        App {
            doc: Document::new(scene, path),
            ctx: Some(ctx),
            options,
            gfx: None,
            egui: egui::Context::default(),
            events: Vec::new(),
            modifiers: Modifiers::NONE,
            pointer: egui::Pos2::ZERO,
            ui,
            view: Viewport {
                texture: None,
                frame: None,
                size: (0, 0),
                camera: OrbitCamera::framing(lo, hi),
                needs_render: true,
                accum: Vec::new(),
                spp: 0,
            },
            script,
            error: None,
            quit: false,
            started: Instant::now(),
            frames: 0,
            fps_since: (Instant::now(), 0),
            last_upload: None,
            capture: None,
            dropped: Vec::new(),
            resize_to: None,
            ready: false,
        }
    }

    fn fail(&mut self, e: ViewError, event_loop: &ActiveEventLoop) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn create_gfx(&mut self, event_loop: &ActiveEventLoop) -> Result<(), ViewError> {
        let ctx = self
            .ctx
            .as_ref()
            .ok_or_else(|| ViewError::Window("no context".into()))?;
        let (w, h) = self.options.size;
        let attrs = Window::default_attributes()
            .with_title(format!("Lucent — {}", self.options.label))
            .with_inner_size(winit::dpi::LogicalSize::new(w as f64, h as f64));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| ViewError::Window(e.to_string()))?,
        );
        let display = window
            .display_handle()
            .map_err(|e| ViewError::Window(e.to_string()))?
            .as_raw();
        let handle = window
            .window_handle()
            .map_err(|e| ViewError::Window(e.to_string()))?
            .as_raw();
        let size = window.inner_size();
        let mut swapchain = Swapchain::new(
            ctx,
            display,
            handle,
            &SwapchainDesc {
                width: size.width,
                height: size.height,
                vsync: self.ui.vsync,
            },
        )?;
        let built = (|| -> Result<(UiRenderer, Arc<Mutex<Allocator>>, GpuScene), ViewError> {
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
            let gpu = GpuScene::new(ctx, &mut self.doc.scene)?;
            Ok((renderer, alloc, gpu))
        })();
        let (renderer, alloc, mut gpu) = match built {
            Ok(b) => b,
            Err(e) => {
                swapchain.destroy(ctx);
                return Err(e);
            }
        };
        let raster = match lucent_raster::RasterRenderer::new(ctx) {
            Ok(r) => r,
            Err(e) => {
                drop(renderer);
                drop(alloc);
                gpu.destroy(ctx);
                swapchain.destroy(ctx);
                return Err(e.into());
            }
        };
        let _ = gpu.update_scene_changes(ctx, &mut self.doc.scene);
        self.gfx = Some(Gfx {
            window,
            swapchain,
            renderer: Some(renderer),
            ui_alloc: Some(alloc),
            gpu,
            raster: Some(raster),
            pathtracer: None,
        });
        Ok(())
    }

    /// Tears the GPU objects down and checks validation; the result of the whole run.
    fn finish(&mut self) -> Result<(), ViewError> {
        if let Some(ctx) = self.ctx.take() {
            if let Some(mut g) = self.gfx.take() {
                let _ = ctx.wait_idle();
                drop(g.renderer.take());
                drop(g.ui_alloc.take());
                if let Some(r) = g.raster.take() {
                    r.destroy(&ctx);
                }
                if let Some(p) = g.pathtracer.take() {
                    p.destroy(&ctx);
                }
                g.gpu.destroy(&ctx);
                g.swapchain.destroy(&ctx);
                drop(g.window);
            }
            let validate = self.options.validate || ctx.validation_enabled();
            let messages = ctx.finish();
            if validate && self.error.is_none() {
                let problems: Vec<_> = messages.into_iter().filter(|m| m.is_problem()).collect();
                if let Some(first) = problems.first() {
                    self.error = Some(ViewError::Validation {
                        count: problems.len(),
                        first: format!("{} {}", first.id_name, first.text),
                    });
                }
            }
        }
        if let (Some(path), None) = (&self.options.record, &self.error) {
            let text = serde_json::to_string_pretty(&self.doc.recorded).unwrap_or_default();
            if let Err(e) = std::fs::write(path, text + "\n") {
                self.error = Some(ViewError::Io {
                    path: path.clone(),
                    message: e.to_string(),
                });
            }
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn input(&mut self, input: Input) {
        let m = self.modifiers;
        match input {
            Input::MouseMove(x, y) => {
                self.pointer = egui::pos2(x, y);
                self.events.push(egui::Event::PointerMoved(self.pointer));
            }
            Input::MouseButton(b, pressed) => self.events.push(egui::Event::PointerButton {
                pos: self.pointer,
                button: match b {
                    Button::Left => egui::PointerButton::Primary,
                    Button::Right => egui::PointerButton::Secondary,
                    Button::Middle => egui::PointerButton::Middle,
                },
                pressed,
                modifiers: m,
            }),
            Input::Scroll(lines) => self.events.push(egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Line,
                delta: egui::vec2(0.0, lines),
                phase: egui::TouchPhase::Move,
                modifiers: m,
            }),
            Input::Key { key, pressed } => self.events.push(egui::Event::Key {
                key,
                physical_key: None,
                pressed,
                repeat: false,
                modifiers: m,
            }),
            Input::Modifiers(m) => self.modifiers = m,
            Input::Text(t) => self.events.push(egui::Event::Text(t)),
            Input::Resize(w, h) => {
                if let Some(g) = &mut self.gfx {
                    g.swapchain.resize(w, h);
                }
            }
            Input::DropFile(p) => self.dropped.push(p),
            Input::PointerGone => self.events.push(egui::Event::PointerGone),
            Input::Close => self.request_quit(),
        }
    }

    fn request_quit(&mut self) {
        if self.doc.dirty() && !self.options.no_prompt {
            self.ui.confirm_quit = true;
        } else {
            self.quit = true;
        }
    }

    /// Feeds the script's steps for this frame; returns false when the script failed.
    fn advance_script(&mut self) -> Result<(), ViewError> {
        let Some(mut s) = self.script.take() else {
            return Ok(());
        };
        let r = self.run_steps(&mut s);
        self.script = Some(s);
        r
    }

    fn run_steps(&mut self, s: &mut ScriptRunner) -> Result<(), ViewError> {
        if let Some(b) = s.release.take() {
            self.input(Input::MouseButton(b, false));
            return Ok(());
        }
        if s.wait > 0 {
            s.wait -= 1;
            return Ok(());
        }
        while let Some(step) = s.steps.get(s.next).cloned() {
            s.next += 1;
            let n = s.next;
            let fail = |message: String| Err(ViewError::Assertion { step: n, message });
            match step {
                Step::MouseMove { x, y } => self.input(Input::MouseMove(x, y)),
                Step::MousePress { button } => {
                    self.input(Input::MouseButton(button, true));
                    return Ok(());
                }
                Step::MouseRelease { button } => {
                    self.input(Input::MouseButton(button, false));
                    return Ok(());
                }
                Step::Click { x, y, button } => {
                    self.input(Input::MouseMove(x, y));
                    self.input(Input::MouseButton(button, true));
                    s.release = Some(button);
                    return Ok(());
                }
                Step::Key { key, ctrl, shift } => {
                    let Some(k) = script::key(&key) else {
                        return fail(format!("unknown key {key:?}"));
                    };
                    let mods = Modifiers {
                        ctrl,
                        command: ctrl,
                        shift,
                        ..Modifiers::NONE
                    };
                    self.input(Input::Modifiers(mods));
                    self.input(Input::Key {
                        key: k,
                        pressed: true,
                    });
                    self.input(Input::Key {
                        key: k,
                        pressed: false,
                    });
                    self.input(Input::Modifiers(Modifiers::NONE));
                    return Ok(());
                }
                Step::Text { text } => {
                    self.input(Input::Text(text));
                    return Ok(());
                }
                Step::Scroll { delta } => {
                    self.input(Input::Scroll(delta));
                    return Ok(());
                }
                Step::Resize { width, height } => {
                    self.resize_to = Some((width, height));
                    s.wait = 2;
                    return Ok(());
                }
                Step::DropFile { path } => {
                    self.input(Input::DropFile(path));
                    return Ok(());
                }
                Step::Edit { edit } => {
                    let scene = &self.doc.scene;
                    match edit.try_map_nodes(|r| scene.resolve_node(&r)) {
                        Ok(e) => self.doc.pending.push(e),
                        Err(e) => return fail(e.to_string()),
                    }
                    return Ok(());
                }
                Step::WaitFrames { frames } => {
                    s.wait = frames.saturating_sub(1);
                    return Ok(());
                }
                Step::WaitUntilSelected { node, max_frames } => {
                    let want = self.resolve(&node, n)?;
                    if self.doc.selection != Some(want) {
                        s.tries += 1;
                        if s.tries > max_frames {
                            return fail(format!(
                                "node {want} was not selected within {max_frames} frames (selection: {:?})",
                                self.doc.selection
                            ));
                        }
                        s.next -= 1;
                        return Ok(());
                    }
                    s.tries = 0;
                }
                Step::Screenshot { path } => {
                    self.capture = Some(path);
                    return Ok(());
                }
                Step::AssertSelection { node } => {
                    let want = match &node {
                        Some(r) => Some(self.resolve(r, n)?),
                        None => None,
                    };
                    if self.doc.selection != want {
                        return fail(format!(
                            "selection is {:?}, expected {want:?}",
                            self.doc.selection
                        ));
                    }
                }
                Step::AssertTrs {
                    node,
                    translation,
                    rotation,
                    scale,
                    tolerance,
                } => {
                    let i = self.resolve(&node, n)?;
                    let Some(trs) = self.doc.trs(i) else {
                        return fail(format!("node {i} has no TRS"));
                    };
                    let close = |a: &[f32], b: &[f32]| {
                        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance)
                    };
                    let checks = [
                        (
                            "translation",
                            translation.map(|v| v.to_vec()),
                            trs.translation.to_vec(),
                        ),
                        (
                            "rotation",
                            rotation.map(|v| v.to_vec()),
                            trs.rotation.to_vec(),
                        ),
                        ("scale", scale.map(|v| v.to_vec()), trs.scale.to_vec()),
                    ];
                    for (what, want, have) in checks {
                        if let Some(want) = want {
                            if !close(&want, &have) {
                                return fail(format!(
                                    "node {i} {what} is {have:?}, expected {want:?}"
                                ));
                            }
                        }
                    }
                }
                Step::AssertHistory { len } => {
                    let have = self.doc.scene.history().len();
                    if have != len {
                        return fail(format!("history holds {have} edits, expected {len}"));
                    }
                }
                Step::AssertDirty { dirty } => {
                    if self.doc.dirty() != dirty {
                        return fail(format!("document dirty is {}, expected {dirty}", !dirty));
                    }
                }
                Step::AssertLastSync {
                    render_node_entries,
                } => {
                    let have = self
                        .last_upload
                        .as_ref()
                        .map_or(0, |r| r.render_node_entries);
                    if have != render_node_entries {
                        return fail(format!(
                            "the last sync wrote {have} render-node entries, expected {render_node_entries} ({:?})",
                            self.last_upload
                        ));
                    }
                }
                Step::Quit => {
                    self.quit = true;
                    return Ok(());
                }
            }
        }
        // The script ran to its end: quit without a prompt.
        if s.wait == 0 && s.release.is_none() {
            self.quit = true;
        }
        Ok(())
    }

    fn resolve(&self, r: &NodeRef, step: usize) -> Result<usize, ViewError> {
        self.doc
            .scene
            .resolve_node(r)
            .map_err(|e| ViewError::Assertion {
                step,
                message: e.to_string(),
            })
    }

    fn open(&mut self, path: PathBuf) {
        let scene = match Scene::load(&path, &LoadOptions::default()) {
            Ok(s) => s,
            Err(e) => {
                self.doc.last_error = Some(format!("{}: {e}", path.display()));
                return;
            }
        };
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_mut()) else {
            return;
        };
        let _ = ctx.wait_idle();
        let mut doc = Document::new(scene, Some(path.clone()));
        match GpuScene::new(ctx, &mut doc.scene) {
            Ok(gpu) => {
                let old = std::mem::replace(&mut g.gpu, gpu);
                old.destroy(ctx);
                if let Some(p) = g.pathtracer.take() {
                    p.destroy(ctx);
                }
                let (lo, hi) = doc
                    .scene
                    .world_bounds()
                    .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
                self.view.camera = OrbitCamera::framing(lo, hi);
                self.view.needs_render = true;
                self.doc = doc;
                self.options.label = path.display().to_string();
                g.window
                    .set_title(&format!("Lucent — {}", self.options.label));
            }
            Err(e) => self.doc.last_error = Some(format!("{}: {e}", path.display())),
        }
    }

    fn save(&mut self) {
        let Some(path) = self.doc.path.clone() else {
            self.ui.status.message = "the demo has no file to save to".into();
            return;
        };
        match lucent_scene::save::save(self.doc.scene.model(), &path, &Default::default()) {
            Ok(_) => {
                self.doc.mark_saved();
                self.ui.status.message = format!("saved {}", path.display());
            }
            Err(e) => self.doc.last_error = Some(format!("save: {e}")),
        }
    }

    fn frame_selection(&mut self) {
        let scene = &self.doc.scene;
        let bounds = match self.doc.selection {
            Some(node) => {
                let range = scene.registry().render_nodes_for_node(node);
                let mut lo = Vec3::splat(f32::INFINITY);
                let mut hi = Vec3::splat(f32::NEG_INFINITY);
                for rn in &scene.render_nodes()[range] {
                    if let Some((a, b)) = scene.primitive_bounds(rn.render_prim as usize) {
                        let c = rn.world.cols;
                        let m = glam::Affine3A::from_cols_array(&[
                            c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1],
                            c[2][2], c[3][0], c[3][1], c[3][2],
                        ]);
                        for i in 0..8 {
                            let p = Vec3::new(
                                if i & 1 == 0 { a.x } else { b.x },
                                if i & 2 == 0 { a.y } else { b.y },
                                if i & 4 == 0 { a.z } else { b.z },
                            );
                            let w = m.transform_point3(p);
                            lo = lo.min(w);
                            hi = hi.max(w);
                        }
                    }
                }
                if lo.x <= hi.x {
                    Some((lo, hi))
                } else {
                    scene.node_world(node).map(|w| {
                        let t = Vec3::from(w.translation);
                        (t - Vec3::splat(0.5), t + Vec3::splat(0.5))
                    })
                }
            }
            None => scene.world_bounds(),
        };
        if let Some((lo, hi)) = bounds {
            self.view.camera.frame(lo, hi);
            self.view.needs_render = true;
        }
    }

    /// Syncs and renders the viewport at `size` when something changed.
    fn render_viewport(&mut self, size: (u32, u32)) -> Result<(), ViewError> {
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_mut()) else {
            return Ok(());
        };
        let report = g.gpu.update_scene_changes(ctx, &mut self.doc.scene)?;
        let uploaded = report.render_node_entries > 0
            || report.tlas_instances > 0
            || report.blas_built > 0
            || report.geometry_bytes > 0
            || report.material_entries > 0
            || report.light_entries > 0;
        if uploaded {
            self.ui.status.sync = format!(
                "{} B nodes, {} instances, {} BLAS",
                report.render_node_bytes, report.tlas_instances, report.blas_built
            );
            self.last_upload = Some(report);
            self.view.needs_render = true;
        }
        if size != self.view.size {
            self.view.size = size;
            self.view.needs_render = true;
        }
        let camera = self.view.camera.camera();
        let pathtrace = self.ui.mode == RenderMode::PathTrace && ctx.ray_tracing();
        if !pathtrace && !self.view.needs_render {
            return Ok(());
        }
        if self.view.needs_render {
            self.view.accum.clear();
            self.view.spp = 0;
        }
        let (w, h) = size;
        let frame = if pathtrace {
            if g.pathtracer.is_none() {
                g.pathtracer = Some(
                    lucent_pathtrace::PathTracer::new(ctx, &g.gpu)
                        .map_err(|e| ViewError::Window(format!("path tracer: {e}")))?,
                );
            }
            let Some(pt) = g.pathtracer.as_mut() else {
                return Ok(());
            };
            // One sample per frame: input is never blocked for long.
            let settings = lucent_pathtrace::PathTraceSettings {
                width: w,
                height: h,
                camera,
                environment: Environment::Sky,
                spp: 1,
                seed: self.view.spp + 1,
                ..Default::default()
            };
            let mut f = pt
                .render(ctx, &g.gpu, &self.doc.scene, &settings, &mut |_, _| {})
                .map_err(|e| ViewError::Window(format!("path tracer: {e}")))?;
            if self.view.accum.len() != f.color.len() {
                self.view.accum = vec![[0.0; 4]; f.color.len()];
                self.view.spp = 0;
            }
            self.view.spp += 1;
            let n = self.view.spp as f32;
            for (a, c) in self.view.accum.iter_mut().zip(f.color.iter_mut()) {
                for k in 0..4 {
                    a[k] += c[k];
                    c[k] = a[k] / n;
                }
            }
            f
        } else {
            let Some(raster) = g.raster.as_mut() else {
                return Ok(());
            };
            let settings = lucent_raster::RasterSettings {
                width: w,
                height: h,
                camera,
                environment: Environment::Sky,
                msaa_samples: 4,
            };
            raster.render(ctx, &g.gpu, &self.doc.scene, &settings)?
        };
        self.view.needs_render = false;
        let mut rgba = output::to_rgba8(&frame, ToneMapper::default(), 0.0);
        for px in rgba.chunks_exact_mut(4) {
            px[3] = 255;
        }
        let image = egui::ColorImage::from_rgba_unmultiplied([w as usize, h as usize], &rgba);
        match &mut self.view.texture {
            Some(t) => t.set(image, egui::TextureOptions::LINEAR),
            None => {
                self.view.texture = Some(self.egui.load_texture(
                    "viewport",
                    image,
                    egui::TextureOptions::LINEAR,
                ))
            }
        }
        self.view.frame = Some(frame);
        Ok(())
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let (redo, undo, save, quit, frame) = ctx.input_mut(|i| {
            let redo = i.consume_shortcut(&KeyboardShortcut::new(
                Modifiers::COMMAND | Modifiers::SHIFT,
                Key::Z,
            )) || i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Y));
            let undo = i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Z));
            let save = i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::S));
            let quit = i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Q));
            let frame = i.key_pressed(Key::F) && i.modifiers.is_none();
            (redo, undo, save, quit, frame)
        });
        if redo {
            self.doc.pending_history.push(true);
        }
        if undo {
            self.doc.pending_history.push(false);
        }
        if save {
            self.save();
        }
        if quit {
            self.request_quit();
        }
        if frame && !ctx.egui_wants_keyboard_input() {
            self.frame_selection();
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        if let Err(e) = self.advance_script() {
            return self.fail(e, event_loop);
        }
        if let (Some((w, h)), Some(g)) = (self.resize_to.take(), &self.gfx) {
            let _ = g
                .window
                .request_inner_size(winit::dpi::LogicalSize::new(w as f64, h as f64));
        }
        for p in std::mem::take(&mut self.dropped) {
            self.open(p);
        }
        let Some(g) = &self.gfx else { return };
        let window = g.window.clone();
        let ppp = window.scale_factor() as f32;
        let size = window.inner_size();
        let mut raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.width as f32, size.height as f32) / ppp,
            )),
            time: Some(self.started.elapsed().as_secs_f64()),
            max_texture_side: Some(8192),
            events: std::mem::take(&mut self.events),
            ..Default::default()
        };
        raw.viewports
            .entry(egui::ViewportId::ROOT)
            .or_default()
            .native_pixels_per_point = Some(ppp);
        let egui_ctx = self.egui.clone();
        let mut failure: Option<ViewError> = None;
        let mut output = egui_ctx.run_ui(raw, |root| {
            let ctx = root.ctx().clone();
            self.shortcuts(&ctx);
            if let Some(save_first) = ui::panels(root, &mut self.doc, &mut self.ui) {
                if save_first {
                    self.save();
                }
                self.quit = true;
            }
            if self.doc.apply_pending() {
                self.view.needs_render = true;
            }
            egui::CentralPanel::default()
                .frame(egui::Frame::NONE)
                .show(root, |ui| {
                    let avail = ui.available_size();
                    let px = (
                        ((avail.x * ppp).round() as u32).max(1),
                        ((avail.y * ppp).round() as u32).max(1),
                    );
                    if let Err(e) = self.render_viewport(px) {
                        failure = Some(e);
                        return;
                    }
                    let Some(tex) = &self.view.texture else {
                        return;
                    };
                    let resp = ui.add(
                        egui::Image::new(tex)
                            .fit_to_exact_size(avail)
                            .sense(egui::Sense::click_and_drag()),
                    );
                    self.viewport_input(ui, &resp, ppp);
                });
        });
        // The deltas are taken out at once: egui insists that none is dropped unapplied.
        let mut textures = std::mem::take(&mut output.textures_delta);
        if let Some(e) = failure {
            textures.clear();
            return self.fail(e, event_loop);
        }
        let presented = self.present(output, &mut textures, ppp);
        textures.clear();
        if let Err(e) = presented {
            return self.fail(e, event_loop);
        }
        if self.quit {
            event_loop.exit();
        }
    }

    fn viewport_input(&mut self, ui: &egui::Ui, resp: &egui::Response, ppp: f32) {
        if resp.clicked() {
            if let (Some(pos), Some(frame)) = (resp.interact_pointer_pos(), &self.view.frame) {
                let rel = (pos - resp.rect.min) * ppp;
                let (x, y) = (rel.x.floor() as i64, rel.y.floor() as i64);
                if x >= 0 && y >= 0 && (x as u32) < frame.width && (y as u32) < frame.height {
                    let id = frame.id[y as usize * frame.width as usize + x as usize];
                    self.doc.selection = if id == NO_HIT {
                        None
                    } else {
                        self.doc
                            .scene
                            .render_nodes()
                            .get(id as usize)
                            .map(|rn| rn.node as usize)
                    };
                }
            }
        }
        let d = resp.drag_delta();
        if d != egui::Vec2::ZERO {
            let height = resp.rect.height();
            if resp.dragged_by(egui::PointerButton::Primary) && !ui.input(|i| i.modifiers.shift) {
                self.view.camera.orbit(d.x, d.y);
            } else {
                self.view.camera.pan(d.x, d.y, height);
            }
            self.view.needs_render = true;
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.view.camera.zoom(scroll / 50.0);
                self.view.needs_render = true;
            }
        }
    }

    fn present(
        &mut self,
        output: egui::FullOutput,
        textures: &mut egui::TexturesDelta,
        ppp: f32,
    ) -> Result<(), ViewError> {
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_mut()) else {
            return Ok(());
        };
        let Some(renderer) = g.renderer.as_mut() else {
            return Ok(());
        };
        g.swapchain.set_vsync(self.ui.vsync);
        g.swapchain.wait_frame(ctx)?;
        let pool = g.swapchain.upload_pool();
        for (id, deltas) in &textures.set {
            for delta in deltas {
                ctx.with_queue(|q| renderer.set_texture(q, pool, *id, delta))?;
            }
        }
        let primitives = self.egui.tessellate(output.shapes, ppp);
        let mut draw_error = None;
        let (outcome, capture) = g.swapchain.draw_frame(
            ctx,
            [0.1, 0.1, 0.1, 1.0],
            self.capture.is_some(),
            |cmd: vk::CommandBuffer, extent| {
                if let Err(e) = renderer.cmd_draw(cmd, extent, ppp, &primitives) {
                    draw_error = Some(e);
                }
            },
        )?;
        if let Some(e) = draw_error {
            return Err(e.into());
        }
        if !textures.free.is_empty() {
            g.swapchain.wait_frame(ctx)?;
            for id in &textures.free {
                renderer.free_texture(*id)?;
            }
        }
        if outcome == lucent_vk::FrameOutcome::Presented {
            self.frames += 1;
            let (since, n) = self.fps_since;
            let dt = since.elapsed().as_secs_f32();
            if dt >= 0.5 {
                self.ui.status.fps = (self.frames - n) as f32 / dt;
                self.fps_since = (Instant::now(), self.frames);
                tracing::info!(fps = self.ui.status.fps, "frame rate");
            }
            if !self.ready && self.view.frame.is_some() {
                self.ready = true;
                g.window
                    .set_title(&format!("Lucent — {} [ready]", self.options.label));
            }
            if let (Some(path), Some(c)) = (self.capture.take(), capture) {
                let img =
                    image::RgbaImage::from_raw(c.width, c.height, c.rgba).ok_or_else(|| {
                        ViewError::Io {
                            path: path.clone(),
                            message: "capture size mismatch".into(),
                        }
                    })?;
                img.save(&path).map_err(|e| ViewError::Io {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
            }
        } else if let Some(s) = &mut self.script {
            // A skipped frame takes no screenshot: try it again next frame.
            if let Some(p) = self.capture.take() {
                s.next -= 1;
                let _ = p;
            }
        }
        Ok(())
    }
}

fn map_key(key: &WKey) -> Option<Key> {
    match key {
        WKey::Named(n) => Some(match n {
            NamedKey::Enter => Key::Enter,
            NamedKey::Escape => Key::Escape,
            NamedKey::Tab => Key::Tab,
            NamedKey::Backspace => Key::Backspace,
            NamedKey::Delete => Key::Delete,
            NamedKey::ArrowLeft => Key::ArrowLeft,
            NamedKey::ArrowRight => Key::ArrowRight,
            NamedKey::ArrowUp => Key::ArrowUp,
            NamedKey::ArrowDown => Key::ArrowDown,
            NamedKey::Home => Key::Home,
            NamedKey::End => Key::End,
            NamedKey::Space => Key::Space,
            _ => return None,
        }),
        WKey::Character(s) => script::key(s.as_str()),
        _ => None,
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_none() {
            if let Err(e) = self.create_gfx(event_loop) {
                self.fail(e, event_loop);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let ppp = self
            .gfx
            .as_ref()
            .map_or(1.0, |g| g.window.scale_factor() as f32);
        match event {
            WindowEvent::CloseRequested => self.input(Input::Close),
            WindowEvent::Resized(s) => self.input(Input::Resize(s.width, s.height)),
            WindowEvent::CursorMoved { position, .. } => self.input(Input::MouseMove(
                position.x as f32 / ppp,
                position.y as f32 / ppp,
            )),
            WindowEvent::CursorLeft { .. } => self.input(Input::PointerGone),
            WindowEvent::MouseInput { state, button, .. } => {
                let b = match button {
                    MouseButton::Left => Button::Left,
                    MouseButton::Right => Button::Right,
                    MouseButton::Middle => Button::Middle,
                    _ => return,
                };
                self.input(Input::MouseButton(b, state == ElementState::Pressed));
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.input(Input::Scroll(lines));
            }
            WindowEvent::ModifiersChanged(m) => {
                let s = m.state();
                self.input(Input::Modifiers(Modifiers {
                    alt: s.alt_key(),
                    ctrl: s.control_key(),
                    shift: s.shift_key(),
                    mac_cmd: false,
                    command: s.control_key(),
                }));
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let pressed = event.state == ElementState::Pressed;
                if let Some(key) = map_key(&event.logical_key) {
                    self.input(Input::Key { key, pressed });
                }
                if pressed && !self.modifiers.ctrl {
                    if let Some(t) = event
                        .text
                        .as_ref()
                        .filter(|t| !t.chars().any(char::is_control))
                    {
                        self.input(Input::Text(t.to_string()));
                    }
                }
            }
            WindowEvent::DroppedFile(p) => self.input(Input::DropFile(p)),
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ => {}
        }
        if self.quit {
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }
}
