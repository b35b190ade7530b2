//! The inspector's light and camera sections for the selected node: the light's colour,
//! intensity, range and cone as fields (a change is a `SetLight` merge patch; dragging edits
//! live, one undo step per drag), a perspective camera's field of view, near and far planes
//! the same way (`SetCamera`), and "View through this camera".

use lucent_scene::doc::number::f64_of;
use lucent_scene::editor::Edit;
use lucent_scene::extensions::{self, Light};
use serde_json::{json, Value};

use crate::camera::OrbitCamera;
use crate::colour_field::{colour_field, Colour};
use crate::editor::Document;
use crate::material_panel::Drag;
use crate::ui::{positive_or_absent, UiState};

/// Shows the node's light and camera; returns the viewport camera to switch to when the user
/// asked to look through the node's camera.
/// The button is `inspector/view_through` for scripts.
pub(crate) fn show(
    ui: &mut egui::Ui,
    doc: &mut Document,
    state: &mut UiState,
    node: usize,
) -> Option<OrbitCamera> {
    let d = &doc.scene.model().doc;
    let n = d.nodes.get(node)?;
    if let Some(i) = extensions::node_light(n) {
        match extensions::lights(d).get(i).cloned() {
            Some(l) => {
                if let Some((patch, drag)) = light(ui, state, i, &l) {
                    state.queue(doc, Edit::SetLight { light: i, patch }, drag);
                }
            }
            None => {
                ui.small(format!("light {i}: not defined"));
            }
        }
    }
    let d = &doc.scene.model().doc;
    let n = d.nodes.get(node)?;
    let index = n.camera?.value();
    let cam = d.cameras.get(index)?.clone();
    let name = cam.name.as_deref().unwrap_or("unnamed");
    ui.label(format!("Camera {index}: {name} ({:?})", cam.type_));
    let yfov = cam.perspective.as_ref().map(|p| p.yfov as f32);
    if let Some((patch, drag)) = cam
        .perspective
        .as_ref()
        .and_then(|p| perspective(ui, state, p))
    {
        let patch = json!({ "perspective": patch });
        state.queue(
            doc,
            Edit::SetCamera {
                camera: index,
                patch,
            },
            drag,
        );
    }
    let button = ui.button("View through this camera");
    state
        .widgets
        .insert("inspector/view_through".into(), button.rect);
    if !button.clicked() {
        return None;
    }
    let world = doc.scene.node_world(node)?;
    // Orbit about the scene's centre's distance, so orbiting afterwards feels natural.
    let (lo, hi) = crate::actions::bounds_or_unit(&doc.scene);
    let eye = glam::Vec3::from(world.translation);
    let distance = (((lo + hi) * 0.5) - eye).length();
    let yfov = yfov.unwrap_or(45f32.to_radians());
    Some(OrbitCamera::through(&world, yfov, distance))
}

/// A perspective camera's fields (widgets `inspector/camera/yfov`, `.../znear`, `.../zfar`);
/// returns the `perspective` patch of what changed and whether it came from a drag.
fn perspective(
    ui: &mut egui::Ui,
    state: &mut UiState,
    p: &lucent_scene::doc::Perspective,
) -> Option<(Value, Drag)> {
    let mut yfov = p.yfov.to_degrees() as f32;
    let mut znear = p.znear as f32;
    let mut zfar = p.zfar.unwrap_or(0.0) as f32;
    let mut patch = serde_json::Map::new();
    let mut fields = NumberFields::new(state, "inspector/camera");
    egui::Grid::new("camera").num_columns(2).show(ui, |ui| {
        if fields.add(ui, "Field of view °", "yfov", &mut yfov, 0.05, 1.0..=179.0) {
            patch.insert("yfov".into(), json!(f64_of(yfov.to_radians())));
        }
        if fields.add(ui, "Near", "znear", &mut znear, 0.05, 1e-4..=f32::MAX) {
            patch.insert("znear".into(), json!(f64_of(znear)));
        }
        if fields.add(
            ui,
            "Far (0: infinite)",
            "zfar",
            &mut zfar,
            0.05,
            0.0..=f32::MAX,
        ) {
            patch.insert("zfar".into(), positive_or_absent(zfar));
        }
    });
    let drag = fields.drag;
    (!patch.is_empty()).then(|| (Value::Object(patch), drag))
}

