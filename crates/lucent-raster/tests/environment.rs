//! Environment light and background: a white furnace under a uniform environment, and an
//! equirect background sampled with the shared mapping.

mod common;

use common::{add_material, add_plane, ortho, px, settings, Rig};
use glam::{Vec2, Vec3};
use lucent_raster::{equirect_dir, equirect_uv};
use lucent_render::view::{Camera, Environment, NO_HIT};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::Trs;
use serde_json::json;

fn plane(base: [f32; 4], metallic: f32, roughness: f32) -> lucent_scene::Model {
    let mut b = ModelBuilder::new();
    let m = add_material(
        &mut b,
        json!({ "pbrMetallicRoughness": {
            "baseColorFactor": base, "metallicFactor": metallic, "roughnessFactor": roughness
        }}),
    );
    let mesh = add_plane(&mut b, 4.0, Some(m));
    let n = b.add_node("Plane", Some(mesh), Trs::default());
    b.add_scene("S", &[n]);
    b.build()
}

#[test]
fn white_furnace_under_uniform_environment() {
    // A white dielectric reflects (1 - s) diffusely and s specularly: 1 in total, whatever
    // the split-sum weight s is.
    let mut rig = Rig::new(plane([1.0; 4], 0.0, 0.5));
    let cam = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0);
    let f = rig.render(&settings(16, 16, cam, Environment::Uniform([1.0; 3])));
    for c in &f.color {
        assert!((c[0] - 1.0).abs() < 0.02, "furnace {c:?}");
    }
    // A white metal reflects F0 A + B (< 1, close to 1 for white).
    rig.finish();
    let mut rig = Rig::new(plane([1.0; 4], 1.0, 0.3));
    let f = rig.render(&settings(16, 16, cam, Environment::Uniform([1.0; 3])));
    for c in &f.color {
        assert!(c[0] > 0.9 && c[0] < 1.02, "metal furnace {c:?}");
    }
    rig.finish();
}

#[test]
fn equirect_background_uses_the_shared_mapping() {
    let (w, h) = (64u32, 32u32);
    // A smooth function of the direction (no seam where u wraps).
    let radiance = |d: Vec3| Vec3::new(0.5 + 0.5 * d.x, 0.5 + 0.5 * d.y, 0.5 + 0.5 * d.z);
    let texels: Vec<[f32; 4]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            radiance(equirect_dir(uv)).extend(1.0).to_array()
        })
        .collect();
    let env = Environment::Equirect {
        width: w,
        height: h,
        texels,
    };
    // The plane lies far below: look up and sideways at the sky only.
    let mut rig = Rig::new(plane([0.5, 0.5, 0.5, 1.0], 0.0, 1.0));
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.3, 1.6, -1.0),
        0.9,
        0.05,
        None,
    );
    let f = rig.render(&settings(32, 32, camera, env));
    let mut checked = 0;
    for y in 0..32 {
        for x in 0..32 {
            let i = px(&f, x, y);
            if f.id[i] != NO_HIT {
                continue;
            }
            let ndc = Vec2::new((x as f32 + 0.5) / 16.0 - 1.0, (y as f32 + 0.5) / 16.0 - 1.0);
            let t = (0.9f32 * 0.5).tan();
            let d = camera
                .world_from_camera
                .transform_vector3(Vec3::new(ndc.x * t, -ndc.y * t, -1.0))
                .normalize();
            assert!(equirect_uv(d).y < 0.5, "looking above the horizon");
            let c = f.color[i];
            let got = Vec3::new(c[0], c[1], c[2]);
            assert!(
                (got - radiance(d)).abs().max_element() < 0.03,
                "{x},{y}: {got} vs {}",
                radiance(d)
            );
            checked += 1;
        }
    }
    assert!(checked > 500, "{checked} sky pixels");
    rig.finish();
}
