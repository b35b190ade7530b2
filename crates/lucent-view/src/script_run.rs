//! Running a `--script`: each frame feeds the next steps as input (the same path window-system
//! input takes), lets frames pass for waits, and checks assertions against the editor state.

use egui::Modifiers;
use lucent_scene::editor::NodeRef;

use crate::error::ViewError;
use crate::input::{Button, Input};
use crate::script::{self, Step};
use crate::settings::{AovView, EnvChoice, RenderMode};
use crate::window::App;

/// Where a script is.
pub(crate) struct ScriptRunner {
    steps: Vec<Step>,
    /// Index of the next step.
    next: usize,
    /// Frames still to let pass.
    wait: u32,
    /// A click's release, sent the frame after its press.
    release: Option<Button>,
    /// Frames a `wait_until_*` step has waited.
    tries: u32,
    /// A `resize` step waits until the window and the viewport render have this size
    /// (logical pixels), and for how many frames it has waited.
    resizing: Option<((u32, u32), u32)>,
    /// The camera a `mark_camera` step remembered.
    marked_camera: Option<crate::camera::OrbitCamera>,
}

/// How many frames a `resize` step waits for the window system.
const RESIZE_FRAMES: u32 = 600;

impl ScriptRunner {
    pub fn new(steps: Vec<Step>) -> ScriptRunner {
        ScriptRunner {
            steps,
            next: 0,
            wait: 0,
            release: None,
            tries: 0,
            resizing: None,
            marked_camera: None,
        }
    }

    /// A screenshot step could not be taken this frame (nothing presented): run it again.
    pub fn retry_last(&mut self) {
        self.next = self.next.saturating_sub(1);
    }
}

/// What a step asks of the frame loop.
enum Flow {
    /// Go on with the next step in this frame.
    Next,
    /// Let a frame pass first.
    Yield,
}

impl App {
    /// Feeds the script's steps for this frame; an error is a failed assertion.
    pub(crate) fn advance_script(&mut self) -> Result<(), ViewError> {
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
        if let Some((size, waited)) = s.resizing {
            if !self.resized(size) {
                if waited >= RESIZE_FRAMES {
                    return Err(ViewError::Assertion {
                        step: s.next,
                        message: format!(
                            "the window did not reach {}x{} within {RESIZE_FRAMES} frames",
                            size.0, size.1
                        ),
                    });
                }
                s.resizing = Some((size, waited + 1));
                return Ok(());
            }
            s.resizing = None;
        }
        while let Some(step) = s.steps.get(s.next).cloned() {
            s.next += 1;
            let n = s.next;
            let flow = self
                .step(s, step)
                .map_err(|message| ViewError::Assertion { step: n, message })?;
            if let Flow::Yield = flow {
                return Ok(());
            }
        }
        // The script ran to its end: quit without a prompt.
        if s.wait == 0 && s.release.is_none() {
            self.quit = true;
        }
        Ok(())
    }

