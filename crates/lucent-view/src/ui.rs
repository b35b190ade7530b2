//! The egui panels: scene tree, inspector, render settings, status bar.

use glam::{EulerRot, Quat};
use lucent_scene::editor::Edit;
use lucent_scene::flatten::Trs;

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
    /// The file field of the scene panel.
    pub file_path: String,
    /// Open was pressed with this file (the app opens it after the UI pass).
    pub open_request: Option<std::path::PathBuf>,
    /// The transform gizmo's mode, space, snapping and drag.
    pub gizmo: crate::gizmo::Gizmo,
    /// Where the last frame put the widgets scripts address by name (`tree/Body`,
    /// `menu/Delete`, `inspector/translation/x`).
    pub widgets: std::collections::HashMap<String, egui::Rect>,
    /// Counts drags of inspector fields: the key of the live edit (one undo step per drag).
    pub field_drags: u64,
    /// The file dialog (Open…, Save as…, the environment's file).
    pub dialogs: crate::file_dialog::Dialogs,
    /// The colour picker whose changes are the live edit (see `colour_field`).
    pub colour_picking: Option<egui::Id>,
    /// The inspector asked to look through a scene camera (the app moves the viewport's).
    pub view_through: Option<crate::camera::OrbitCamera>,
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
            file_path: String::new(),
            open_request: None,
            gizmo: crate::gizmo::Gizmo::new(),
            widgets: Default::default(),
            field_drags: 0,
            colour_picking: None,
            dialogs: Default::default(),
            view_through: None,
        }
    }
}

/// Draws the side panels and the status bar; the central panel (viewport) is left to the
/// caller. Returns whether the user chose to quit from the prompt (`Some(save_first)`).
pub(crate) fn panels(root: &mut egui::Ui, doc: &mut Document, state: &mut UiState) -> Option<bool> {
    let ctx = root.ctx().clone();
    state.widgets.clear();
    // A picker closed while its button was not drawn (selection changed) ends its visit too.
    if let Some(id) = state.colour_picking {
        if !egui::Popup::is_id_open(&ctx, id) {
            state.colour_picking = None;
        }
    }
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
            crate::file_panel::show(ui, doc, state);
            crate::tree::show(ui, doc, state);
        });
    egui::Panel::right("inspector")
        .resizable(false)
        .exact_size(INSPECTOR_WIDTH)
        .show(root, |ui| {
            // Scrolls both ways: content wider than the panel must never widen it (a panel
            // that outgrows its size moves its edge into the viewport).
            ui.spacing_mut().slider_width = 110.0;
            egui::ScrollArea::both()
                .auto_shrink([false, false])
                .show(ui, |ui| {
                    crate::render_panel::show(ui, state);
                    crate::variant_panel::show(ui, doc);
                    ui.separator();
                    ui.heading("Inspector");
                    gizmo_settings(ui, &mut state.gizmo);
                    inspector(ui, doc, state);
                    ui.separator();
                    crate::history_panel::show(ui, doc);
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

fn inspector(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState) {
    let Some(node) = doc.selection else {
        ui.label("Nothing selected (click a node in the viewport or the tree).");
        return;
    };
    ui.label(format!("Node {node}: {}", doc.node_name(node)));
    if let Some(trs) = doc.trs(node) {
        trs_fields(ui, doc, state, node, &trs);
    }
    if let Some(camera) = crate::node_panel::show(ui, doc, state, node) {
        state.view_through = Some(camera);
    }
    mesh_summary(ui, doc, node);
    for material in node_materials(doc, node) {
        crate::material_panel::show(ui, doc, state, material);
    }
}

/// The materials the node's primitives use, each once, in primitive order.
fn node_materials(doc: &Document, node: usize) -> Vec<usize> {
    let d = &doc.scene.model().doc;
    let mut out = Vec::new();
    let mesh = d.nodes.get(node).and_then(|n| n.mesh);
    for p in mesh
        .and_then(|m| d.meshes.get(m.value()))
        .map_or(&[][..], |m| &m.primitives)
    {
        if let Some(i) = p.material.map(|m| m.value()) {
            if !out.contains(&i) {
                out.push(i);
            }
        }
    }
    out
}

/// Translation, rotation (XYZ Euler degrees) and scale fields. Dragging a field edits live,
/// one undo step per drag; typing a value is one edit.
fn trs_fields(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState, node: usize, trs: &Trs) {
    let q = Quat::from_array(trs.rotation);
    let (ex, ey, ez) = q.to_euler(EulerRot::XYZ);
    let mut rows = [
        ("translation", trs.translation, 0.01),
        (
            "rotation",
            [ex.to_degrees(), ey.to_degrees(), ez.to_degrees()],
            0.5,
        ),
        ("scale", trs.scale, 0.01),
    ];
    let mut changed = [false; 3];
    let mut drag = crate::material_panel::Drag::default();
    egui::Grid::new("trs").num_columns(4).show(ui, |ui| {
        for (row, (what, values, speed)) in rows.iter_mut().enumerate() {
            ui.label(*what);
            for (v, axis) in values.iter_mut().zip(["x", "y", "z"]) {
                let r = ui.add(egui::DragValue::new(v).speed(*speed));
                state
                    .widgets
                    .insert(format!("inspector/{what}/{axis}"), r.rect);
                changed[row] |= r.changed();
                drag.note(&r);
            }
            ui.end_row();
        }
    });
    if !changed.iter().any(|c| *c) {
        return;
    }
    let [(_, t, _), (_, e, _), (_, s, _)] = rows;
    let rotation = changed[1].then(|| {
        let r = e.map(f32::to_radians);
        Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]).to_array()
    });
    let edit = Edit::SetTrs {
        node,
        translation: changed[0].then_some(t),
        rotation,
        scale: changed[2].then_some(s),
    };
    state.queue(doc, edit, drag);
}

fn mesh_summary(ui: &mut egui::Ui, doc: &Document, node: usize) {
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

fn gizmo_settings(ui: &mut egui::Ui, g: &mut crate::gizmo::Gizmo) {
    use crate::gizmo::{GizmoMode, GizmoSpace};
    ui.horizontal(|ui| {
        ui.selectable_value(&mut g.mode, GizmoMode::Translate, "Move (W)");
        ui.selectable_value(&mut g.mode, GizmoMode::Rotate, "Rotate (E)");
        ui.selectable_value(&mut g.mode, GizmoMode::Scale, "Scale (R)");
    });
    ui.horizontal(|ui| {
        ui.selectable_value(&mut g.space, GizmoSpace::World, "World");
        ui.selectable_value(&mut g.space, GizmoSpace::Local, "Local");
        ui.checkbox(&mut g.snap, "Snap");
    });
}

/// A patch value for a property glTF leaves out to mean "infinite" (a camera's `zfar`, a
/// light's `range`, a volume's `attenuationDistance`), edited as a number where 0 stands
/// for that: a positive value, else `null`, which removes the property.
pub(crate) fn positive_or_absent(v: f32) -> serde_json::Value {
    if v > 0.0 {
        serde_json::json!(lucent_scene::doc::number::f64_of(v))
    } else {
        serde_json::Value::Null
    }
}
