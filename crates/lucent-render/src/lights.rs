//! The lights SSBO: every `KHR_lights_punctual` light the scene places, with its world
//! position and direction.

use glam::Vec3;
use lucent_scene::json::validation::Checked;
use lucent_scene::{LightInstance, Scene};

use crate::gpu_types::{light_type, GltfLight};

/// The GPU form of a placed light (definition from the document, placement from the scene).
pub fn gpu_light(scene: &Scene, l: &LightInstance) -> GltfLight {
    use lucent_scene::json::extensions::scene::khr_lights_punctual::Type;
    let def = scene
        .model()
        .doc
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .and_then(|k| k.lights.get(l.light as usize));
    let c = &l.world.cols;
    // glTF lights shine along their node's local -Z.
    let dir = -Vec3::from(c[2]);
    let dir = dir.try_normalize().unwrap_or(Vec3::NEG_Z);
    let mut g = GltfLight {
        position: c[3],
        intensity: 1.0,
        direction: dir.to_array(),
        range: 0.0,
        color: [1.0; 3],
        light_type: light_type::POINT,
        inner_cone_angle: 0.0,
        outer_cone_angle: std::f32::consts::FRAC_PI_4,
        visible: l.visible as i32,
        _pad: 0,
    };
    if let Some(d) = def {
        g.intensity = d.intensity;
        g.color = d.color;
        g.range = d.range.unwrap_or(0.0);
        g.light_type = match d.type_ {
            Checked::Valid(Type::Directional) => light_type::DIRECTIONAL,
            Checked::Valid(Type::Spot) => light_type::SPOT,
            _ => light_type::POINT,
        };
        if let Some(s) = &d.spot {
            g.inner_cone_angle = s.inner_cone_angle;
            g.outer_cone_angle = s.outer_cone_angle;
        }
    }
    g
}

/// Every light of the scene in GPU form.
pub fn gpu_lights(scene: &Scene) -> Vec<GltfLight> {
    scene.lights().iter().map(|l| gpu_light(scene, l)).collect()
}
