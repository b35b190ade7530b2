//! Furnace tests: a sphere inside a uniform environment, no lights.
//!
//! Derivation of the expected value. A convex object sees nothing but the environment from
//! any of its points: every ray leaving its surface escapes. So the radiance reflected toward
//! the camera at a point whose normal makes cos θ = μ with the view is
//!     L(μ) = ∫ f(v, l) cos θ_l L_env dω_l = L_env · E(μ),
//! the BSDF's directional albedo E(μ), whatever the number of bounces: with 32 allowed
//! bounces the answer is still one bounce, which also means Russian roulette (which only
//! starts at bounce 3) cannot bias it — and with L_env = 1 the image *is* E(μ).
//!
//! For an ideal Lambertian white sphere E = 1 (the classic furnace: the object vanishes), and
//! for albedo a, E = a. Lucent's material model is glTF's metallic-roughness BSDF, shared with
//! the rasterizer: Lambert × (1 − F) plus single-scattering GGX, with F0 = 0.04 for a
//! dielectric. It is not exactly energy conserving: single-scattering GGX loses energy at
//! roughness 1 and the (1 − F) factor removes what the specular lobe does not return. So the
//! test compares each pixel with E(μ) of *that* BSDF, integrated numerically on the CPU
//! (`common::directional_albedo`) at the pixel's AOV normal (each interior pixel within 8 %
//! at 64 spp, the mean within 1 %), and separately checks how close
//! to the ideal 1 (or a) the image is: within 4 % on average for the white sphere.

mod common;

use glam::{Mat4, Vec3};
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment, Projection, NO_HIT};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;

const SIZE: u32 = 32;
const SPP: u32 = 64;

fn sphere_scene(albedo: f32) -> Scene {
    let mut b = ModelBuilder::new();
    let mat = b.add_material("Diffuse", [albedo, albedo, albedo, 1.0], 0.0, 1.0);
    let geo = b.add_mesh_geometry(&common::uv_sphere(1.0, 48, 96));
    let mesh = b.add_mesh("Sphere", &[(geo, Some(mat))]);
    let node = b.add_node("Sphere", Some(mesh), Trs::default());
    b.add_scene("Furnace", &[node]);
    Scene::new(b.build()).unwrap()
}

fn ortho_camera() -> Camera {
    Camera {
        world_from_camera: Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0)),
        projection: Projection::Orthographic {
            xmag: 1.1,
            ymag: 1.1,
            znear: 0.1,
            zfar: 10.0,
        },
    }
}

/// The white furnace (uniform environment 1) through the orthographic camera, 32 bounces.
fn furnace_settings(spp: u32, seed: u32) -> PathTraceSettings {
    PathTraceSettings {
        width: SIZE,
        height: SIZE,
        camera: ortho_camera(),
        environment: Environment::Uniform([1.0, 1.0, 1.0]),
        spp,
        max_bounces: 32,
        firefly_clamp: None,
        seed,
        samples_per_batch: None,
        time_limit: None,
    }
}

struct Outcome {
    mean: f32,
    mean_expected: f32,
    worst: f32,
}

