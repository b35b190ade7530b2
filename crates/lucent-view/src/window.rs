//! The window loop: winit events and script steps become egui input; each frame runs the UI
//! (which queues edits), applies them through `Scene::apply`, syncs and renders the viewport
//! when something changed, and presents. Between events nothing is drawn, unless a script,
//! a benchmark or path-tracing accumulation keeps frames coming.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use lucent_render::view::Environment;
use lucent_scene::Scene;
use lucent_vk::{Context, ContextConfig, DeviceSelector};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use crate::bench::{Bench, BenchKind, FrameClock};
use crate::camera::OrbitCamera;
use crate::editor::Document;
use crate::error::ViewError;
use crate::gfx::Gfx;
use crate::script::Step;
use crate::script_run::ScriptRunner;
use crate::ui::{Status, UiState};
use crate::viewport::Viewport;

/// Loads an environment file (.hdr / .exr) for the render-settings panel; the binary supplies
/// it (it owns the image decoders), errors are shown in the status bar.
pub type EnvLoader = Box<dyn Fn(&std::path::Path) -> Result<Environment, String>>;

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
    /// Use ray tracing where the device has it (off: raster only, path tracing greyed out).
    pub ray_tracing: bool,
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
    /// Render this many frames, each after a small orbit of the camera (so each one renders
    /// the viewport), print their times and quit.
    pub bench_frames: Option<u32>,
    /// In a benchmark run, drag a leaf node (as the gizmo does) instead of orbiting, and time
    /// the edit and the sync of each frame too.
    pub bench_drag: bool,
    /// Show the viewport through a CPU readback and an upload, as the first version of the
    /// window did (for comparison).
    pub cpu_display: bool,
    /// Environment files for the render-settings panel.
    pub env_loader: Option<EnvLoader>,
}

