//! The inspector's light and camera sections for the selected node: what the renderers read,
//! shown read-only, and "View through this camera" for a camera node.

use std::collections::HashMap;

use lucent_scene::extensions::{self, Light};

use crate::camera::OrbitCamera;
use crate::editor::Document;

/// Shows the node's light and camera; returns the viewport camera to switch to when the user
/// asked to look through the node's camera.
/// The button is `inspector/view_through` for scripts.
pub(crate) fn show(
    ui: &mut egui::Ui,
    doc: &Document,
    node: usize,
    widgets: &mut HashMap<String, egui::Rect>,
) -> Option<OrbitCamera> {
    let d = &doc.scene.model().doc;
    let n = d.nodes.get(node)?;
    if let Some(i) = extensions::node_light(n) {
        match extensions::lights(d).get(i) {
            Some(l) => light(ui, i, l),
            None => {
                ui.small(format!("light {i}: not defined"));
            }
        }
    }
    let index = n.camera?.value();
    let cam = d.cameras.get(index)?;
    let name = cam.name.as_deref().unwrap_or("unnamed");
    ui.label(format!("Camera {index}: {name} ({:?})", cam.type_));
    let yfov = cam.perspective.as_ref().map(|p| {
        ui.small(format!(
            "yfov {:.1}°, znear {}, zfar {}",
            p.yfov.to_degrees(),
            p.znear,
            p.zfar.map_or("infinite".to_owned(), |z| z.to_string())
        ));
        p.yfov as f32
    });
    let button = ui.button("View through this camera");
    widgets.insert("inspector/view_through".into(), button.rect);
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

fn light(ui: &mut egui::Ui, index: usize, l: &Light) {
    let name = l.name.as_deref().unwrap_or("unnamed");
    ui.label(format!("Light {index}: {name} ({:?})", l.type_));
    let [r, g, b] = l.color();
    let range = l.range.map_or("infinite".to_owned(), |r| r.to_string());
    ui.small(format!(
        "colour ({r:.3}, {g:.3}, {b:.3}), intensity {}, range {range}",
        l.intensity()
    ));
    if l.spot.is_some() {
        let (inner, outer) = l.cone();
        ui.small(format!(
            "cone {:.1}° .. {:.1}°",
            inner.to_degrees(),
            outer.to_degrees()
        ));
    }
}
