//! One frame: the egui pass (panels, the viewport's input), then the queued edits, the sync
//! and the viewport render, then presentation — the viewport image drawn by the display pass
//! straight from GPU memory, the UI on top.

use lucent_vk::{vk, FrameOutcome};

use crate::display::Highlight;
use crate::error::ViewError;
use crate::ui;
use crate::window::App;

/// Clear colour behind everything (visible only before the first viewport frame).
const BACKGROUND: [f32; 4] = [0.1, 0.1, 0.1, 1.0];

impl App {
    /// Runs the UI, applies what it queued and renders the viewport. None: no window yet.
    pub(crate) fn run_ui(&mut self) -> Result<Option<(egui::FullOutput, f32)>, ViewError> {
        let Some(g) = &self.gfx else { return Ok(None) };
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
        let mut click = None;
        let mut picked = None;
        let output = egui_ctx.run_ui(raw, |root| {
            let ctx = root.ctx().clone();
            self.shortcuts(&ctx);
            if let Some(save_first) = ui::panels(root, &mut self.doc, &mut self.ui) {
                if save_first {
                    self.save();
                }
                self.quit = true;
            }
            egui::CentralPanel::default()
                .frame(egui::Frame::NONE)
                .show(root, |ui| click = self.viewport_ui(ui, ppp));
            picked = self.ui.dialogs.update(&ctx);
        });
        if let Some(camera) = self.ui.view_through.take() {
            self.view.camera = camera;
            self.view.needs_render = true;
        }
        if let Some(picked) = picked {
            self.file_picked(picked);
        }
        if let Some(path) = self.ui.open_request.take() {
            self.open(path);
        }
        if let Some(path) = self.ui.env_request.take() {
            if let Err(e) = self.load_environment(&path) {
                self.doc.last_error = Some(e);
            }
        }
        // The click picks from the frame on screen, before this frame's edits change ids.
        if let Some(px) = click {
            self.pick(px)?;
        }
        self.hover()?;
        let edit_start = std::time::Instant::now();
        if self.doc.apply_pending() {
            self.view.needs_render = true;
        }
        self.edit_time = edit_start.elapsed();
        self.render_viewport(ppp)?;
        Ok(Some((output, ppp)))
    }