fn furnace(albedo: f32) -> Outcome {
    let ctx = common::context();
    let mut rig = common::Rig::new(&ctx, sphere_scene(albedo));
    let settings = furnace_settings(SPP, 7);
    let frame = rig.render(&ctx, &settings);
    common::dump(&frame, &format!("furnace-{albedo}"));

    // E(μ) tabulated at 65 values of μ, interpolated linearly.
    let table: Vec<f32> = (0..=64)
        .map(|i| common::directional_albedo(albedo, 0.0, 1.0, (i as f32 / 64.0).max(1e-3)))
        .collect();
    let expected = |mu: f32| {
        let x = mu.clamp(0.0, 1.0) * 64.0;
        let i = (x as usize).min(63);
        let t = x - i as f32;
        table[i] * (1.0 - t) + table[i + 1] * t
    };
    let (mut sum, mut sum_expected, mut n, mut worst) = (0.0, 0.0, 0, 0f32);
    for (i, c) in frame.color.iter().enumerate() {
        if frame.id[i] == NO_HIT {
            // Background: the environment itself.
            if c[3] == 0.0 {
                assert!(
                    c[..3].iter().all(|v| (v - 1.0).abs() < 1e-6),
                    "background pixel {i}: {c:?}"
                );
            }
            continue;
        }
        // Skip the silhouette: pixels partly covered, or seen at grazing angles where the
        // footprint spans very different μ.
        let mu = frame.normal[i][2];
        if c[3] < 1.0 || mu < 0.35 {
            continue;
        }
        let want = expected(mu);
        for (k, v) in c[..3].iter().enumerate() {
            let rel = (v - want).abs() / want;
            worst = worst.max(rel);
            assert!(
                rel < 0.08,
                "albedo {albedo}: pixel {i} (μ {mu:.3}) channel {k}: {v} vs E(μ) {want}"
            );
        }
        sum += c[0];
        sum_expected += want;
        n += 1;
    }
    assert!(n > 300, "{n} interior pixels");
    let out = Outcome {
        mean: sum / n as f32,
        mean_expected: sum_expected / n as f32,
        worst,
    };
    eprintln!(
        "albedo {albedo}: {n} px, mean {:.4}, mean E(μ) {:.4}, worst pixel {:.2} %",
        out.mean,
        out.mean_expected,
        out.worst * 100.0
    );
    assert!(
        (out.mean - out.mean_expected).abs() / out.mean_expected < 0.01,
        "mean {} vs {}",
        out.mean,
        out.mean_expected
    );
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
    out
}

#[test]
fn white_sphere_in_a_white_furnace() {
    let o = furnace(1.0);
    // The ideal answer is 1; the shared material model keeps 96-100 % of it here.
    assert!((o.mean - 1.0).abs() < 0.04, "white furnace mean {}", o.mean);
}

#[test]
fn grey_sphere_reflects_its_albedo() {
    let o = furnace(0.5);
    // Ideal Lambert would give exactly 0.5; the specular layer (F0 = 0.04, not scaled by the
    // albedo) adds a few percent.
    assert!((o.mean - 0.5).abs() < 0.05, "grey furnace mean {}", o.mean);
}

// --- The extensions' layers ---------------------------------------------------------------
//
// A layer over the base may only redistribute or lose energy: in the white furnace the pixels
// of a layered white sphere stay at or below 1 (within the noise of 64 spp), and the
// configurations that lose nothing by construction stay near 1. The bounds, per case:
// - specular factor 0 turns the specular lobe off and leaves pure Lambert with (1 - max F)
//   = 1: exactly 1 (the classic furnace, the sphere vanishes) — within 1 %; so does diffuse
//   transmission on it, which sends part of that Lambert lobe through the surface;
// - a clear coat over white Lambert reflects Fc and passes 1 - Fc(n.v) to a base that returns
//   96-100 % (the test above): between 0.9 and 1;
// - a white sheen over white Lambert scales the base by 1 - E(n.v) and adds the sheen's E:
//   between 0.85 and 1 (its visibility term is an approximation that loses some);
// - a thin film on white metal replaces F by the film's reflectance, at most 1: below 1;
// - anisotropic white metal is single-scattering GGX with a wider lobe: below 1, and at the
//   sphere's centre equal to the lobe's albedo integrated on the CPU.

fn layered_sphere_scene(material: serde_json::Value) -> Scene {
    let mut b = ModelBuilder::new();
    let mat = common::add_material_json(&mut b, material);
    let geo = b.add_mesh_geometry(&common::uv_sphere(1.0, 48, 96));
    let mesh = b.add_mesh("Sphere", &[(geo, Some(mat))]);
    let node = b.add_node("Sphere", Some(mesh), Trs::default());
    b.add_scene("Furnace", &[node]);
    Scene::new(b.build()).unwrap()
}

