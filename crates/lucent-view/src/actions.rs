//! What input does to the app: input events become egui events, shortcuts become editor
//! requests; opening, saving, framing and loading an environment.

use std::path::{Path, PathBuf};

use egui::{Key, KeyboardShortcut, Modifiers};
use glam::Vec3;
use lucent_render::GpuScene;
use lucent_scene::{LoadOptions, Scene};

use crate::camera::OrbitCamera;
use crate::editor::Document;
use crate::file_dialog::Purpose;
use crate::input::{Button, Input};
use crate::window::App;

impl App {
    pub(crate) fn input(&mut self, input: Input) {
        let m = self.modifiers;
        let event = match input {
            Input::MouseMove(x, y) => {
                self.pointer = egui::pos2(x, y);
                egui::Event::PointerMoved(self.pointer)
            }
            Input::MouseButton(b, pressed) => egui::Event::PointerButton {
                pos: self.pointer,
                button: match b {
                    Button::Left => egui::PointerButton::Primary,
                    Button::Right => egui::PointerButton::Secondary,
                    Button::Middle => egui::PointerButton::Middle,
                },
                pressed,
                modifiers: m,
            },
            Input::Scroll(lines) => egui::Event::MouseWheel {
                unit: egui::MouseWheelUnit::Line,
                delta: egui::vec2(0.0, lines),
                phase: egui::TouchPhase::Move,
                modifiers: m,
            },
            Input::Key { key, pressed } => egui::Event::Key {
                key,
                physical_key: None,
                pressed,
                repeat: false,
                modifiers: m,
            },
            Input::Text(t) => egui::Event::Text(t),
            Input::PointerGone => egui::Event::PointerGone,
            Input::Modifiers(m) => {
                self.modifiers = m;
                return;
            }
            Input::Resize(w, h) => {
                if let Some(g) = &mut self.gfx {
                    g.swapchain.resize(w, h);
                }
                return;
            }
            Input::DropFile(p) => {
                self.dropped.push(p);
                return;
            }
            Input::Close => {
                self.request_quit();
                return;
            }
        };
        self.events.push(event);
    }

