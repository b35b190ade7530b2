//! The built-in demo scene: a small car (the design's canonical flattening example), and
//! for rendering the same car on a ground plane with a sun and a camera.

use crate::doc;
use glam::{Quat, Vec3};
use serde_json::json;

use crate::builder::{MeshData, ModelBuilder};
use crate::flatten::Trs;
use crate::model::Model;

fn at(x: f32, y: f32, z: f32) -> Trs {
    Trs {
        translation: [x, y, z],
        ..Trs::default()
    }
}

/// Adds the car under a new root node and returns the root's index.
///
/// Hierarchy: `Car` (empty) → `Body`, `WheelFront`, `WheelRear` (one shared `Wheel` mesh),
/// `Engine` (one mesh with two primitives). That flattens to 5 render nodes; the wheels
/// share a render primitive and the engine's two render nodes share one node.
fn add_car(b: &mut ModelBuilder) -> u32 {
    let paint = b.add_material("Paint", [0.75, 0.08, 0.06, 1.0], 0.3, 0.35);
    let tyre = b.add_material("Tyre", [0.04, 0.04, 0.045, 1.0], 0.0, 0.9);
    let block = b.add_material("EngineBlock", [0.55, 0.56, 0.58, 1.0], 1.0, 0.45);
    let chrome = b.add_material("Chrome", [0.95, 0.93, 0.88, 1.0], 1.0, 0.08);

    let body_geo = b.add_mesh_geometry(&MeshData::cuboid([0.9, 0.3, 2.0]));
    let wheel_geo = b.add_mesh_geometry(&MeshData::cylinder_x(0.38, 0.95, 32));
    let block_geo = b.add_mesh_geometry(&MeshData::cuboid([0.45, 0.25, 0.4]));
    let pulley_geo = b.add_mesh_geometry(&MeshData::cylinder_x(0.16, 0.5, 24));

    let body_mesh = b.add_mesh("Body", &[(body_geo, Some(paint))]);
    let wheel_mesh = b.add_mesh("Wheel", &[(wheel_geo, Some(tyre))]);
    let engine_mesh = b.add_mesh(
        "Engine",
        &[(block_geo, Some(block)), (pulley_geo, Some(chrome))],
    );

    let car = b.add_node("Car", None, Trs::default());
    let body = b.add_node("Body", Some(body_mesh), at(0.0, 0.68, 0.0));
    let front = b.add_node("WheelFront", Some(wheel_mesh), at(0.0, 0.38, 1.3));
    let rear = b.add_node("WheelRear", Some(wheel_mesh), at(0.0, 0.38, -1.3));
    let engine = b.add_node("Engine", Some(engine_mesh), at(0.0, 1.23, 1.1));
    for child in [body, front, rear, engine] {
        b.add_child(car, child);
    }
    car
}

/// The car alone, in a scene of its own (5 render nodes).
pub fn car_model() -> Model {
    let mut b = ModelBuilder::new();
    let car = add_car(&mut b);
    b.add_scene("Car", &[car]);
    b.build()
}

/// The built-in demo: the car on a ground plane, lit by a sun, seen by a camera.
pub fn demo_model() -> Model {
    let mut b = ModelBuilder::new();
    let car = add_car(&mut b);
    let ground_mat = b.add_material("Ground", [0.42, 0.44, 0.40, 1.0], 0.0, 0.8);
    let ground_geo = b.add_mesh_geometry(&MeshData::plane(8.0));
    let ground_mesh = b.add_mesh("Ground", &[(ground_geo, Some(ground_mat))]);
    let ground = b.add_node("Ground", Some(ground_mesh), Trs::default());

    let sun_rotation =
        Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(-0.4, -1.0, -0.5).normalize());
    let sun = b.add_node(
        "Sun",
        None,
        Trs {
            rotation: sun_rotation.to_array(),
            ..Trs::default()
        },
    );
    let eye = Vec3::new(4.6, 2.6, 5.2);
    let target = Vec3::new(0.0, 0.6, 0.0);
    // A glTF camera looks down its local -Z with +Y up.
    let forward = (target - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let camera_rotation = Quat::from_mat3(&glam::Mat3::from_cols(right, up, -forward));
    let camera_node = b.add_node(
        "Camera",
        None,
        Trs {
            translation: eye.to_array(),
            rotation: camera_rotation.to_array(),
            ..Trs::default()
        },
    );
    let doc = b.doc_mut();
    doc.cameras.push(
        serde_json::from_value(json!({
            "name": "DemoCamera", "type": "perspective",
            "perspective": { "yfov": 0.75, "znear": 0.05, "zfar": 100.0, "aspectRatio": 1.5 }
        }))
        .expect("valid camera"),
    );
    doc.nodes[camera_node as usize].camera = Some(doc::Index::new(0));
    doc.extensions = Some(
        serde_json::from_value(json!({ "KHR_lights_punctual": { "lights": [
            { "name": "Sun", "type": "directional", "color": [1.0, 0.96, 0.9], "intensity": 3.0 }
        ] } }))
        .expect("valid lights"),
    );
    doc.nodes[sun as usize].extensions = Some(
        serde_json::from_value(json!({ "KHR_lights_punctual": { "light": 0 } }))
            .expect("valid node light"),
    );
    doc.extensions_used.push("KHR_lights_punctual".to_owned());
    b.add_scene("Demo", &[car, ground, sun, camera_node]);
    let mut model = b.build();
    model.source = None;
    model
}
