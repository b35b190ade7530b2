//! KHR_materials_volume in the path tracer: a transmissive sphere bounds an absorbing medium.
//!
//! With ior 1 nothing refracts and the Fresnel term vanishes at normal incidence (F0 = 0), so
//! a camera ray through the sphere at distance ρ from its centre (radius 1, orthographic view)
//! travels the chord 2·sqrt(1 − ρ²) inside, and Beer–Lambert says it keeps
//! exp(−σ · chord) of the white environment behind, with σ = −ln(attenuationColor) /
//! attenuationDistance. The expected value comes from that formula, not from the renderer.

mod common;

use glam::{Mat4, Vec3};
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment, Projection, NO_HIT};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;

const SIZE: u32 = 32;
const HALF: f32 = 1.1;

fn glass_sphere(ior: f32, volume: serde_json::Value) -> Scene {
    let mut b = ModelBuilder::new();
    let mat = common::add_material_json(
        &mut b,
        serde_json::json!({
            "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 0},
            "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1},
                "KHR_materials_ior": {"ior": ior},
                "KHR_materials_volume": volume,
            },
        }),
    );
    let geo = b.add_mesh_geometry(&common::uv_sphere(1.0, 64, 128));
    let mesh = b.add_mesh("Sphere", &[(geo, Some(mat))]);
    let node = b.add_node("Sphere", Some(mesh), Trs::default());
    b.add_scene("Volume", &[node]);
    Scene::new(b.build()).unwrap()
}

/// The white furnace through an orthographic camera; `spp` samples. A sample that picks the
/// (nearly zero) reflection lobe instead of transmission costs its pixel 1/spp of the
/// transmitted light: 64 keeps that under the tolerances below.
fn settings(spp: u32) -> PathTraceSettings {
    PathTraceSettings {
        width: SIZE,
        height: SIZE,
        camera: Camera {
            world_from_camera: Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0)),
            projection: Projection::Orthographic {
                xmag: HALF,
                ymag: HALF,
                znear: 0.1,
                zfar: 10.0,
            },
        },
        environment: Environment::Uniform([1.0, 1.0, 1.0]),
        spp,
        max_bounces: 32,
        firefly_clamp: None,
        seed: 9,
        samples_per_batch: None,
        time_limit: None,
    }
}

#[test]
fn a_volume_absorbs_along_the_chord_as_beer_lambert_says() {
    let colour = [0.5f32, 0.25, 0.8];
    let distance = 2.0f32;
    let ctx = common::context();
    let volume = serde_json::json!({
        "thicknessFactor": 1, "attenuationColor": colour, "attenuationDistance": distance});
    let mut rig = common::Rig::new(&ctx, glass_sphere(1.0, volume));
    let settings = settings(64);
    let frame = rig.render(&ctx, &settings);
    common::dump(&frame, "volume");
    let mut checked = 0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            let px = ((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) * HALF;
            let py = ((y as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) * HALF;
            let rho = (px * px + py * py).sqrt();
            // Away from the rim, where the polygonal sphere and Fresnel differ from the ideal.
            if rho > 0.5 {
                continue;
            }
            assert_ne!(frame.id[i], NO_HIT, "pixel {x},{y} misses the sphere");
            let chord = 2.0 * (1.0 - rho * rho).sqrt();
            for (k, c) in colour.iter().enumerate() {
                let sigma = -c.ln() / distance;
                let want = (-sigma * chord).exp();
                let got = frame.color[i][k];
                assert!(
                    (got - want).abs() < 0.03,
                    "pixel {x},{y} (ρ {rho:.2}) channel {k}: {got} vs exp(−σ·{chord:.3}) = {want}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} pixels checked");
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
}

/// Clear glass (ior 1.5, no absorption) refracts, reflects and totally internally reflects,
/// but absorbs nothing: in the white furnace every path leaves with all its energy, so the
/// sphere vanishes (the mean of its pixels within 3 % of 1).
#[test]
fn clear_refracting_glass_vanishes_in_the_furnace() {
    let ctx = common::context();
    let mut rig = common::Rig::new(
        &ctx,
        glass_sphere(1.5, serde_json::json!({"thicknessFactor": 1})),
    );
    let frame = rig.render(&ctx, &settings(64));
    common::dump(&frame, "glass");
    let lums: Vec<f32> = (0..frame.color.len())
        .filter(|&i| frame.id[i] != NO_HIT && frame.color[i][3] == 1.0)
        .map(|i| common::luminance(frame.color[i]))
        .collect();
    assert!(lums.len() > 300, "{} covered pixels", lums.len());
    let mean = lums.iter().sum::<f32>() / lums.len() as f32;
    eprintln!("glass: mean {mean:.4} over {} px", lums.len());
    assert!((mean - 1.0).abs() < 0.03, "mean {mean}");
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
}

fn dispersive_sphere(dispersion: f32) -> Scene {
    let mut scene = glass_sphere(1.5, serde_json::json!({"thicknessFactor": 1}));
    let mut model = scene.model().clone();
    if dispersion > 0.0 {
        let ext = model.doc.materials[0]
            .extensions
            .get_or_insert_with(Default::default);
        ext.insert(
            "KHR_materials_dispersion".to_owned(),
            serde_json::json!({ "dispersion": dispersion }),
        );
    }
    scene = Scene::new(model).unwrap();
    scene
}

/// KHR_materials_dispersion: each channel refracts by the ior of its wavelength, and a path
/// carries one channel from its first dispersive refraction on (weighted 3). Absorbing nothing,
/// the dispersive sphere still vanishes in the white furnace, in every channel; under the sky
/// (which varies with direction) the wavelength-dependent bending changes the image.
#[test]
fn dispersive_glass_keeps_every_channel_and_splits_the_sky() {
    let ctx = common::context();
    let furnace = settings(64);
    let mut rig = common::Rig::new(&ctx, dispersive_sphere(1.0));
    let frame = rig.render(&ctx, &furnace);
    common::dump(&frame, "dispersion");
    let covered: Vec<usize> = (0..frame.color.len())
        .filter(|&i| frame.id[i] != NO_HIT && frame.color[i][3] == 1.0)
        .collect();
    assert!(covered.len() > 300, "{} covered pixels", covered.len());
    for k in 0..3 {
        let mean = covered.iter().map(|&i| frame.color[i][k]).sum::<f32>() / covered.len() as f32;
        assert!((mean - 1.0).abs() < 0.03, "channel {k}: mean {mean}");
    }
    rig.destroy(&ctx);
    let sky = PathTraceSettings {
        environment: Environment::Sky,
        ..furnace
    };
    let mut frames = Vec::new();
    for dispersion in [0.0, 1.0] {
        let mut rig = common::Rig::new(&ctx, dispersive_sphere(dispersion));
        frames.push(rig.render(&ctx, &sky));
        rig.destroy(&ctx);
    }
    let change = lucent_testdata::relative_change(&frames[0].color, &frames[1].color, |i| {
        frames[0].id[i] != NO_HIT
    });
    assert!(
        change > lucent_testdata::LEAST_CHANGE,
        "dispersion changes the image by {change}"
    );
    common::assert_clean_so_far(&ctx);
    common::finish(ctx);
}