    pub(crate) fn shortcuts(&mut self, ctx: &egui::Context) {
        if self.ui.dialogs.is_open() {
            // The file dialog has the keyboard (its fields, its own keys); only quitting
            // still works.
            let quit = ctx.input_mut(|i| {
                i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Q))
            });
            if quit {
                self.request_quit();
            }
            return;
        }
        let (redo, undo, save_as, save, open, quit, frame) = ctx.input_mut(|i| {
            let mut take = |m: Modifiers, k: Key| i.consume_shortcut(&KeyboardShortcut::new(m, k));
            // Ctrl+Shift+<key> before Ctrl+<key>: the plain shortcut would match it too.
            let redo = take(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
                || take(Modifiers::COMMAND, Key::Y);
            let undo = take(Modifiers::COMMAND, Key::Z);
            let save_as = take(Modifiers::COMMAND | Modifiers::SHIFT, Key::S);
            let save = take(Modifiers::COMMAND, Key::S);
            let open = take(Modifiers::COMMAND, Key::O);
            let quit = take(Modifiers::COMMAND, Key::Q);
            let frame = i.key_pressed(Key::F) && i.modifiers.is_none();
            (redo, undo, save_as, save, open, quit, frame)
        });
        let current = self.doc.path.as_deref();
        if save_as || (save && current.is_none()) {
            self.ui.dialogs.open(Purpose::SaveAs, current);
        } else if open {
            self.ui.dialogs.open(Purpose::SceneFile, current);
        }
        if redo {
            self.doc.pending_history.push(true);
        }
        if undo {
            self.doc.pending_history.push(false);
        }
        if save && self.doc.path.is_some() {
            self.save();
        }
        if quit {
            self.request_quit();
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        if frame {
            self.frame_selection();
        }
        self.gizmo_keys(ctx);
    }

    /// W / E / R pick the gizmo's mode (as in most editors), unmodified, unless the right
    /// button is held: then W and E fly the camera.
    fn gizmo_keys(&mut self, ctx: &egui::Context) {
        use crate::gizmo::GizmoMode;
        if ctx.input(|i| i.pointer.secondary_down()) {
            return;
        }
        let pressed = |k: Key| ctx.input(|i| i.key_pressed(k) && i.modifiers.is_none());
        for (k, mode) in [
            (Key::W, GizmoMode::Translate),
            (Key::E, GizmoMode::Rotate),
            (Key::R, GizmoMode::Scale),
        ] {
            if pressed(k) {
                self.ui.gizmo.mode = mode;
            }
        }
    }

    /// Replaces the document with the file at `path` (a drop, or Open in the scene panel); a
    /// file that does not load, or a document with unsaved changes, is left as it was and the
    /// status bar says why.
    pub(crate) fn open(&mut self, path: PathBuf) {
        // Never drop unsaved edits silently: the user saves or undoes them first.
        if self.doc.dirty() {
            self.doc.last_error = Some(format!(
                "{} not opened: the document has unsaved changes (save with Ctrl+S, or undo them)",
                path.display()
            ));
            return;
        }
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
        let mut doc = Document::new(scene, Some(path.clone()));
        match GpuScene::new(ctx, &mut doc.scene) {
            Ok(gpu) => {
                g.replace_scene(ctx, gpu);
                let (lo, hi) = bounds_or_unit(&doc.scene);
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

    /// What the file dialog picked: the scene panel's file (Open or Merge it next), an
    /// environment (loaded), or where to save (the document's file from now on).
    pub(crate) fn file_picked(&mut self, (purpose, path): (Purpose, PathBuf)) {
        match purpose {
            Purpose::SceneFile => self.ui.file_path = path.display().to_string(),
            Purpose::Environment => {
                self.ui.env_path = path.display().to_string();
                self.ui.env_request = Some(path);
            }
            Purpose::SaveAs => self.save_as(path),
        }
    }

    pub(crate) fn save(&mut self) {
        let Some(path) = self.doc.path.clone() else {
            self.ui.status.message = "the demo has no file to save to".into();
            return;
        };
        self.write_to(&path);
    }

    /// Saves to `path`; once that worked, the document's file is `path` (Ctrl+S saves there,
    /// the title names it). A failed save leaves the document's file as it was.
    pub(crate) fn save_as(&mut self, path: PathBuf) {
        if !self.write_to(&path) {
            return;
        }
        self.doc.path = Some(path.clone());
        self.options.label = path.display().to_string();
        if let Some(g) = &self.gfx {
            g.window
                .set_title(&format!("Lucent — {}", self.options.label));
        }
    }

    /// Writes the document to `path` through the lossless saver; returns whether it did.
    fn write_to(&mut self, path: &Path) -> bool {
        match lucent_scene::save::save(self.doc.scene.model(), path, &Default::default()) {
            Ok(_) => {
                self.doc.mark_saved();
                self.doc.last_error = None;
                self.ui.status.message = format!("saved {}", path.display());
                true
            }
            Err(e) => {
                self.doc.last_error = Some(format!("save: {e}"));
                false
            }
        }
    }

    /// Points the camera at the selection's bounds (everything without a selection).
    pub(crate) fn frame_selection(&mut self) {
        let scene = &self.doc.scene;
        let bounds = match self.doc.selection {
            Some(node) => node_bounds(scene, node),
            None => scene.world_bounds(),
        };
        if let Some((lo, hi)) = bounds {
            self.view.camera.frame(lo, hi);
            self.view.needs_render = true;
        }
    }

    /// Loads an .hdr / .exr environment through the binary's loader and uses it.
    pub(crate) fn load_environment(&mut self, path: &Path) -> Result<(), String> {
        let loader = self
            .options
            .env_loader
            .as_ref()
            .ok_or("this window cannot load environment files")?;
        let env = loader(path).map_err(|e| format!("{}: {e}", path.display()))?;
        self.ui.render.set_file(path.to_owned(), env);
        Ok(())
    }
}

pub(crate) fn bounds_or_unit(scene: &Scene) -> (Vec3, Vec3) {
    scene
        .world_bounds()
        .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)))
}

/// World bounds of a node's render nodes; a node without geometry gets a unit box at its
/// position.
fn node_bounds(scene: &Scene, node: usize) -> Option<(Vec3, Vec3)> {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for rn in &scene.render_nodes()[scene.registry().render_nodes_for_node(node)] {
        let Some((a, b)) = scene.primitive_bounds(rn.render_prim as usize) else {
            continue;
        };
        let c = rn.world.cols;
        let m = glam::Affine3A::from_cols_array(&[
            c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0], c[2][1], c[2][2],
            c[3][0], c[3][1], c[3][2],
        ]);
        for i in 0..8 {
            let p = Vec3::select(glam::BVec3::new(i & 1 == 0, i & 2 == 0, i & 4 == 0), a, b);
            let w = m.transform_point3(p);
            lo = lo.min(w);
            hi = hi.max(w);
        }
    }
    if lo.x <= hi.x {
        return Some((lo, hi));
    }
    scene.node_world(node).map(|w| {
        let t = Vec3::from(w.translation);
        (t - Vec3::splat(0.5), t + Vec3::splat(0.5))
    })
}