/// Mean and 98th-percentile luminance of a layered sphere's interior pixels in the white
/// furnace (a percentile rather than the brightest pixel, which is one noise sample).
fn layered_furnace(name: &str, material: serde_json::Value) -> (f32, f32) {
    layered_furnace_at(name, material, SPP)
}

fn layered_furnace_at(name: &str, material: serde_json::Value, spp: u32) -> (f32, f32) {
    let ctx = common::context();
    let mut rig = common::Rig::new(&ctx, layered_sphere_scene(material));
    let settings = furnace_settings(spp, 11);
    let frame = rig.render(&ctx, &settings);
    common::dump(&frame, &format!("furnace-{name}"));
    let mut lums = Vec::new();
    for (i, c) in frame.color.iter().enumerate() {
        if frame.id[i] == NO_HIT || c[3] < 1.0 || frame.normal[i][2] < 0.35 {
            continue;
        }
        lums.push(common::luminance(*c));
    }
    assert!(lums.len() > 300, "{name}: {} interior pixels", lums.len());
    lums.sort_by(f32::total_cmp);
    let bright = lums[lums.len() * 98 / 100];
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
    let mean = lums.iter().sum::<f32>() / lums.len() as f32;
    eprintln!("{name}: mean {mean:.4}, 98th percentile {bright:.4}");
    (mean, bright)
}

fn white_dielectric(extensions: serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 1},
        "extensions": extensions,
    })
}

/// Noise allowance of the 98th percentile at 64 spp (single pixels of the base furnace test
/// above stay within 8 %).
const NOISE: f32 = 0.05;

#[test]
fn specular_factor_zero_leaves_an_ideal_lambert_sphere() {
    let (mean, bright) = layered_furnace(
        "specular0",
        white_dielectric(serde_json::json!({"KHR_materials_specular": {"specularFactor": 0}})),
    );
    assert!((mean - 1.0).abs() < 0.01, "mean {mean}");
    assert!(bright < 1.0 + NOISE, "98th percentile {bright}");
}

/// Diffuse transmission on the same ideal Lambert sphere (specular off) only moves energy to
/// the other side: half transmitted in, then out through the far side, half reflected — all
/// of it leaves, so the sphere still vanishes (within 1 %).
#[test]
fn diffuse_transmission_moves_energy_and_loses_none() {
    let (mean, bright) = layered_furnace_at(
        "diffuse-transmission",
        white_dielectric(serde_json::json!({
            "KHR_materials_specular": {"specularFactor": 0},
            "KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.5},
        })),
        // Paths that go in walk about inside before they leave: noisier pixels than one
        // bounce (about twice the spread at 64 spp), so 16 times the samples to keep the
        // same noise allowance with room to spare.
        16 * SPP,
    );
    assert!((mean - 1.0).abs() < 0.01, "mean {mean}");
    assert!(bright < 1.0 + NOISE, "98th percentile {bright}");
}

#[test]
fn a_clear_coat_adds_no_energy() {
    let (mean, bright) = layered_furnace(
        "clearcoat",
        white_dielectric(serde_json::json!({"KHR_materials_clearcoat": {
            "clearcoatFactor": 1, "clearcoatRoughnessFactor": 0.3}})),
    );
    assert!((0.9..=1.0).contains(&mean), "mean {mean}");
    assert!(bright < 1.0 + NOISE, "98th percentile {bright}");
}

#[test]
fn a_sheen_adds_no_energy() {
    let (mean, bright) = layered_furnace(
        "sheen",
        white_dielectric(serde_json::json!({"KHR_materials_sheen": {
            "sheenColorFactor": [1, 1, 1], "sheenRoughnessFactor": 0.5}})),
    );
    assert!((0.85..=1.0).contains(&mean), "mean {mean}");
    assert!(bright < 1.0 + NOISE, "98th percentile {bright}");
}