/// Opens the window and runs until it is closed (or the script ends).
pub fn run(options: ViewOptions) -> Result<(), ViewError> {
    let ctx = Context::new(&ContextConfig {
        app_name: "lucent view".into(),
        validation: options.validate,
        device: options.device.clone(),
        ray_tracing: options.ray_tracing,
        window: true,
        ..Default::default()
    })?;
    let event_loop = EventLoop::new().map_err(|e| ViewError::Window(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App::new(ctx, options);
    let ran = event_loop
        .run_app(&mut app)
        .map_err(|e| ViewError::Window(e.to_string()));
    let outcome = app.finish();
    ran?;
    outcome
}

/// The options a running window keeps.
pub(crate) struct Settings {
    pub label: String,
    pub validate: bool,
    pub record: Option<PathBuf>,
    pub no_prompt: bool,
    pub size: (u32, u32),
    pub env_loader: Option<EnvLoader>,
}

pub(crate) struct App {
    pub ctx: Option<Context>,
    pub options: Settings,
    pub doc: Document,
    pub gfx: Option<Gfx>,
    pub egui: egui::Context,
    pub events: Vec<egui::Event>,
    pub modifiers: egui::Modifiers,
    pub pointer: egui::Pos2,
    pub ui: UiState,
    pub view: Viewport,
    pub script: Option<ScriptRunner>,
    pub bench: Option<Bench>,
    pub clock: FrameClock,
    pub error: Option<ViewError>,
    pub quit: bool,
    pub started: Instant,
    pub capture: Option<PathBuf>,
    pub dropped: Vec<PathBuf>,
    pub resize_to: Option<(u32, u32)>,
    /// The window title says "[ready]" (the first frame with the scene is on screen).
    pub ready: bool,
    /// When egui wants the next frame (animations, tooltips); None: only on input.
    pub repaint_at: Option<Instant>,
    /// How long this frame's edits took to apply (editor, world update).
    pub edit_time: Duration,
}

/// The live-edit key of a benchmark drag (gizmo drags count up from 1, field drags have the
/// top bit set).
const BENCH_DRAG_KEY: u64 = u64::MAX >> 1;

/// The node a drag benchmark moves, and its translation: the last leaf with a mesh.
fn drag_target(doc: &Document) -> Option<(usize, [f32; 3])> {
    let nodes = &doc.scene.model().doc.nodes;
    let node = (0..nodes.len()).rev().find(|&i| {
        nodes[i].mesh.is_some() && nodes[i].children.is_empty() && nodes[i].matrix.is_none()
    })?;
    Some((node, doc.trs(node)?.translation))
}

impl App {
    fn new(ctx: Context, options: ViewOptions) -> App {
        let ViewOptions {
            scene,
            path,
            label,
            device: _,
            ray_tracing: _,
            validate,
            script,
            record,
            no_prompt,
            size,
            vsync,
            bench_frames,
            bench_drag,
            cpu_display,
            env_loader,
        } = options;
        let bench_kind = if bench_drag {
            BenchKind::Drag
        } else {
            BenchKind::Orbit
        };
        let (lo, hi) = crate::actions::bounds_or_unit(&scene);
        let ui = UiState::new(
            ctx.ray_tracing_unavailable_reason()
                .map(str::to_owned)
                .or_else(|| (!ctx.ray_tracing()).then(|| "no ray tracing".to_owned())),
            Status {
                device: ctx.info().name.clone(),
                ..Default::default()
            },
            vsync,
        );
        let mut ui = ui;
        ui.render.cpu_display = cpu_display;
        App {
            doc: Document::new(scene, path),
            ctx: Some(ctx),
            options: Settings {
                label,
                validate,
                record,
                no_prompt,
                size,
                env_loader,
            },
            gfx: None,
            egui: egui::Context::default(),
            events: Vec::new(),
            modifiers: egui::Modifiers::NONE,
            pointer: egui::Pos2::ZERO,
            ui,
            view: Viewport::new(OrbitCamera::framing(lo, hi)),
            script: script.map(ScriptRunner::new),
            bench: bench_frames.map(|n| Bench::new(n, bench_kind)),
            edit_time: Duration::ZERO,
            clock: FrameClock::new(),
            error: None,
            quit: false,
            started: Instant::now(),
            capture: None,
            dropped: Vec::new(),
            resize_to: None,
            ready: false,
            repaint_at: None,
        }
    }

    pub fn fail(&mut self, e: ViewError, event_loop: &ActiveEventLoop) {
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
        let window = event_loop
            .create_window(attrs)
            .map_err(|e| ViewError::Window(e.to_string()))?;
        self.gfx = Some(Gfx::new(
            ctx,
            std::sync::Arc::new(window),
            &mut self.doc.scene,
            self.ui.vsync,
        )?);
        Ok(())
    }

    /// Tears the GPU objects down and checks validation; the result of the whole run.
    fn finish(&mut self) -> Result<(), ViewError> {
        if let Some(ctx) = self.ctx.take() {
            if let Some(g) = self.gfx.take() {
                g.destroy(&ctx);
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
        if let (Some(b), None) = (&self.bench, &self.error) {
            println!("{}", b.report(self.view.size, &self.ui.render));
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    pub fn request_quit(&mut self) {
        if self.doc.dirty() && !self.options.no_prompt {
            self.ui.confirm_quit = true;
        } else {
            self.quit = true;
        }
    }

    /// Whether another frame must be drawn without waiting for input.
    fn wants_frame(&self) -> bool {
        self.script.is_some()
            || self.bench.is_some()
            || !self.events.is_empty()
            || self.view.busy(&self.ui.render)
            || self.repaint_at.is_some_and(|t| t <= Instant::now())
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        if let Err(e) = self.advance_script() {
            return self.fail(e, event_loop);
        }
        if let Some(b) = &mut self.bench {
            if b.done() {
                self.quit = true;
                event_loop.exit();
                return;
            }
            match b.kind {
                // Every benchmark frame renders: the camera moves a little.
                BenchKind::Orbit => {
                    self.view.camera.orbit(2.0, 0.0);
                    self.view.needs_render = true;
                }
                // Or a node is dragged, as the gizmo does it.
                BenchKind::Drag => {
                    if b.drag.is_none() {
                        b.drag = drag_target(&self.doc);
                        self.doc.selection = b.drag.map(|(n, _)| n);
                    }
                    if let Some((node, t)) = b.drag {
                        b.step += 1;
                        let dx = 0.001 * b.step as f32;
                        let edit = lucent_scene::editor::Edit::SetTrs {
                            node,
                            translation: Some([t[0] + dx, t[1], t[2]]),
                            rotation: None,
                            scale: None,
                        };
                        self.doc.pending_live = Some((BENCH_DRAG_KEY, edit));
                    }
                }
            }
        }
        if let (Some((w, h)), Some(g)) = (self.resize_to.take(), &self.gfx) {
            let _ = g
                .window
                .request_inner_size(winit::dpi::LogicalSize::new(w as f64, h as f64));
        }
        for p in std::mem::take(&mut self.dropped) {
            self.open(p);
        }
        let frame_start = Instant::now();
        let (output, ppp) = match self.run_ui() {
            Ok(Some(out)) => out,
            Ok(None) => return,
            Err(e) => return self.fail(e, event_loop),
        };
        self.schedule_repaint(&output);
        let presented = self.present(output, ppp);
        if let Err(e) = presented {
            return self.fail(e, event_loop);
        }
        if let Some(b) = &mut self.bench {
            b.record_edit(
                self.edit_time,
                self.view.sync_time,
                self.view.sync_thread_cpu,
            );
            b.record(frame_start.elapsed());
        }
        if self.quit {
            event_loop.exit();
        }
    }

    fn schedule_repaint(&mut self, output: &egui::FullOutput) {
        let delay = output
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map_or(Duration::MAX, |v| v.repaint_delay);
        self.repaint_at = (delay < Duration::from_secs(3600)).then(|| Instant::now() + delay);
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
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            other => {
                if let Some(input) = crate::events::translate(&other, ppp, self.modifiers.ctrl) {
                    for i in input {
                        self.input(i);
                    }
                }
                if let Some(g) = &self.gfx {
                    g.window.request_redraw();
                }
            }
        }
        if self.quit {
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(g) = &self.gfx else { return };
        if self.wants_frame() {
            g.window.request_redraw();
            event_loop.set_control_flow(ControlFlow::Wait);
        } else if let Some(t) = self.repaint_at {
            event_loop.set_control_flow(ControlFlow::WaitUntil(t));
        } else {
            event_loop.set_control_flow(ControlFlow::Wait);
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        if let (winit::event::StartCause::ResumeTimeReached { .. }, Some(g)) = (cause, &self.gfx) {
            g.window.request_redraw();
        }
    }
}
