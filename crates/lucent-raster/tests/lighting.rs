//! Analytic lighting: a white diffuse plane (roughness 1, metallic 0) under a directional light
//! and under a point light, in a black environment.
//!
//! The shading model is the one the path tracer uses: diffuse = (1 − F)(1 − metallic) baseColor
//! / π with Schlick F, plus GGX specular. Seen and lit head-on, F = F0 = 0.04 and the rough
//! specular lobe adds D·V·F = (1/π)(1/4)(0.04), so the radiance is 0.97·E/π rather than
//! exactly E/π: the tests compare with that model value within the stated tolerance, and
//! with E/π within 4%.

mod common;

use std::f32::consts::PI;

use common::{add_lights, add_material, add_plane, ortho, px, settings, Rig};
use glam::Vec3;
use lucent_render::view::{Environment, Frame};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::Trs;
use serde_json::json;

/// Head-on BRDF x cos of the white rough dielectric: (1 − 0.04)/π + 0.01/π.
const HEAD_ON: f32 = 0.97 / PI;

fn plane_model(light: serde_json::Value, light_trs: Trs) -> lucent_scene::Model {
    let mut b = ModelBuilder::new();
    let white = add_material(
        &mut b,
        json!({ "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0
        }}),
    );
    let mesh = add_plane(&mut b, 4.0, Some(white));
    let plane = b.add_node("Plane", Some(mesh), Trs::default());
    let lights = add_lights(&mut b, &[(light, light_trs)]);
    b.add_scene("S", &[plane, lights[0]]);
    b.build()
}

/// Mean radiance of the 2x2 centre pixels (symmetric around the point below the camera).
fn centre(frame: &Frame) -> Vec3 {
    let (cx, cy) = (frame.width / 2, frame.height / 2);
    let mut sum = Vec3::ZERO;
    for (x, y) in [(cx - 1, cy - 1), (cx, cy - 1), (cx - 1, cy), (cx, cy)] {
        let c = frame.color[px(frame, x, y)];
        sum += Vec3::new(c[0], c[1], c[2]);
    }
    sum / 4.0
}

fn pointing_down() -> [f32; 4] {
    // Rotation by -90 degrees about X: the light's -Z becomes world -Y.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    [-h, 0.0, 0.0, h]
}

#[test]
fn directional_light_on_white_diffuse_plane() {
    let e = 2.5f32;
    let mut rig = Rig::new(plane_model(
        json!({ "type": "directional", "intensity": e, "color": [1.0, 1.0, 1.0] }),
        Trs {
            rotation: pointing_down(),
            ..Trs::default()
        },
    ));
    let camera = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0);
    for samples in [1, 4] {
        let s = lucent_raster::RasterSettings {
            msaa_samples: samples,
            ..settings(32, 32, camera, Environment::Uniform([0.0; 3]))
        };
        let frame = rig.render(&s);
        let c = centre(&frame);
        let model = e * HEAD_ON;
        for v in c.to_array() {
            assert!((v - model).abs() / model < 0.02, "{c} vs model {model}");
            assert!(
                (v - e / PI).abs() / (e / PI) < 0.04,
                "{c} vs E/pi {}",
                e / PI
            );
        }
        // The whole image is the plane, uniformly lit (orthographic: same V everywhere).
        for p in &frame.color {
            assert!((p[0] - model).abs() / model < 0.02);
        }
    }
    rig.finish();
}

#[test]
fn point_light_above_white_diffuse_plane() {
    let (intensity, h) = (40.0f32, 2.0f32);
    let mut rig = Rig::new(plane_model(
        json!({ "type": "point", "intensity": intensity, "color": [1.0, 1.0, 1.0] }),
        Trs {
            translation: [0.0, h, 0.0],
            ..Trs::default()
        },
    ));
    let camera = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0);
    let frame = rig.render(&settings(64, 64, camera, Environment::Uniform([0.0; 3])));
    let c = centre(&frame);
    let e = intensity / (h * h);
    let model = e * HEAD_ON;
    for v in c.to_array() {
        assert!((v - model).abs() / model < 0.03, "{c} vs model {model}");
        assert!(
            (v - e / PI).abs() / (e / PI) < 0.04,
            "{c} vs I/(pi h^2) {}",
            e / PI
        );
    }
    // Falls off away from the centre.
    let corner = frame.color[0][0];
    assert!(corner < c.x * 0.9, "corner {corner} dimmer than centre {c}");
    rig.finish();
}

#[test]
fn spot_light_cone_and_range_window() {
    let mut rig = Rig::new(plane_model(
        json!({ "type": "spot", "intensity": 40.0, "range": 10.0,
                "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.3 } }),
        Trs {
            translation: [0.0, 2.0, 0.0],
            rotation: pointing_down(),
            ..Trs::default()
        },
    ));
    let camera = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.5);
    let frame = rig.render(&settings(64, 64, camera, Environment::Uniform([0.0; 3])));
    let c = centre(&frame);
    // Inside the inner cone: point-light falloff times the range window (1 − (d/range)^4).
    let d = 2.0f32;
    let model = 40.0 / (d * d) * (1.0 - (d / 10.0).powi(4)) * HEAD_ON;
    assert!((c.x - model).abs() / model < 0.03, "{c} vs {model}");
    // Outside the outer cone (tan 0.3 * 2 = 0.62 m): dark.
    assert!(frame.color[0][0] < 1e-4, "corner {:?}", frame.color[0]);
    rig.finish();
}

/// KHR_materials_diffuse_transmission: the same plane lit only from below (a directional
/// light of illuminance E along the normal) shows (1 − F0) · dt · c · E / π from above, the
/// Lambertian BTDF's closed form with F0 = 0.04 at normal incidence; without the extension it
/// is black.
#[test]
fn diffuse_transmission_passes_light_from_behind() {
    let (e, dt, c) = (3.0f32, 0.6f32, [1.0f32, 0.5, 0.25]);
    let render = |with: bool| {
        let mut b = ModelBuilder::new();
        let mut m = json!({ "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0
        }});
        if with {
            m["extensions"] = json!({ "KHR_materials_diffuse_transmission": {
                "diffuseTransmissionFactor": dt, "diffuseTransmissionColorFactor": c
            }});
        }
        let mat = add_material(&mut b, m);
        let mesh = add_plane(&mut b, 4.0, Some(mat));
        let plane = b.add_node("Plane", Some(mesh), Trs::default());
        let up = glam::Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::Y).to_array();
        let lights = add_lights(
            &mut b,
            &[(
                json!({ "type": "directional", "intensity": e }),
                Trs {
                    rotation: up,
                    ..Trs::default()
                },
            )],
        );
        b.add_scene("S", &[plane, lights[0]]);
        let mut rig = Rig::new(b.build());
        let camera = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0);
        let frame = rig.render(&settings(16, 16, camera, Environment::Uniform([0.0; 3])));
        rig.finish();
        frame
    };
    let lit = render(true);
    let dark = render(false);
    for (p, q) in lit.color.iter().zip(&dark.color) {
        for k in 0..3 {
            let want = (1.0 - 0.04) * dt * c[k] * e / PI;
            assert!(
                (p[k] - want).abs() <= 0.01 * want,
                "{p:?} vs {want} in channel {k}"
            );
            assert!(q[k] < 1e-6, "without the extension: {q:?}");
        }
    }
}
