//! The inspector's material section: the factors both renderers read (base colour, metallic,
//! roughness, emissive, alpha cutoff, double-sided, normal scale and occlusion strength, and
//! the material extensions' factors: `material_extensions`) as fields, every texture slot
//! listed. A change is a `SetMaterial` merge patch; dragging a slider edits live, one undo step per drag
//! (and per visit to a colour picker).

use lucent_scene::doc::number::f64_of;
use lucent_scene::doc::Material;
use lucent_scene::editor::Edit;
use serde_json::{json, Value};

use crate::colour_field::{colour_field, Colour};
use crate::editor::Document;
use crate::ui::UiState;

/// Material `index`'s fields.
pub(crate) fn show(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState, index: usize) {
    let Some(m) = doc.scene.model().doc.materials.get(index).cloned() else {
        return;
    };
    let title = format!(
        "Material {index}: {}",
        m.name.as_deref().unwrap_or("unnamed")
    );
    egui::CollapsingHeader::new(title)
        .id_salt(("material", index))
        .default_open(true)
        .show(ui, |ui| {
            if let Some((patch, drag)) = fields(ui, state, index, &m) {
                let edit = Edit::SetMaterial {
                    material: index,
                    patch,
                };
                state.queue(doc, edit, drag);
            }
            if let Some((patch, drag)) = crate::material_extensions::fields(ui, state, index, &m) {
                let edit = Edit::SetMaterial {
                    material: index,
                    patch: json!({ "extensions": patch }),
                };
                state.queue(doc, edit, drag);
            }
            textures(ui, &m);
        });
}

/// The fields (widgets `inspector/material/<index>/<key>` for scripts, `key` the glTF
/// property's name); returns the patch of what changed and whether it came from a drag.
fn fields(
    ui: &mut egui::Ui,
    state: &mut UiState,
    index: usize,
    m: &Material,
) -> Option<(Value, Drag)> {
    let widget = |key: &str| format!("inspector/material/{index}/{key}");
    let pbr = m.pbr();
    let mut base = pbr.base_color_factor().map(|v| v as f32);
    let mut metallic = pbr.metallic_factor() as f32;
    let mut roughness = pbr.roughness_factor() as f32;
    let mut emissive = m.emissive_factor().map(|v| v as f32);
    let mut cutoff = m.alpha_cutoff() as f32;
    let mut double_sided = m.double_sided();
    let mut drag = Drag::default();
    let mut patch = serde_json::Map::new();
    let mut pbr_patch = serde_json::Map::new();
    egui::Grid::new("material").num_columns(2).show(ui, |ui| {
        ui.label("Base colour");
        let (changed, d) = colour_field(
            ui,
            state,
            &widget("baseColorFactor"),
            Colour::Rgba(&mut base),
        );
        drag.merge(d);
        if changed {
            pbr_patch.insert("baseColorFactor".into(), json!(floats(&base)));
        }
        ui.end_row();
        for (name, key, v) in [
            ("Metallic", "metallicFactor", &mut metallic),
            ("Roughness", "roughnessFactor", &mut roughness),
        ] {
            ui.label(name);
            let r = ui.add(egui::Slider::new(v, 0.0..=1.0));
            state.widgets.insert(widget(key), r.rect);
            drag.note(&r);
            if r.changed() {
                pbr_patch.insert(key.into(), json!(f64_of(*v)));
            }
            ui.end_row();
        }
        if !pbr_patch.is_empty() {
            patch.insert("pbrMetallicRoughness".into(), Value::Object(pbr_patch));
        }
        ui.label("Emissive");
        let (changed, d) = colour_field(
            ui,
            state,
            &widget("emissiveFactor"),
            Colour::Rgb(&mut emissive),
        );
        drag.merge(d);
        if changed {
            patch.insert("emissiveFactor".into(), json!(floats(&emissive)));
        }
        ui.end_row();
        ui.label(format!("Alpha ({:?})", m.alpha_mode()));
        let r = ui
            .add(egui::Slider::new(&mut cutoff, 0.0..=1.0))
            .on_hover_text("alpha cutoff (used in MASK mode)");
        drag.note(&r);
        if r.changed() {
            patch.insert("alphaCutoff".into(), json!(f64_of(cutoff)));
        }
        ui.end_row();
        ui.label("Double-sided");
        if ui.checkbox(&mut double_sided, "").changed() {
            patch.insert("doubleSided".into(), json!(double_sided));
        }
        ui.end_row();
        // The texture strengths, where the texture is there.
        for (label, slot, key, info) in [
            ("Normal scale", "normalTexture", "scale", &m.normal_texture),
            (
                "Occlusion",
                "occlusionTexture",
                "strength",
                &m.occlusion_texture,
            ),
        ] {
            let Some(info) = info else { continue };
            let mut v = if key == "scale" {
                info.scale()
            } else {
                info.strength()
            } as f32;
            ui.label(label);
            let range = if key == "scale" {
                -10.0..=10.0
            } else {
                0.0..=1.0
            };
            let r = ui.add(egui::Slider::new(&mut v, range));
            state
                .widgets
                .insert(widget(&format!("{slot}/{key}")), r.rect);
            drag.note(&r);
            if r.changed() {
                patch.insert(slot.into(), json!({ key: f64_of(v) }));
            }
            ui.end_row();
        }
    });
    (!patch.is_empty()).then(|| (Value::Object(patch), drag))
}

fn floats(v: &[f32]) -> Vec<f64> {
    v.iter().map(|x| f64_of(*x)).collect()
}

/// Every texture slot the material fills, the extensions' too.
fn textures(ui: &mut egui::Ui, m: &Material) {
    for (slot, t) in lucent_scene::extensions::material_textures(m) {
        ui.small(format!(
            "{slot}: texture {} (uv {})",
            t.index.value(),
            t.tex_coord()
        ));
    }
}

/// Whether a change came from dragging a widget, and whether that drag started this frame.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Drag {
    pub dragging: bool,
    pub started: bool,
}

impl Drag {
    pub fn note(&mut self, r: &egui::Response) {
        self.dragging |= r.dragged();
        self.started |= r.drag_started();
    }

    pub fn merge(&mut self, other: Drag) {
        self.dragging |= other.dragging;
        self.started |= other.started;
    }
}

impl UiState {
    /// Queues an edit from a field: live while the field is dragged (one undo step per
    /// drag), a plain edit otherwise.
    pub(crate) fn queue(&mut self, doc: &mut Document, edit: Edit, drag: Drag) {
        if drag.dragging {
            self.field_drags += u64::from(drag.started);
            // Field drags are told apart from gizmo drags by the top bit.
            doc.pending_live = Some((self.field_drags | 1 << 63, edit));
        } else {
            doc.pending.push(edit);
        }
    }
}