    /// The viewport's area: camera input and clicks (returned in physical pixels from the
    /// viewport's corner). The image itself is drawn under the UI by the display pass; an AOV
    /// view is an egui image.
    fn viewport_ui(&mut self, ui: &mut egui::Ui, ppp: f32) -> Option<(u32, u32)> {
        let (rect, resp) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        self.view.rect = rect;
        let vp = crate::viewproj::ViewProj::new(&self.view.camera, rect);
        self.ui.gizmo.ui(ui, &resp, &vp, &mut self.doc);
        let d = resp.drag_delta();
        // Fly mode: the right button went down in the viewport and is held.
        let flying = resp.is_pointer_button_down_on() && ui.input(|i| i.pointer.secondary_down());
        if d != egui::Vec2::ZERO && !self.ui.gizmo.dragging() {
            if resp.dragged_by(egui::PointerButton::Secondary) {
                self.view.camera.look(d.x, d.y);
            } else if resp.dragged_by(egui::PointerButton::Primary)
                && !ui.input(|i| i.modifiers.shift)
            {
                self.view.camera.orbit(d.x, d.y);
            } else {
                self.view.camera.pan(d.x, d.y, rect.height());
            }
            self.view.needs_render = true;
        }
        if flying && self.fly_keys(ui) {
            self.view.needs_render = true;
        }
        let moved = ui.input(|i| i.pointer.delta() != egui::Vec2::ZERO);
        let pointer = resp.hover_pos().filter(|_| !self.ui.gizmo.dragging());
        match pointer {
            Some(p) if moved => self.view.hover_at = Some(to_pixel(p - rect.min, ppp)),
            Some(_) => {}
            None => self.view.hovered = None,
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.view.camera.zoom(scroll / 50.0);
                self.view.needs_render = true;
            }
        }
        if self.ui.gizmo.hovered() {
            return None;
        }
        let pos = resp.interact_pointer_pos().filter(|_| resp.clicked())?;
        Some(to_pixel(pos - rect.min, ppp))
    }

    /// While the right button is held in the viewport (fly mode, as in most editors): W/S move
    /// forward and back, A/D left and right, Q/E down and up, a target distance per second
    /// (four with Shift). Returns whether the camera moved.
    fn fly_keys(&mut self, ui: &egui::Ui) -> bool {
        use egui::Key;
        let (axes, dt, fast) = ui.input(|i| {
            let axis = |plus: Key, minus: Key| {
                f32::from(u8::from(i.key_down(plus))) - f32::from(u8::from(i.key_down(minus)))
            };
            let axes = glam::Vec3::new(
                axis(Key::D, Key::A),
                axis(Key::E, Key::Q),
                axis(Key::W, Key::S),
            );
            (axes, i.stable_dt.min(0.1), i.modifiers.shift)
        });
        if axes == glam::Vec3::ZERO {
            return false;
        }
        let speed = if fast { 4.0 } else { 1.0 };
        self.view.camera.fly(axes * speed * dt);
        // Held keys send no events: ask for the next frame, so the flight is smooth.
        ui.ctx().request_repaint();
        true
    }

    /// The node under the pointer, read from the ids on screen when the pointer moved.
    fn hover(&mut self) -> Result<(), ViewError> {
        let Some(px) = self.view.hover_at.take() else {
            return Ok(());
        };
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_ref()) else {
            return Ok(());
        };
        self.view.hovered = self.view.pick(ctx, g, &self.doc, &self.ui.render, px)?;
        Ok(())
    }

    /// What the display pass outlines (the selection) and brightens (the hovered node).
    fn highlight(&self) -> Highlight {
        let range = |node: Option<usize>| {
            let r = self.doc.scene.registry().render_nodes_for_node(node?);
            (!r.is_empty()).then_some((r.start as u32, r.end as u32))
        };
        Highlight {
            selected: range(self.doc.selection),
            hovered: range(self.view.hovered),
        }
    }

    fn pick(&mut self, px: (u32, u32)) -> Result<(), ViewError> {
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_ref()) else {
            return Ok(());
        };
        self.doc.selection = self.view.pick(ctx, g, &self.doc, &self.ui.render, px)?;
        Ok(())
    }

    fn render_viewport(&mut self, ppp: f32) -> Result<(), ViewError> {
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_mut()) else {
            return Ok(());
        };
        let r = self.view.rect;
        if !r.is_positive() {
            return Ok(());
        }
        let size = (
            ((r.width() * ppp).round() as u32).max(1),
            ((r.height() * ppp).round() as u32).max(1),
        );
        let synced = self
            .view
            .update(ctx, g, &mut self.doc, &self.ui.render, size)?;
        if let Some(s) = synced {
            self.ui.status.sync = s;
        }
        self.ui.status.spp = self.view.spp;
        Ok(())
    }

    /// Draws the display pass and the UI into the next swapchain image and presents it (and
    /// writes the screenshot a script asked for).
    pub(crate) fn present(
        &mut self,
        mut output: egui::FullOutput,
        ppp: f32,
    ) -> Result<(), ViewError> {
        // Taken out of the delta at once: egui asserts that a delta is never dropped with
        // entries, and an early return below must not turn into that panic.
        let set: Vec<_> = output.textures_delta.set.drain().collect();
        let free: Vec<_> = output.textures_delta.free.drain().collect();
        let highlight = self.highlight();
        let (Some(ctx), Some(g)) = (self.ctx.as_ref(), self.gfx.as_mut()) else {
            return Ok(());
        };
        let Some(renderer) = g.renderer.as_mut() else {
            return Ok(());
        };
        g.swapchain.set_vsync(self.ui.vsync);
        g.swapchain.wait_frame(ctx)?;
        let pool = g.swapchain.upload_pool();
        for (id, deltas) in &set {
            for delta in deltas {
                ctx.with_queue(|q| renderer.set_texture(q, pool, *id, delta))?;
            }
        }
        let primitives = self.egui.tessellate(output.shapes, ppp);
        let display = &g.display;
        let shown = self.view.rect;
        let mapping = (self.ui.display.tone_mapper, self.ui.display.exposure);
        let mut draw_error = None;
        let (outcome, capture) = g.swapchain.draw_frame(
            ctx,
            BACKGROUND,
            self.capture.is_some(),
            |cmd: vk::CommandBuffer, extent| {
                let rect = physical_rect(shown, ppp, extent);
                display.cmd_draw(ctx, cmd, rect, mapping, highlight);
                if let Err(e) = renderer.cmd_draw(cmd, extent, ppp, &primitives) {
                    draw_error = Some(e);
                }
            },
        )?;
        if let Some(e) = draw_error {
            return Err(e.into());
        }
        if !free.is_empty() {
            g.swapchain.wait_frame(ctx)?;
            for id in &free {
                renderer.free_texture(*id)?;
            }
        }
        if outcome != FrameOutcome::Presented {
            // A skipped frame takes no screenshot: the script tries again next frame.
            if self.capture.take().is_some() {
                if let Some(s) = &mut self.script {
                    s.retry_last();
                }
            }
            return Ok(());
        }
        if let Some(fps) = self.clock.tick() {
            self.ui.status.fps = fps;
            tracing::info!(fps, "frame rate");
        }
        if !self.ready && self.view.shown.is_some() {
            self.ready = true;
            g.window
                .set_title(&format!("Lucent — {} [ready]", self.options.label));
        }
        match (self.capture.take(), capture) {
            (Some(path), Some(c)) => save_capture(&path, c),
            _ => Ok(()),
        }
    }
}

/// An offset from the viewport's corner (logical pixels) as a physical pixel.
fn to_pixel(rel: egui::Vec2, ppp: f32) -> (u32, u32) {
    let p = rel * ppp;
    (p.x.max(0.0).floor() as u32, p.y.max(0.0).floor() as u32)
}

/// `rect` (logical pixels) in physical pixels, inside `extent`.
fn physical_rect(rect: egui::Rect, ppp: f32, extent: vk::Extent2D) -> vk::Rect2D {
    let x0 = (rect.min.x * ppp).round().clamp(0.0, extent.width as f32);
    let y0 = (rect.min.y * ppp).round().clamp(0.0, extent.height as f32);
    let x1 = (rect.max.x * ppp).round().clamp(x0, extent.width as f32);
    let y1 = (rect.max.y * ppp).round().clamp(y0, extent.height as f32);
    vk::Rect2D {
        offset: vk::Offset2D {
            x: x0 as i32,
            y: y0 as i32,
        },
        extent: vk::Extent2D {
            width: (x1 - x0) as u32,
            height: (y1 - y0) as u32,
        },
    }
}

fn save_capture(path: &std::path::Path, c: lucent_vk::Capture) -> Result<(), ViewError> {
    let io = |message: String| ViewError::Io {
        path: path.to_owned(),
        message,
    };
    let img = image::RgbaImage::from_raw(c.width, c.height, c.rgba)
        .ok_or_else(|| io("capture size mismatch".into()))?;
    img.save(path).map_err(|e| io(e.to_string()))
}