    fn step(&mut self, s: &mut ScriptRunner, step: Step) -> Result<Flow, String> {
        match step {
            Step::MouseMove { x, y } => {
                self.input(Input::MouseMove(x, y));
                return Ok(Flow::Next);
            }
            Step::MousePress { button } => self.input(Input::MouseButton(button, true)),
            Step::MouseRelease { button } => self.input(Input::MouseButton(button, false)),
            Step::Click { x, y, button } => {
                self.input(Input::MouseMove(x, y));
                self.input(Input::MouseButton(button, true));
                s.release = Some(button);
            }
            Step::MoveToWidget { widget, dx, dy } => {
                let c = self.widget(&widget)?;
                self.input(Input::MouseMove(c.x + dx, c.y + dy));
                return Ok(Flow::Next);
            }
            Step::ClickWidget { widget, button } => {
                let c = self.widget(&widget)?;
                self.input(Input::MouseMove(c.x, c.y));
                self.input(Input::MouseButton(button, true));
                s.release = Some(button);
            }
            Step::Key { key, ctrl, shift } => self.key(&key, ctrl, shift)?,
            Step::KeyDown { key } => self.hold(&key, true)?,
            Step::KeyUp { key } => self.hold(&key, false)?,
            Step::Text { text } => self.input(Input::Text(text)),
            Step::Scroll { delta } => self.input(Input::Scroll(delta)),
            Step::Resize { width, height } => {
                self.resize_to = Some((width, height));
                s.resizing = Some(((width, height), 0));
            }
            Step::DropFile { path } => self.input(Input::DropFile(path)),
            Step::Edit { edit } => {
                let scene = &self.doc.scene;
                let e = edit
                    .try_map_nodes(|r| scene.resolve_node(&r))
                    .map_err(|e| e.to_string())?;
                self.doc.pending.push(e);
                // Applied, rendered and presented by this frame: a screenshot step right
                // after it shows the frame that applied it.
                return Ok(Flow::Next);
            }
            Step::WaitFrames { frames } => s.wait = frames.saturating_sub(1),
            Step::SetVariant { variant } => {
                self.doc.set_variant(variant);
                if let Some(e) = &self.doc.last_error {
                    return Err(e.clone());
                }
            }
            Step::WaitUntilSelected { node, max_frames } => {
                let want = self.resolve(&node)?;
                let done = self.doc.selection == Some(want);
                return wait_until(s, done, max_frames, || {
                    format!(
                        "node {want} was not selected within {max_frames} frames (selection: {:?})",
                        self.doc.selection
                    )
                });
            }
            Step::WaitSpp { spp, max_frames } => {
                let done = self.view.spp >= spp;
                return wait_until(s, done, max_frames, || {
                    format!(
                        "path tracing reached {} spp, not {spp}, within {max_frames} frames",
                        self.view.spp
                    )
                });
            }
            Step::Screenshot { path } => self.capture = Some(path),
            Step::SaveAs { path } => {
                self.doc.last_error = None;
                self.save_as(path);
                if let Some(e) = &self.doc.last_error {
                    return Err(e.clone());
                }
            }
            Step::RenderSettings {
                mode,
                environment,
                tone_mapper,
                exposure,
                spp,
                bounces,
                shadow_map_size,
                aov,
                vsync,
            } => {
                if let Some(v) = vsync {
                    self.ui.vsync = v;
                }
                if let Some(size) = shadow_map_size {
                    self.ui.render.shadow_map_size = size;
                }
                if let Some(m) = mode {
                    let m = parse_mode(&m)?;
                    if let (RenderMode::PathTrace, Some(why)) = (m, &self.ui.pathtrace_unavailable)
                    {
                        return Err(format!("path tracing is unavailable: {why}"));
                    }
                    self.ui.render.mode = m;
                }
                if let Some(e) = environment {
                    self.set_environment(&e)?;
                }
                if let Some(t) = tone_mapper {
                    self.ui.display.tone_mapper = t.parse()?;
                }
                if let Some(x) = exposure {
                    self.ui.display.exposure = x;
                }
                if let Some(n) = spp {
                    self.ui.render.spp_target = n.max(1);
                }
                if let Some(b) = bounces {
                    self.ui.render.bounces = b;
                }
                if let Some(a) = aov {
                    self.ui.render.aov = parse_aov(&a)?;
                }
            }
            Step::Quit => self.quit = true,
            Step::MarkCamera => s.marked_camera = Some(self.view.camera),
            Step::AssertVsync { vsync } => {
                let mode = self.gfx.as_ref().map(|g| g.swapchain.present_mode());
                let fifo = mode == Some(lucent_vk::vk::PresentModeKHR::FIFO);
                if mode.is_none() || fifo != vsync {
                    return Err(format!(
                        "the swapchain presents with {mode:?}, vsync {vsync} expected"
                    ));
                }
            }
            Step::AssertWindowSystem { system } => {
                let found = self
                    .gfx
                    .as_ref()
                    .and_then(|g| crate::gfx::window_system(&g.window));
                if found != Some(system.as_str()) {
                    return Err(format!(
                        "the window is on {}, {system} expected",
                        found.unwrap_or("an unknown window system")
                    ));
                }
            }
            Step::AssertCameraMoved { along } => {
                let marked = s
                    .marked_camera
                    .ok_or("assert_camera_moved needs a mark_camera")?;
                camera_moved(&marked, &self.view.camera, &along)?;
            }
            assertion => {
                self.check(assertion)?;
                return Ok(Flow::Next);
            }
        }
        Ok(Flow::Yield)
    }

