//! The egui panels: scene tree, inspector, render settings, status bar.

use glam::{EulerRot, Quat};
use lucent_scene::editor::Edit;

use crate::editor::Document;
use crate::settings::{DisplaySettings, RenderSettings};

/// Width of the scene-tree panel (logical pixels); the viewport starts right of it.
pub const TREE_WIDTH: f32 = 220.0;
/// Width of the inspector panel on the right.
pub const INSPECTOR_WIDTH: f32 = 280.0;
/// Height of the status bar at the bottom.
pub const STATUS_HEIGHT: f32 = 24.0;

/// What the status bar shows.
#[derive(Debug, Clone, Default)]
pub(crate) struct Status {
    pub fps: f32,
    /// Path tracing: samples per pixel accumulated so far.
    pub spp: u32,
    pub device: String,
    pub sync: String,
    pub message: String,
}

/// UI state that is not part of the document.
pub(crate) struct UiState {
    pub render: RenderSettings,
    pub display: DisplaySettings,
    /// Why path tracing is off (None: available).
    pub pathtrace_unavailable: Option<String>,
    pub renaming: Option<(usize, String)>,
    pub status: Status,
    pub vsync: bool,
    /// The quit prompt is open.
    pub confirm_quit: bool,
    /// The environment-file field of the render panel.
    pub env_path: String,
    /// The panel asked for this environment file (the app loads it after the UI pass).
    pub env_request: Option<std::path::PathBuf>,
}

impl UiState {
    pub fn new(pathtrace_unavailable: Option<String>, status: Status, vsync: bool) -> UiState {
        UiState {
            render: RenderSettings::default(),
            display: DisplaySettings::default(),
            pathtrace_unavailable,
            renaming: None,
            status,
            vsync,
            confirm_quit: false,
            env_path: String::new(),
            env_request: None,
        }
    }
}

/// Draws the side panels and the status bar; the central panel (viewport) is left to the
/// caller. Returns whether the user chose to quit from the prompt (`Some(save_first)`).
pub(crate) fn panels(root: &mut egui::Ui, doc: &mut Document, state: &mut UiState) -> Option<bool> {
    let ctx = root.ctx().clone();
    egui::Panel::bottom("status")
        .resizable(false)
        .exact_size(STATUS_HEIGHT)
        .show(root, |ui| {
            ui.horizontal(|ui| {
                ui.label(format!("{:.1} fps", state.status.fps));
                ui.separator();
                if state.render.mode == crate::settings::RenderMode::PathTrace {
                    ui.label(format!(
                        "{} / {} spp",
                        state.status.spp, state.render.spp_target
                    ));
                    ui.separator();
                }
                ui.label(format!("{} render nodes", doc.scene.render_nodes().len()));
                ui.separator();
                ui.label(format!("sync: {}", state.status.sync));
                ui.separator();
                ui.label(&state.status.device);
                if doc.dirty() {
                    ui.separator();
                    ui.label("● modified");
                }
                if let Some(e) = &doc.last_error {
                    ui.separator();
                    ui.colored_label(egui::Color32::LIGHT_RED, e);
                } else if !state.status.message.is_empty() {
                    ui.separator();
                    ui.label(&state.status.message);
                }
            });
        });
    egui::Panel::left("tree")
        .resizable(false)
        .exact_size(TREE_WIDTH)
        .show(root, |ui| {
            ui.heading("Scene");
            egui::ScrollArea::vertical().show(ui, |ui| tree(ui, doc, state));
        });
    egui::Panel::right("inspector")
        .resizable(false)
        .exact_size(INSPECTOR_WIDTH)
        .show(root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                crate::render_panel::show(ui, state);
                ui.separator();
                ui.heading("Inspector");
                inspector(ui, doc);
                ui.separator();
                ui.label(format!("History: {} edits", doc.scene.history().len()));
            });
        });
    let mut quit = None;
    if state.confirm_quit {
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .show(&ctx, |ui| {
                ui.label("The document has unsaved changes.");
                ui.horizontal(|ui| {
                    if doc.path.is_some() && ui.button("Save and quit").clicked() {
                        quit = Some(true);
                    }
                    if ui.button("Quit without saving").clicked() {
                        quit = Some(false);
                    }
                    if ui.button("Cancel").clicked() {
                        state.confirm_quit = false;
                    }
                });
            });
    }
    quit
}

fn roots(doc: &Document) -> Vec<usize> {
    let d = &doc.scene.model().doc;
    match doc.scene.scene_index().and_then(|s| d.scenes.get(s)) {
        Some(s) => s.nodes.iter().map(|n| n.value()).collect(),
        None => Vec::new(),
    }
}

