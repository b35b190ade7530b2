//! Fixed seeds give bit-identical images; another seed gives another image (same AOVs).

mod common;

use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment};
use lucent_scene::Scene;

fn bits(c: &[[f32; 4]]) -> Vec<u32> {
    c.iter().flatten().map(|v| v.to_bits()).collect()
}

#[test]
fn same_seed_same_image_other_seed_other_image() {
    let ctx = common::context();
    let scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let camera = Camera::from_scene(&scene, 0).unwrap();
    let mut rig = common::Rig::new(&ctx, scene);
    let settings = PathTraceSettings {
        width: 48,
        height: 32,
        camera,
        environment: Environment::Sky,
        spp: 4,
        max_bounces: 6,
        seed: 1234,
        samples_per_batch: Some(2),
        ..Default::default()
    };
    let a = rig.render(&ctx, &settings);
    let b = rig.render(&ctx, &settings);
    assert_eq!(bits(&a.color), bits(&b.color), "same inputs, same bits");
    assert_eq!(a, b, "AOVs too");

    let other = rig.render(
        &ctx,
        &PathTraceSettings {
            seed: 4321,
            ..settings.clone()
        },
    );
    let differing = a
        .color
        .iter()
        .zip(&other.color)
        .filter(|(x, y)| x != y)
        .count();
    assert!(
        differing > a.color.len() / 4,
        "another seed changes the noise: {differing} pixels differ"
    );
    // The AOVs come from the un-jittered pixel-centre ray: independent of the seed.
    assert_eq!(a.id, other.id);
    assert_eq!(a.depth, other.depth);
    assert_eq!(a.normal, other.normal);

    // A different split into batches gives the same image up to float rounding of the
    // running mean.
    let one_batch = rig.render(
        &ctx,
        &PathTraceSettings {
            samples_per_batch: None,
            ..settings.clone()
        },
    );
    for (x, y) in a.color.iter().zip(&one_batch.color) {
        for k in 0..4 {
            assert!(
                (x[k] - y[k]).abs() <= 1e-5 * x[k].abs().max(1.0),
                "{x:?} vs {y:?}"
            );
        }
    }
    rig.destroy(&ctx);
    common::finish(ctx);
}
