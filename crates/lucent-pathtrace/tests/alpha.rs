//! Alpha MASK: a plane below its cutoff is invisible to camera and shadow rays alike; a
//! control plane above the cutoff is seen and casts a shadow. BLEND: a half-transparent
//! plane covers about half of the samples.

mod common;

use glam::{Quat, Vec3};
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Environment, NO_HIT};
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;
use serde_json::json;

fn at(x: f32, y: f32, z: f32) -> Trs {
    Trs {
        translation: [x, y, z],
        ..Trs::default()
    }
}

fn mask_material(b: &mut ModelBuilder, alpha: f32) -> u32 {
    common::add_material_json(
        b,
        json!({
            "pbrMetallicRoughness": { "baseColorFactor": [0.9, 0.2, 0.2, alpha],
                                      "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "alphaMode": "MASK", "alphaCutoff": 0.5
        }),
    )
}

/// Ground at y = 0; mask plane (alpha 0.2) over x < 0 and control plane (alpha 0.8) over
/// x > 0, both at y = 1 spanning |z| < 1; a directional light slanted toward −Z so the
/// planes' shadows would fall on the strip −1.5 < z < −1.
fn scene() -> (Scene, u32, u32, u32) {
    let mut b = ModelBuilder::new();
    let ground_mat = b.add_material("Ground", [0.5, 0.5, 0.5, 1.0], 0.0, 1.0);
    let invisible = mask_material(&mut b, 0.2);
    let visible = mask_material(&mut b, 0.8);
    let ground_geo = b.add_mesh_geometry(&MeshData::plane(4.0));
    let small_geo = b.add_mesh_geometry(&MeshData::plane(1.0));
    let ground_mesh = b.add_mesh("Ground", &[(ground_geo, Some(ground_mat))]);
    let mask_mesh = b.add_mesh("Masked", &[(small_geo, Some(invisible))]);
    let control_mesh = b.add_mesh("Control", &[(small_geo, Some(visible))]);
    let ground = b.add_node("Ground", Some(ground_mesh), Trs::default());
    let mask = b.add_node("Masked", Some(mask_mesh), at(-1.5, 1.0, 0.0));
    let control = b.add_node("Control", Some(control_mesh), at(1.5, 1.0, 0.0));
    let rotation = Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(0.0, -1.0, -0.5).normalize());
    let sun = b.add_node(
        "Sun",
        None,
        Trs {
            rotation: rotation.to_array(),
            ..Trs::default()
        },
    );
    b.add_scene("Alpha", &[ground, mask, control, sun]);
    let mut model = b.build();
    common::add_lights(
        &mut model,
        &[(sun, json!({ "type": "directional", "intensity": 2.0 }))],
    );
    let scene = Scene::new(model).unwrap();
    let rn = |node: u32| scene.registry().render_nodes_for_node(node as usize).start as u32;
    let (g, m, c) = (rn(ground), rn(mask), rn(control));
    (scene, g, m, c)
}

#[test]
fn masked_plane_is_invisible_to_camera_and_shadow_rays() {
    let ctx = common::context();
    let (scene, ground, mask, control) = scene();
    let mut rig = common::Rig::new(&ctx, scene);
    let settings = PathTraceSettings {
        width: 64,
        height: 64,
        camera: common::top_down_camera(Vec3::new(0.0, 5.0, 0.0), 3.0),
        environment: Environment::Uniform([0.0; 3]),
        spp: 4,
        max_bounces: 2,
        ..Default::default()
    };
    let frame = rig.render(&ctx, &settings);
    common::dump(&frame, "alpha-mask");
    assert!(!frame.id.contains(&mask), "the masked plane is never hit");
    assert!(frame.id.contains(&control), "the control plane is seen");

    let (mut lit, mut under_mask, mut under_control) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..settings.height {
        for x in 0..settings.width {
            let i = (y * settings.width + x) as usize;
            if frame.id[i] != ground {
                continue;
            }
            let (gx, gz) = common::ground_xz(&settings, x, y);
            let v = frame.color[i][1];
            let in_strip = (-1.4..-1.1).contains(&gz);
            if in_strip && (-2.3..-0.7).contains(&gx) {
                under_mask.push(v);
            } else if in_strip && (0.7..2.3).contains(&gx) {
                under_control.push(v);
            } else if gz > 1.6 {
                lit.push(v);
            }
        }
    }
    assert!(lit.len() > 50 && under_mask.len() > 10 && under_control.len() > 10);
    let reference = lit.iter().sum::<f32>() / lit.len() as f32;
    assert!(reference > 0.1, "lit ground {reference}");
    // Black environment, a plane and a directional light: the lit radiance is the same
    // everywhere, the shadow ray through the masked plane must not change it.
    for v in &under_mask {
        assert!(
            (v - reference).abs() < 1e-3 * reference.max(1.0),
            "ground under the masked plane {v} vs lit {reference}"
        );
    }
    for v in &under_control {
        assert!(
            *v < 0.1 * reference,
            "control shadow {v} vs lit {reference}"
        );
    }
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn blend_plane_is_hit_with_probability_alpha() {
    let ctx = common::context();
    let mut b = ModelBuilder::new();
    let mat = common::add_material_json(
        &mut b,
        json!({
            "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 0.5] },
            "alphaMode": "BLEND", "doubleSided": true
        }),
    );
    let geo = b.add_mesh_geometry(&MeshData::plane(4.0));
    let mesh = b.add_mesh("Veil", &[(geo, Some(mat))]);
    let node = b.add_node("Veil", Some(mesh), Trs::default());
    b.add_scene("Blend", &[node]);
    let mut rig = common::Rig::new(&ctx, Scene::new(b.build()).unwrap());
    let settings = PathTraceSettings {
        width: 32,
        height: 32,
        camera: common::top_down_camera(Vec3::new(0.0, 5.0, 0.0), 2.0),
        environment: Environment::Uniform([0.0; 3]),
        spp: 16,
        max_bounces: 0,
        ..Default::default()
    };
    let frame = rig.render(&ctx, &settings);
    // Coverage (alpha) is the fraction of primary samples that hit: ~0.5 on average.
    let coverage: f32 = frame.color.iter().map(|c| c[3]).sum::<f32>() / frame.color.len() as f32;
    assert!(
        (coverage - 0.5).abs() < 0.05,
        "mean coverage {coverage} for alpha 0.5"
    );
    // The AOVs record BLEND surfaces where alpha >= 0.5 (the rasterizer's rule), not by chance.
    let hits = frame.id.iter().filter(|&&id| id != NO_HIT).count();
    assert_eq!(
        hits,
        frame.id.len(),
        "alpha 0.5 counts as covered in the AOVs"
    );
    rig.destroy(&ctx);
    common::finish(ctx);
}