#[test]
fn a_thin_film_on_metal_adds_no_energy() {
    let (mean, bright) = layered_furnace(
        "iridescence",
        serde_json::json!({
            "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1, "roughnessFactor": 0.4},
            "extensions": {"KHR_materials_iridescence": {"iridescenceFactor": 1, "iridescenceThicknessMaximum": 400}},
        }),
    );
    assert!(mean <= 1.0, "mean {mean}");
    assert!(bright < 1.0 + NOISE, "98th percentile {bright}");
}

/// E(n.v = 1) of white anisotropic GGX metal (F = 1): ∫ D(h) V(v, l) (n.l) dω_l over the
/// hemisphere, with the spec's D and height-correlated V for alpha_t along x and alpha_b along
/// y, integrated on a (θ, φ) grid. At normal incidence the result does not depend on where
/// the tangent points, so it holds for the sphere's centre whatever its tangent frame.
fn anisotropic_albedo_at_normal_incidence(at: f64, ab: f64) -> f64 {
    let (steps_t, steps_p) = (600, 600);
    let (dt, dp) = (
        std::f64::consts::FRAC_PI_2 / steps_t as f64,
        2.0 * std::f64::consts::PI / steps_p as f64,
    );
    let mut sum = 0.0;
    for i in 0..steps_t {
        let theta = (i as f64 + 0.5) * dt;
        let (st, ct) = theta.sin_cos();
        for j in 0..steps_p {
            let phi = (j as f64 + 0.5) * dp;
            let l = [st * phi.cos(), st * phi.sin(), ct];
            let h = {
                let v = [l[0], l[1], l[2] + 1.0];
                let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                [v[0] / n, v[1] / n, v[2] / n]
            };
            let x = (h[0] / at).powi(2) + (h[1] / ab).powi(2) + h[2] * h[2];
            let d = 1.0 / (std::f64::consts::PI * at * ab * x * x);
            let gv = l[2]; // n.l * |(0, 0, n.v)| with n.v = 1
            let gl = ((at * l[0]).powi(2) + (ab * l[1]).powi(2) + l[2] * l[2]).sqrt();
            let vis = 0.5 / (gv + gl);
            sum += d * vis * l[2] * st * dt * dp;
        }
    }
    sum
}

#[test]
fn anisotropic_metal_matches_its_albedo_and_adds_no_energy() {
    // Strength 0.8 at roughness 0.3: alpha_b = 0.09, alpha_t = mix(0.09, 1, 0.64).
    let (alpha, strength) = (0.09f64, 0.8f64);
    let at = alpha + (1.0 - alpha) * strength * strength;
    let expected = anisotropic_albedo_at_normal_incidence(at, alpha) as f32;
    let ctx = common::context();
    let material = serde_json::json!({
        "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 1, "roughnessFactor": 0.3},
        "extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": strength}},
    });
    let mut rig = common::Rig::new(&ctx, layered_sphere_scene(material));
    let settings = furnace_settings(256, 5);
    let frame = rig.render(&ctx, &settings);
    common::dump(&frame, "furnace-anisotropy");
    let (mut centre, mut n, mut all, mut m) = (0.0, 0, 0.0, 0);
    for (i, c) in frame.color.iter().enumerate() {
        if frame.id[i] == NO_HIT || c[3] < 1.0 {
            continue;
        }
        let l = common::luminance(*c);
        if frame.normal[i][2] > 0.97 {
            centre += l;
            n += 1;
        }
        if frame.normal[i][2] > 0.35 {
            all += l;
            m += 1;
        }
    }
    assert!(n >= 8, "{n} centre pixels");
    let (centre, mean) = (centre / n as f32, all / m as f32);
    eprintln!("anisotropy: centre {centre:.4} (E(1) = {expected:.4}, {n} px), mean {mean:.4}");
    assert!(
        (centre - expected).abs() < 0.03 * expected,
        "centre {centre} vs {expected}"
    );
    assert!(mean <= 1.0, "mean {mean}");
    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
}
