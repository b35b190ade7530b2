//! A model's scale must not change what a path costs. ToyCar is modelled in units of about
//! 100 under a 0.0001 scale, so the whole car is 4 cm across; it used to trace three orders of
//! magnitude slower than every other model. Its rate is compared with DamagedHelmet's
//! (similar triangle counts) at the same settings in the same run: a ratio of two rates,
//! not a timing.

mod common;

use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment};
use lucent_scene::Scene;

/// Paths per second of a framed render of `name` (after a warm-up render).
fn rate(ctx: &lucent_vk::Context, corpus: &lucent_testdata::Corpus, name: &str) -> f64 {
    let scene = Scene::load(&corpus.model(name).path, &Default::default()).expect("loads");
    let camera = Camera::framing(&scene, 1.0);
    let mut rig = common::Rig::new(ctx, scene);
    let settings = PathTraceSettings {
        width: 48,
        height: 48,
        camera,
        environment: Environment::Sky,
        spp: 2,
        max_bounces: 4,
        ..Default::default()
    };
    rig.render(
        ctx,
        &PathTraceSettings {
            spp: 1,
            ..settings.clone()
        },
    );
    let frame = rig.render(ctx, &settings);
    common::dump(&frame, name);
    let hit = frame
        .id
        .iter()
        .filter(|&&id| id != lucent_render::view::NO_HIT);
    assert!(
        hit.count() > 200,
        "{name}: the framed model covers too little"
    );
    let rate = rig.pt.last_stats().samples_per_second;
    common::assert_clean_so_far(ctx);
    rig.destroy(ctx);
    rate
}

#[test]
fn a_tiny_scaled_model_traces_at_a_rate_like_any_other() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = common::context();
    let helmet = rate(&ctx, &corpus, "DamagedHelmet");
    let car = rate(&ctx, &corpus, "ToyCar");
    eprintln!("samples/s: DamagedHelmet {helmet:.0}, ToyCar {car:.0}");
    assert!(
        car * 10.0 > helmet,
        "ToyCar traces at {car:.0} samples/s, DamagedHelmet at {helmet:.0}: more than 10x slower"
    );
    common::finish(ctx);
}
