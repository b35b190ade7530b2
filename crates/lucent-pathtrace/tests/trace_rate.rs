//! What a path costs must not depend on the order in which a file lists its triangles.
//! ToyCar's car body lists them in an order that jumps around the car; acceleration
//! structures built from that order (lavapipe's builder follows it) made every ray test most
//! of the mesh, and ToyCar traced about 100 times slower than DamagedHelmet. Lucent now hands
//! the builder every triangle list in spatial order (`lucent_scene::triangle_order`).
//!
//! The check is a ratio of two rates measured in the same run, at the same settings, with one
//! pipeline: ToyCar within 10× of DamagedHelmet (the defect was 100×; the two are within 2×
//! with it fixed), not a timing against a clock.

mod common;

use lucent_pathtrace::{PathTraceSettings, PathTracer};
use lucent_render::view::{Camera, Environment, NO_HIT};
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::Context;

/// Paths per second of a framed render of `name` (after a warm-up render), with `pt`.
fn rate(
    ctx: &Context,
    pt: &mut Option<PathTracer>,
    corpus: &lucent_testdata::Corpus,
    name: &str,
) -> f64 {
    let mut scene = Scene::load(&corpus.model(name).path, &Default::default()).expect("loads");
    let gpu = GpuScene::new(ctx, &mut scene).expect("GPU scene");
    let pt = pt.get_or_insert_with(|| PathTracer::new(ctx, &gpu).expect("path tracer"));
    let settings = PathTraceSettings {
        width: 48,
        height: 48,
        camera: Camera::framing(&scene, 1.0),
        environment: Environment::Sky,
        spp: 2,
        max_bounces: 4,
        ..Default::default()
    };
    let mut render = |spp| {
        let s = PathTraceSettings {
            spp,
            ..settings.clone()
        };
        let frame = pt
            .render(ctx, &gpu, &scene, &s, &mut |_, _| {})
            .expect("render");
        common::assert_frame_sane(&frame, &s);
        frame
    };
    render(1);
    let frame = render(settings.spp);
    common::dump(&frame, name);
    let covered = frame.id.iter().filter(|&&id| id != NO_HIT).count();
    assert!(
        covered > 300,
        "{name}: the framed model covers only {covered} pixels"
    );
    let rate = pt.last_stats().samples_per_second;
    gpu.destroy(ctx);
    common::assert_clean_so_far(ctx);
    rate
}

#[test]
fn toy_car_traces_at_a_rate_within_10x_of_damaged_helmet() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = common::context();
    if !ctx.ray_tracing() {
        assert!(
            !lucent_testdata::data_required(),
            "the device has no ray tracing, which this test requires here"
        );
        eprintln!("skipped: the device has no ray tracing");
        return;
    }
    let mut pt = None;
    let helmet = rate(&ctx, &mut pt, &corpus, "DamagedHelmet");
    let car = rate(&ctx, &mut pt, &corpus, "ToyCar");
    eprintln!("samples/s: DamagedHelmet {helmet:.0}, ToyCar {car:.0}");
    assert!(
        car * 10.0 > helmet,
        "ToyCar traces at {car:.0} samples/s, DamagedHelmet at {helmet:.0}: more than 10x slower"
    );
    if let Some(pt) = pt {
        pt.destroy(&ctx);
    }
    common::finish(ctx);
}
