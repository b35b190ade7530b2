//! Transmission and volume in raster, against closed forms: a plane of smooth material with
//! ior 1 (so F0 = 0 and nothing bends) over an unlit backdrop of radiance b, under a uniform
//! white environment, seen head-on. A transmissive plane of base colour g shows g·b (what lies
//! behind, tinted), where the same plane without transmission is a diffuse surface showing g;
//! a volume of thickness t and attenuation colour c at distance d scales the transmitted light
//! by c^(t/d) per channel (Beer–Lambert).

mod common;

use common::{add_material, add_plane, ortho, px, settings, Rig};
use glam::Vec3;
use lucent_render::view::{Environment, Frame};
use lucent_scene::builder::{MeshData, ModelBuilder};
use lucent_scene::Trs;
use serde_json::{json, Value};

const BACKDROP: [f32; 3] = [0.2, 0.4, 0.6];
const GLASS: [f32; 3] = [1.0, 0.8, 0.5];

fn plane_with(extensions: Value) -> Frame {
    let mut b = ModelBuilder::new();
    let glass = add_material(
        &mut b,
        json!({
            "pbrMetallicRoughness": {
                "baseColorFactor": [GLASS[0], GLASS[1], GLASS[2], 1.0],
                "metallicFactor": 0.0, "roughnessFactor": 0.0
            },
            "extensions": extensions,
        }),
    );
    let backdrop = add_material(
        &mut b,
        json!({
            "pbrMetallicRoughness": { "baseColorFactor": [BACKDROP[0], BACKDROP[1], BACKDROP[2], 1.0] },
            "extensions": { "KHR_materials_unlit": {} },
        }),
    );
    let mesh = add_plane(&mut b, 2.0, Some(glass));
    let node = b.add_node("Glass", Some(mesh), Trs::default());
    let under = add_plane(&mut b, 4.0, Some(backdrop));
    let under = b.add_node(
        "Backdrop",
        Some(under),
        Trs {
            translation: [0.0, -0.5, 0.0],
            ..Trs::default()
        },
    );
    b.add_scene("S", &[node, under]);
    let mut rig = Rig::new(b.build());
    let camera = ortho(Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, 1.0);
    let frame = rig.render(&settings(16, 16, camera, Environment::Uniform([1.0; 3])));
    common::dump(&frame, "transmission");
    rig.finish();
    frame
}

fn centre(frame: &Frame) -> [f32; 3] {
    let c = frame.color[px(frame, 8, 8)];
    [c[0], c[1], c[2]]
}

const CLEAR: &str = "KHR_materials_transmission";

#[test]
fn transmission_shows_what_lies_behind_tinted_by_the_base_colour() {
    let opaque = centre(&plane_with(json!({ "KHR_materials_ior": { "ior": 1.0 } })));
    let clear = centre(&plane_with(json!({
        "KHR_materials_ior": { "ior": 1.0 },
        CLEAR: { "transmissionFactor": 1.0 },
    })));
    for k in 0..3 {
        let want = GLASS[k] * BACKDROP[k];
        assert!(
            (clear[k] - want).abs() < 0.02,
            "transmitted {clear:?}, want g·b"
        );
        assert!(
            (opaque[k] - GLASS[k]).abs() < 0.05,
            "opaque {opaque:?}, want g"
        );
    }
}

#[test]
fn volume_attenuates_by_beer_lambert_over_the_thickness() {
    let (t, d) = (0.5f32, 1.0f32);
    let c = [1.0f32, 0.5, 0.25];
    let thin = centre(&plane_with(json!({
        "KHR_materials_ior": { "ior": 1.0 },
        CLEAR: { "transmissionFactor": 1.0 },
    })));
    let thick = centre(&plane_with(json!({
        "KHR_materials_ior": { "ior": 1.0 },
        CLEAR: { "transmissionFactor": 1.0 },
        "KHR_materials_volume": {
            "thicknessFactor": t, "attenuationDistance": d, "attenuationColor": c
        },
    })));
    for k in 0..3 {
        let want = c[k].powf(t / d);
        let got = thick[k] / thin[k];
        assert!(
            (got - want).abs() < 0.02,
            "channel {k}: {got} vs c^(t/d) = {want}"
        );
    }
}

/// KHR_materials_dispersion: each channel reads the scene copy where the ior of its wavelength
/// refracts it, so a thick dispersive glass block in front of a striped backdrop changes the
/// image (identical renders, were the extension ignored).
#[test]
fn dispersion_refracts_each_channel_its_own_way() {
    let render = |dispersion: Option<f32>| {
        let mut b = ModelBuilder::new();
        let mut ext = json!({
            "KHR_materials_ior": { "ior": 1.5 },
            CLEAR: { "transmissionFactor": 1.0 },
            "KHR_materials_volume": { "thicknessFactor": 1.0 },
        });
        if let Some(d) = dispersion {
            ext["KHR_materials_dispersion"] = json!({ "dispersion": d });
        }
        let glass = add_material(
            &mut b,
            json!({
                "pbrMetallicRoughness": { "metallicFactor": 0.0, "roughnessFactor": 0.0 },
                "extensions": ext,
            }),
        );
        let geo = b.add_mesh_geometry(&MeshData::cuboid([0.6, 0.6, 0.6]));
        let block = b.add_mesh("Block", &[(geo, Some(glass))]);
        let mut roots = vec![b.add_node("Block", Some(block), Trs::default())];
        // Stripes of unlit colour behind it.
        for i in 0..8 {
            let c = if i % 2 == 0 {
                [1.0, 0.9, 0.2, 1.0]
            } else {
                [0.1, 0.2, 0.9, 1.0]
            };
            let m = add_material(
                &mut b,
                json!({
                    "pbrMetallicRoughness": { "baseColorFactor": c },
                    "extensions": { "KHR_materials_unlit": {} },
                }),
            );
            let geo = b.add_mesh_geometry(&MeshData::cuboid([0.1, 2.0, 0.05]));
            let mesh = b.add_mesh("Stripe", &[(geo, Some(m))]);
            roots.push(b.add_node(
                "Stripe",
                Some(mesh),
                Trs {
                    translation: [-0.7 + 0.2 * i as f32, 0.0, -1.5],
                    ..Trs::default()
                },
            ));
        }
        b.add_scene("S", &roots);
        let mut rig = Rig::new(b.build());
        let camera = lucent_render::view::Camera::look_at(
            Vec3::new(1.2, 0.8, 2.5),
            Vec3::new(0.0, 0.0, -0.5),
            0.7,
            0.05,
            Some(50.0),
        );
        let frame = rig.render(&settings(48, 48, camera, Environment::Uniform([0.5; 3])));
        rig.finish();
        frame
    };
    let plain = render(None);
    let dispersive = render(Some(3.0));
    let change =
        lucent_testdata::relative_change(&plain.color, &dispersive.color, |i| plain.id[i] == 0);
    assert!(
        change > lucent_testdata::LEAST_CHANGE,
        "dispersion changes the block by {change}"
    );
}
