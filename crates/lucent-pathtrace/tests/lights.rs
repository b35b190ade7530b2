//! Punctual lights: point-light inverse-square falloff and the range window, checked against
//! the closed form on a diffuse plane seen from straight above (black environment, one
//! bounce, so the only light is the point light's direct contribution).

mod common;

use glam::Vec3;
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::Environment;
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;
use serde_json::json;

const ALBEDO: f32 = 0.8;
const H: f32 = 2.0;
const INTENSITY: f32 = 10.0;
const SIZE: u32 = 33; // odd: the centre pixel is exactly below the light

fn lit_plane(range: Option<f32>) -> Scene {
    let mut b = ModelBuilder::new();
    let mat = b.add_material("Diffuse", [ALBEDO, ALBEDO, ALBEDO, 1.0], 0.0, 1.0);
    let geo = b.add_mesh_geometry(&MeshData::plane(4.0));
    let mesh = b.add_mesh("Plane", &[(geo, Some(mat))]);
    let plane = b.add_node("Plane", Some(mesh), Trs::default());
    let light = b.add_node(
        "Lamp",
        None,
        Trs {
            translation: [0.0, H, 0.0],
            ..Trs::default()
        },
    );
    b.add_scene("Lit", &[plane, light]);
    let mut model = b.build();
    let mut def = json!({ "type": "point", "color": [1.0, 1.0, 1.0], "intensity": INTENSITY });
    if let Some(r) = range {
        def["range"] = json!(r);
    }
    common::add_lights(&mut model, &[(light, def)]);
    Scene::new(model).unwrap()
}

fn render(range: Option<f32>) -> (PathTraceSettings, lucent_render::view::Frame) {
    let settings = PathTraceSettings {
        width: SIZE,
        height: SIZE,
        camera: common::top_down_camera(Vec3::new(0.0, 5.0, 0.0), 1.5),
        environment: Environment::Uniform([0.0; 3]),
        spp: 64,
        max_bounces: 1,
        ..Default::default()
    };
    let frame = common::render_once(lit_plane(range), &settings);
    (settings, frame)
}

/// Closed form at ground point (x, z): BSDF(v = up, l = to light) · cos · I / d² × window.
fn expected(x: f32, z: f32, range: Option<f32>) -> f32 {
    let to_light = Vec3::new(-x, H, -z);
    let d2 = to_light.length_squared();
    let l = to_light.normalize();
    // In the BSDF's frame the normal (+Y here) is +Z.
    let l_local = Vec3::new(l.x, l.z, l.y);
    let window = range.map_or(1.0, |r| (1.0 - (d2.sqrt() / r).powi(4)).clamp(0.0, 1.0));
    common::brdf_cos(ALBEDO, 0.0, 1.0, Vec3::Z, l_local) * INTENSITY / d2 * window
}

fn check(range: Option<f32>) {
    let (settings, frame) = render(range);
    let centre = ((SIZE / 2) * SIZE + SIZE / 2) as usize;
    let c = frame.color[centre];
    // The brief's closed form: (albedo / π) · I / h², 5 % (the model's specular layer and
    // (1 − F) diffuse factor differ from pure Lambert by about 3 %).
    let lambert = ALBEDO / std::f32::consts::PI * INTENSITY / (H * H)
        * range.map_or(1.0, |r| 1.0 - (H / r).powi(4));
    assert!(
        (c[0] - lambert).abs() / lambert < 0.05,
        "centre {} vs Lambert {lambert}",
        c[0]
    );
    // The exact BSDF over the whole image (falloff with distance and angle), averaged over
    // each pixel's footprint like the jittered samples: 1 % plus a quarter of the spread of
    // the closed form over the footprint (what 64 jittered samples leave as noise where the
    // falloff is steep, e.g. at the range window's edge).
    let pixel = 3.0 / SIZE as f32;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (gx, gz) = common::ground_xz(&settings, x, y);
            let mut want = 0.0;
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for sy in 0..4 {
                for sx in 0..4 {
                    let ox = (sx as f32 + 0.5) / 4.0 - 0.5;
                    let oz = (sy as f32 + 0.5) / 4.0 - 0.5;
                    let e = expected(gx + ox * pixel, gz + oz * pixel, range);
                    lo = lo.min(e);
                    hi = hi.max(e);
                    want += e / 16.0;
                }
            }
            let got = frame.color[(y * SIZE + x) as usize][1];
            assert!(
                (got - want).abs() <= 0.01 * want + 0.25 * (hi - lo) + 1e-4,
                "range {range:?}: pixel ({x}, {y}) at ({gx:.2}, {gz:.2}): {got} vs {want}"
            );
        }
    }
    eprintln!("range {range:?}: centre {} (Lambert {lambert})", c[0]);
}

#[test]
fn point_light_falls_off_with_the_inverse_square() {
    check(None);
}

#[test]
fn point_light_range_window() {
    check(Some(3.0));
}