/// The light's fields (widgets `inspector/light/intensity`, `.../range`, `.../inner_cone`,
/// `.../outer_cone` for scripts); returns the patch of what changed and whether it came from
/// a drag.
fn light(ui: &mut egui::Ui, state: &mut UiState, index: usize, l: &Light) -> Option<(Value, Drag)> {
    let name = l.name.as_deref().unwrap_or("unnamed");
    ui.label(format!("Light {index}: {name} ({:?})", l.type_));
    let mut colour = l.color().map(|c| c as f32);
    let mut intensity = l.intensity() as f32;
    let mut range = l.range.unwrap_or(0.0) as f32;
    let (inner, outer) = l.cone();
    let (mut inner, mut outer) = (inner.to_degrees() as f32, outer.to_degrees() as f32);
    let mut patch = serde_json::Map::new();
    let mut fields = NumberFields::new(state, "inspector/light");
    egui::Grid::new(("light", index))
        .num_columns(2)
        .show(ui, |ui| {
            ui.label("Colour");
            if fields.colour(ui, "colour", &mut colour) {
                patch.insert("color".into(), json!(colour.map(f64_of)));
            }
            ui.end_row();
            if fields.add(
                ui,
                "Intensity",
                "intensity",
                &mut intensity,
                0.05,
                0.0..=f32::MAX,
            ) {
                patch.insert("intensity".into(), json!(f64_of(intensity)));
            }
            if l.type_ != extensions::LightType::Directional
                && fields.add(
                    ui,
                    "Range (0: infinite)",
                    "range",
                    &mut range,
                    0.05,
                    0.0..=f32::MAX,
                )
            {
                // glTF's range is > 0 when present; absent means infinite.
                patch.insert("range".into(), positive_or_absent(range));
            }
            if l.spot.is_some() {
                let mut cone = serde_json::Map::new();
                if fields.add(
                    ui,
                    "Inner cone °",
                    "inner_cone",
                    &mut inner,
                    0.2,
                    0.0..=f32::MAX,
                ) {
                    cone.insert("innerConeAngle".into(), json!(f64_of(inner.to_radians())));
                }
                if fields.add(
                    ui,
                    "Outer cone °",
                    "outer_cone",
                    &mut outer,
                    0.2,
                    0.0..=f32::MAX,
                ) {
                    cone.insert("outerConeAngle".into(), json!(f64_of(outer.to_radians())));
                }
                if !cone.is_empty() {
                    patch.insert("spot".into(), Value::Object(cone));
                }
            }
        });
    let drag = fields.drag;
    (!patch.is_empty()).then(|| (Value::Object(patch), drag))
}

/// The number fields of one inspector section: each a labelled grid row whose widget is
/// `<prefix>/<key>` for scripts, noted for live drags. A value shown is never clamped to the
/// field's range: showing a value must not edit it.
struct NumberFields<'s> {
    state: &'s mut UiState,
    prefix: &'static str,
    drag: Drag,
}

impl<'s> NumberFields<'s> {
    fn new(state: &'s mut UiState, prefix: &'static str) -> Self {
        NumberFields {
            state,
            prefix,
            drag: Drag::default(),
        }
    }

    /// Adds the row; returns whether the value changed.
    fn add(
        &mut self,
        ui: &mut egui::Ui,
        label: &str,
        key: &str,
        v: &mut f32,
        speed: f64,
        range: std::ops::RangeInclusive<f32>,
    ) -> bool {
        ui.label(label);
        let r = ui.add(
            egui::DragValue::new(v)
                .speed(speed)
                .range(range)
                .clamp_existing_to_range(false),
        );
        let widget = format!("{}/{key}", self.prefix);
        self.state.widgets.insert(widget, r.rect);
        self.drag.note(&r);
        ui.end_row();
        r.changed()
    }

    /// A colour button (widget `<prefix>/<key>`); returns whether the colour changed.
    fn colour(&mut self, ui: &mut egui::Ui, key: &str, c: &mut [f32; 3]) -> bool {
        let widget = format!("{}/{key}", self.prefix);
        let (changed, drag) = colour_field(ui, self.state, &widget, Colour::Rgb(c));
        self.drag.merge(drag);
        changed
    }
}
