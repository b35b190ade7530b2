//! The lights SSBO: every `KHR_lights_punctual` light the scene places, with its world
//! position and direction.

use glam::Vec3;
use lucent_scene::extensions::{self, Light, LightType};
use lucent_scene::{LightInstance, Scene};

use crate::gpu_types::{light_type, GltfLight};

/// The GPU form of a placed light (definition from the document, placement from the scene).
pub fn gpu_light(defs: &[Light], l: &LightInstance) -> GltfLight {
    let c = &l.world.cols;
    // glTF lights shine along their node's local -Z.
    let dir = -Vec3::from(c[2]);
    let dir = dir.try_normalize().unwrap_or(Vec3::NEG_Z);
    let def = defs.get(l.light as usize).cloned().unwrap_or_default();
    let (inner, outer) = def.cone();
    GltfLight {
        position: c[3],
        // A light type glTF does not define emits nothing.
        intensity: if def.type_ == LightType::Other {
            0.0
        } else {
            def.intensity() as f32
        },
        direction: dir.to_array(),
        range: def.range.unwrap_or(0.0) as f32,
        color: lucent_scene::doc::number::f32s(def.color()),
        light_type: match def.type_ {
            LightType::Directional => light_type::DIRECTIONAL,
            LightType::Spot => light_type::SPOT,
            LightType::Point | LightType::Other => light_type::POINT,
        },
        inner_cone_angle: inner as f32,
        outer_cone_angle: outer as f32,
        visible: l.visible as i32,
        _pad: 0,
    }
}

/// Every light of the scene in GPU form.
pub fn gpu_lights(scene: &Scene) -> Vec<GltfLight> {
    let defs = extensions::lights(scene.render_doc());
    scene.lights().iter().map(|l| gpu_light(&defs, l)).collect()
}
