//! KHR_materials_diffuse_transmission in the path tracer, against the closed form: a rough
//! white dielectric plane seen from straight above, lit only from below by a directional light
//! of illuminance E along the normal (black environment). Light reaches the viewer only through
//! the Lambertian BTDF: L = (1 − F0) · dt · c · E / π with F0 = 0.04 (the Fresnel weight at
//! normal incidence), dt the transmitted share and c its colour. Without the extension the same
//! plane is black.

mod common;

use glam::{Quat, Vec3};
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Environment, NO_HIT};
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;
use serde_json::json;

const E: f32 = 3.0;
const DT: f32 = 0.6;
const COLOUR: [f32; 3] = [1.0, 0.5, 0.25];

fn backlit_plane(diffuse_transmission: bool) -> Scene {
    let mut b = ModelBuilder::new();
    let mut material = json!({
        "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 1},
    });
    if diffuse_transmission {
        material["extensions"] = json!({ "KHR_materials_diffuse_transmission": {
            "diffuseTransmissionFactor": DT, "diffuseTransmissionColorFactor": COLOUR
        }});
    }
    let mat = common::add_material_json(&mut b, material);
    let geo = b.add_mesh_geometry(&MeshData::plane(4.0));
    let mesh = b.add_mesh("Plane", &[(geo, Some(mat))]);
    let plane = b.add_node("Plane", Some(mesh), Trs::default());
    // The light's -Z turned to +Y: it shines up at the plane's back.
    let light = b.add_node(
        "Under",
        None,
        Trs {
            rotation: Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::Y).to_array(),
            ..Trs::default()
        },
    );
    b.add_scene("Backlit", &[plane, light]);
    let mut model = b.build();
    common::add_lights(
        &mut model,
        &[(light, json!({ "type": "directional", "intensity": E }))],
    );
    Scene::new(model).unwrap()
}

fn render(diffuse_transmission: bool) -> lucent_render::view::Frame {
    let settings = PathTraceSettings {
        width: 9,
        height: 9,
        camera: common::top_down_camera(Vec3::new(0.0, 5.0, 0.0), 1.0),
        environment: Environment::Uniform([0.0; 3]),
        spp: 16,
        max_bounces: 1,
        ..Default::default()
    };
    common::render_once(backlit_plane(diffuse_transmission), &settings)
}

#[test]
fn a_backlit_plane_passes_light_by_the_lambertian_btdf() {
    let lit = render(true);
    let dark = render(false);
    let want = COLOUR.map(|c| (1.0 - 0.04) * DT * c * E / std::f32::consts::PI);
    for i in 0..lit.color.len() {
        assert_ne!(lit.id[i], NO_HIT, "pixel {i} misses the plane");
        for (k, want) in want.iter().enumerate() {
            let got = lit.color[i][k];
            assert!(
                (got - want).abs() <= 0.01 * want,
                "pixel {i} channel {k}: {got} vs {want}"
            );
            assert!(
                dark.color[i][k] < 1e-6,
                "without the extension: {:?}",
                dark.color[i]
            );
        }
    }
}
