//! Shadow maps against geometry: a box floats above a white diffuse ground in a black
//! environment, lit by one directional, spot or point light, seen from straight above. For every
//! ground pixel a CPU ray test from the ground point toward the light says whether the box
//! blocks it; the rasterizer's pixel must be dark exactly where it does. Pixels within a small
//! margin of the shadow's edge (where the filtered lookup blends) are left out.

mod common;

use common::{add_lights, add_material, add_plane, ortho, px, settings, Rig};
use glam::{Quat, Vec3};
use lucent_render::view::{Camera, Environment, Frame};
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::Trs;
use serde_json::json;

const BOX_CENTRE: Vec3 = Vec3::new(0.3, 1.0, -0.2);
const BOX_HALF: Vec3 = Vec3::new(0.6, 0.3, 0.4);
/// Half width of the view and of the ground.
const HALF: f32 = 3.0;
/// World distance from the shadow's edge within which pixels are not judged.
const EDGE: f32 = 0.06;
const SIZE: u32 = 96;

fn model(light: serde_json::Value, trs: Trs) -> lucent_scene::Model {
    let mut b = ModelBuilder::new();
    let white = add_material(
        &mut b,
        json!({ "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0
        }}),
    );
    let ground = add_plane(&mut b, HALF * 1.5, Some(white));
    let ground = b.add_node("Ground", Some(ground), Trs::default());
    let geo = b.add_mesh_geometry(&MeshData::cuboid(BOX_HALF.to_array()));
    let cube = b.add_mesh("Box", &[(geo, Some(white))]);
    let cube = b.add_node(
        "Box",
        Some(cube),
        Trs {
            translation: BOX_CENTRE.to_array(),
            ..Trs::default()
        },
    );
    let lights = add_lights(&mut b, &[(light, trs)]);
    b.add_scene("S", &[ground, cube, lights[0]]);
    b.build()
}

/// Slab test: does the segment from `p` along `dir` for `len` hit the box grown by `grow`?
fn blocked(p: Vec3, dir: Vec3, len: f32, grow: f32) -> bool {
    let lo = BOX_CENTRE - BOX_HALF - Vec3::splat(grow);
    let hi = BOX_CENTRE + BOX_HALF + Vec3::splat(grow);
    let inv = dir.recip();
    let t0 = (lo - p) * inv;
    let t1 = (hi - p) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(len);
    near <= far
}

/// The ground point seen by pixel (x, y) of the top-down orthographic camera.
fn ground_point(camera: &Camera, x: u32, y: u32) -> Vec3 {
    let inv = (camera.projection_matrix(1.0) * camera.view()).inverse();
    let ndc = |v: u32| (v as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
    let a = inv.project_point3(Vec3::new(ndc(x), ndc(y), 0.0));
    let b = inv.project_point3(Vec3::new(ndc(x), ndc(y), 1.0));
    a + (b - a) * (a.y / (a.y - b.y))
}

/// The ground pixels far enough from the shadow's edge to judge, each with whether the ray
/// test puts it in the box's shadow; `to_light(p)` gives the unit direction and distance from
/// ground point p to the light.
fn judged(
    frame: &Frame,
    camera: &Camera,
    to_light: impl Fn(Vec3) -> (Vec3, f32),
) -> Vec<(usize, bool)> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = px(frame, x, y);
            // Render node 0 is the ground (node order).
            if frame.id[i] != 0 {
                continue;
            }
            let p = ground_point(camera, x, y);
            let (dir, len) = to_light(p);
            let hard = blocked(p, dir, len, -EDGE);
            if hard == blocked(p, dir, len, EDGE) {
                out.push((i, hard));
            }
        }
    }
    out
}

fn dark(frame: &Frame, i: usize) -> bool {
    frame.color[i][0] < 1e-3
}

fn check(light: serde_json::Value, trs: Trs, to_light: impl Fn(Vec3) -> (Vec3, f32)) {
    let mut rig = Rig::new(model(light, trs));
    let camera = ortho(Vec3::new(0.0, 8.0, 0.0), Vec3::ZERO, HALF);
    let s = settings(SIZE, SIZE, camera, Environment::Uniform([0.0; 3]));
    let frame = rig.render(&s);
    common::dump(&frame, "shadow");
    let off = rig.render(&lucent_raster::RasterSettings {
        shadow_map_size: 0,
        ..s
    });
    let pixels = judged(&frame, &camera, &to_light);
    let shadowed = pixels.iter().filter(|p| p.1).count();
    assert!(pixels.len() > 5000, "{} ground pixels judged", pixels.len());
    assert!(shadowed > 200, "only {shadowed} pixels in the box's shadow");
    for &(i, hard) in &pixels {
        assert_eq!(
            dark(&frame, i),
            hard,
            "pixel {i}: shadowed {hard}, {:?}",
            frame.color[i]
        );
        if !hard {
            // Lit means fully lit: no acne, no light leaking in from the filter.
            let (on, unshadowed) = (frame.color[i][0], off.color[i][0]);
            assert!(
                (on - unshadowed).abs() <= 0.01 * unshadowed,
                "pixel {i}: {on} vs {unshadowed}"
            );
        }
    }
    // Without shadow maps the shadowed pixels are lit: the check above can fail.
    let lit_off = pixels
        .iter()
        .filter(|&&(i, hard)| hard && !dark(&off, i))
        .count();
    assert_eq!(lit_off, shadowed);
    rig.finish();
}

#[test]
fn directional_light_shadow_matches_ray_test() {
    let dir = Vec3::new(0.9, -1.0, 0.5).normalize();
    check(
        json!({ "type": "directional", "intensity": 3.0 }),
        Trs {
            rotation: Quat::from_rotation_arc(Vec3::NEG_Z, dir).to_array(),
            ..Trs::default()
        },
        |_| (-dir, f32::INFINITY),
    );
}

#[test]
fn spot_light_shadow_matches_ray_test() {
    let pos = Vec3::new(-0.8, 3.5, 0.6);
    check(
        json!({ "type": "spot", "intensity": 30.0, "spot": { "outerConeAngle": 1.3 } }),
        Trs {
            translation: pos.to_array(),
            rotation: Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::NEG_Y).to_array(),
            ..Trs::default()
        },
        |p| ((pos - p).normalize(), pos.distance(p)),
    );
}

#[test]
fn point_light_shadow_matches_ray_test() {
    // Beside the box's top, so its shadow falls across several cube faces.
    let pos = Vec3::new(1.4, 1.9, 0.5);
    check(
        json!({ "type": "point", "intensity": 20.0 }),
        Trs {
            translation: pos.to_array(),
            ..Trs::default()
        },
        |p| ((pos - p).normalize(), pos.distance(p)),
    );
}