    /// A key going down or up alone (no release follows).
    fn hold(&mut self, key: &str, pressed: bool) -> Result<(), String> {
        let key = script::key(key).ok_or_else(|| format!("unknown key {key:?}"))?;
        self.input(Input::Key { key, pressed });
        Ok(())
    }

    fn key(&mut self, key: &str, ctrl: bool, shift: bool) -> Result<(), String> {
        let k = script::key(key).ok_or_else(|| format!("unknown key {key:?}"))?;
        let mods = Modifiers {
            ctrl,
            command: ctrl,
            shift,
            ..Modifiers::NONE
        };
        self.input(Input::Modifiers(mods));
        for pressed in [true, false] {
            self.input(Input::Key { key: k, pressed });
        }
        self.input(Input::Modifiers(Modifiers::NONE));
        Ok(())
    }

    fn set_environment(&mut self, name: &str) -> Result<(), String> {
        let builtin = match name {
            "sky" => Some(EnvChoice::Sky),
            "white" => Some(EnvChoice::White),
            "black" => Some(EnvChoice::Black),
            _ => None,
        };
        match builtin {
            Some(choice) => {
                self.ui.render.set_builtin(choice);
                Ok(())
            }
            None => self.load_environment(std::path::Path::new(name)),
        }
    }

    fn check(&mut self, assertion: Step) -> Result<(), String> {
        match assertion {
            Step::AssertSelection { node } => {
                let want = node.as_ref().map(|r| self.resolve(r)).transpose()?;
                if self.doc.selection != want {
                    return Err(format!(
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
                let i = self.resolve(&node)?;
                let trs = self.doc.trs(i).ok_or(format!("node {i} has no TRS"))?;
                let checks = [
                    (
                        "translation",
                        translation.map(|v| v.to_vec()),
                        &trs.translation[..],
                    ),
                    ("rotation", rotation.map(|v| v.to_vec()), &trs.rotation[..]),
                    ("scale", scale.map(|v| v.to_vec()), &trs.scale[..]),
                ];
                for (what, want, have) in checks {
                    let Some(want) = want else { continue };
                    if !want
                        .iter()
                        .zip(have)
                        .all(|(a, b)| (a - b).abs() <= tolerance)
                    {
                        return Err(format!("node {i} {what} is {have:?}, expected {want:?}"));
                    }
                }
            }
            Step::AssertParent { node, parent } => {
                let i = self.resolve(&node)?;
                let want = parent.as_ref().map(|p| self.resolve(p)).transpose()?;
                let have = self.doc.scene.node_parent(i);
                if have != want {
                    return Err(format!("node {i}'s parent is {have:?}, expected {want:?}"));
                }
            }
            Step::AssertNodeCount { count } => {
                let have = self.doc.scene.model().doc.nodes.len();
                if have != count {
                    return Err(format!("the document holds {have} nodes, expected {count}"));
                }
            }
            Step::AssertHistory { len } => {
                let have = self.doc.scene.history().len();
                if have != len {
                    return Err(format!("history holds {have} edits, expected {len}"));
                }
            }
            Step::AssertDirty { dirty } => {
                if self.doc.dirty() != dirty {
                    return Err(format!("document dirty is {}, expected {dirty}", !dirty));
                }
            }
            Step::AssertLastSync {
                render_node_entries,
            } => {
                let last = self.view.last_upload.as_ref();
                let have = last.map_or(0, |r| r.render_node_entries);
                if have != render_node_entries {
                    return Err(format!(
                        "the last sync wrote {have} render-node entries, expected {render_node_entries} ({last:?})"
                    ));
                }
            }
            Step::AssertSpp { spp } => {
                if self.view.spp != spp {
                    return Err(format!("{} spp accumulated, expected {spp}", self.view.spp));
                }
            }
            Step::AssertFpsReported => {
                let fps = self.ui.status.fps;
                if !(fps.is_finite() && fps > 0.0) {
                    return Err(format!("the status bar shows {fps} fps"));
                }
            }
            Step::AssertRenderMode { mode } => {
                let want = parse_mode(&mode)?;
                if self.ui.render.mode != want {
                    return Err(format!(
                        "the viewport renders with {:?}, expected {want:?}",
                        self.ui.render.mode
                    ));
                }
            }
            other => return Err(format!("{other:?} is not an assertion")),
        }
        Ok(())
    }

    /// Whether the window has `size` (logical pixels) and the viewport on screen was
    /// rendered for it.
    fn resized(&self, size: (u32, u32)) -> bool {
        let Some(g) = &self.gfx else { return false };
        let ppp = g.window.scale_factor();
        let inner = g.window.inner_size().to_logical::<f64>(ppp);
        let window = (inner.width.round() as u32, inner.height.round() as u32);
        let r = self.view.rect;
        let viewport = (
            ((r.width() * ppp as f32).round() as u32).max(1),
            ((r.height() * ppp as f32).round() as u32).max(1),
        );
        let screen = self.egui.viewport_rect();
        let laid_out = (
            screen.width().round() as u32,
            screen.height().round() as u32,
        );
        window == size && laid_out == size && self.view.size == viewport && !self.view.needs_render
    }

    /// The centre of a widget the last frame laid out.
    fn widget(&self, name: &str) -> Result<egui::Pos2, String> {
        self.ui
            .widgets
            .get(name)
            .map(|r| r.center())
            .ok_or_else(|| {
                let mut known: Vec<_> = self.ui.widgets.keys().cloned().collect();
                known.sort();
                format!(
                    "no widget {name:?} on screen (there are: {})",
                    known.join(", ")
                )
            })
    }

    fn resolve(&self, r: &NodeRef) -> Result<usize, String> {
        self.doc.scene.resolve_node(r).map_err(|e| e.to_string())
    }
}

/// One frame of a `wait_until_*` step: done goes on, else the step runs again next frame
/// until `max_frames` have passed.
fn wait_until(
    s: &mut ScriptRunner,
    done: bool,
    max_frames: u32,
    why: impl FnOnce() -> String,
) -> Result<Flow, String> {
    if done {
        s.tries = 0;
        return Ok(Flow::Next);
    }
    s.tries += 1;
    if s.tries > max_frames {
        return Err(why());
    }
    s.next -= 1;
    Ok(Flow::Yield)
}

fn parse_mode(name: &str) -> Result<RenderMode, String> {
    match name {
        "raster" => Ok(RenderMode::Raster),
        "path_trace" | "pathtrace" => Ok(RenderMode::PathTrace),
        other => Err(format!(
            "unknown render mode {other:?} (raster, path_trace)"
        )),
    }
}

fn parse_aov(name: &str) -> Result<AovView, String> {
    AovView::ALL
        .into_iter()
        .find(|a| a.label().eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            format!("unknown AOV view {name:?} (beauty, id, material, normal, albedo, depth)")
        })
}

/// Whether the eye moved from `marked`'s along its axis `along` (see `Step::AssertCameraMoved`).
fn camera_moved(
    marked: &crate::camera::OrbitCamera,
    now: &crate::camera::OrbitCamera,
    along: &str,
) -> Result<(), String> {
    let [right, up, forward] = marked.axes();
    let moved = now.eye() - marked.eye();
    // Float error grows with the eye's distance from the origin as well as the target's.
    let still = 1e-5 * (marked.distance + marked.eye().length());
    let axis = match along {
        "none" if moved.length() <= still => return Ok(()),
        "none" => return Err(format!("the eye moved by {moved}")),
        "forward" => forward,
        "back" => -forward,
        "right" => right,
        "left" => -right,
        "up" => up,
        "down" => -up,
        other => return Err(format!("unknown camera axis {other:?}")),
    };
    if moved.length() > still && moved.dot(axis) >= 0.9 * moved.length() {
        Ok(())
    } else {
        Err(format!(
            "the eye moved by {moved}, not along {along} ({axis})"
        ))
    }
}