fn tree(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState) {
    // Iterative depth-first walk (deep hierarchies must not overflow the stack).
    let mut stack: Vec<(usize, usize)> = roots(doc).into_iter().rev().map(|n| (n, 0)).collect();
    let mut shown = 0usize;
    while let Some((node, depth)) = stack.pop() {
        shown += 1;
        if shown > 5000 {
            ui.label("… (more nodes)");
            break;
        }
        let Some(n) = doc.scene.model().doc.nodes.get(node) else {
            continue;
        };
        for c in n.children.iter().rev() {
            stack.push((c.value(), depth + 1));
        }
        let name = doc.node_name(node);
        let visible = doc.scene.node_visible(node).unwrap_or(true);
        ui.horizontal(|ui| {
            ui.add_space(depth as f32 * 12.0);
            let mut v = visible;
            if ui.checkbox(&mut v, "").on_hover_text("visible").changed() {
                doc.pending.push(Edit::SetVisible { node, visible: v });
            }
            if let Some((rn, text)) = state.renaming.as_mut().filter(|(r, _)| *r == node) {
                let r = ui.text_edit_singleline(text);
                if r.lost_focus() {
                    let name = (!text.is_empty()).then(|| text.clone());
                    doc.pending.push(Edit::Rename { node: *rn, name });
                    state.renaming = None;
                } else {
                    r.request_focus();
                }
                return;
            }
            let selected = doc.selection == Some(node);
            let label = ui.selectable_label(selected, name.as_str());
            if label.clicked() {
                doc.selection = Some(node);
            }
            label.context_menu(|ui| {
                if ui.button("Duplicate").clicked() {
                    doc.pending.push(Edit::Duplicate { node });
                    ui.close();
                }
                if ui.button("Delete").clicked() {
                    doc.pending.push(Edit::Delete { node });
                    ui.close();
                }
                if ui.button("Add empty child").clicked() {
                    doc.pending.push(Edit::AddNode {
                        parent: Some(node),
                        name: Some("Empty".into()),
                    });
                    ui.close();
                }
                if ui.button("Rename").clicked() {
                    state.renaming = Some((node, name.clone()));
                    ui.close();
                }
            });
        });
    }
}

fn inspector(ui: &mut egui::Ui, doc: &mut Document) {
    let Some(node) = doc.selection else {
        ui.label("Nothing selected (click a node in the viewport or the tree).");
        return;
    };
    ui.label(format!("Node {node}: {}", doc.node_name(node)));
    let Some(trs) = doc.trs(node) else {
        return;
    };
    let mut t = trs.translation;
    let q = Quat::from_array(trs.rotation);
    let (ex, ey, ez) = q.to_euler(EulerRot::XYZ);
    let mut e = [ex.to_degrees(), ey.to_degrees(), ez.to_degrees()];
    let mut s = trs.scale;
    let mut changed_t = false;
    let mut changed_r = false;
    let mut changed_s = false;
    egui::Grid::new("trs").num_columns(4).show(ui, |ui| {
        ui.label("Translation");
        for v in &mut t {
            changed_t |= ui.add(egui::DragValue::new(v).speed(0.01)).changed();
        }
        ui.end_row();
        ui.label("Rotation °");
        for v in &mut e {
            changed_r |= ui.add(egui::DragValue::new(v).speed(0.5)).changed();
        }
        ui.end_row();
        ui.label("Scale");
        for v in &mut s {
            changed_s |= ui.add(egui::DragValue::new(v).speed(0.01)).changed();
        }
        ui.end_row();
    });
    if changed_t || changed_r || changed_s {
        let rotation = changed_r.then(|| {
            Quat::from_euler(
                EulerRot::XYZ,
                e[0].to_radians(),
                e[1].to_radians(),
                e[2].to_radians(),
            )
            .to_array()
        });
        doc.pending.push(Edit::SetTrs {
            node,
            translation: changed_t.then_some(t),
            rotation,
            scale: changed_s.then_some(s),
        });
    }
    if let Some(mesh) = doc.scene.model().doc.nodes.get(node).and_then(|n| n.mesh) {
        let d = &doc.scene.model().doc;
        if let Some(m) = d.meshes.get(mesh.value()) {
            ui.label(format!(
                "Mesh {}: {} ({} primitives)",
                mesh.value(),
                m.name.as_deref().unwrap_or("unnamed"),
                m.primitives.len()
            ));
            for (i, p) in m.primitives.iter().enumerate() {
                let mat = p
                    .material
                    .and_then(|mi| d.materials.get(mi.value()).map(|mm| (mi.value(), mm)))
                    .map_or("default material".to_owned(), |(i, mm)| {
                        format!("material {i} {}", mm.name.as_deref().unwrap_or(""))
                    });
                ui.small(format!("  primitive {i}: {mat}"));
            }
        }
    }
}
