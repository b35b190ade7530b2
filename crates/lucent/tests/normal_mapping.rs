//! Normal-mapped smooth metal in the path tracer: where the mapped normal would mirror the
//! view ray into the surface, the path goes on (the shading normal is bent toward the
//! geometric one) instead of ending black. Checked on NormalTangentTest, whose gold cells are
//! smooth metal, against the rasterizer on the same pixels.

use lucent_render::view::{Camera, Environment, Frame, NO_HIT};
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::Context;

const SIZE: (u32, u32) = (128, 96);

fn luminance(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

fn raster(ctx: &Context, gpu: &GpuScene, scene: &Scene, camera: Camera) -> Frame {
    let mut r = lucent_raster::RasterRenderer::new(ctx).expect("rasterizer");
    let settings = lucent_raster::RasterSettings {
        width: SIZE.0,
        height: SIZE.1,
        camera,
        environment: Environment::Sky,
        msaa_samples: 1,
    };
    let frame = r.render(ctx, gpu, scene, &settings).expect("raster render");
    r.destroy(ctx);
    frame
}

fn traced(ctx: &Context, gpu: &GpuScene, scene: &Scene, camera: Camera) -> Frame {
    let mut pt = lucent_pathtrace::PathTracer::new(ctx, gpu).expect("path tracer");
    let settings = lucent_pathtrace::PathTraceSettings {
        width: SIZE.0,
        height: SIZE.1,
        camera,
        environment: Environment::Sky,
        spp: 4,
        max_bounces: 4,
        seed: 3,
        ..Default::default()
    };
    let frame = pt
        .render(ctx, gpu, scene, &settings, &mut |_, _| {})
        .expect("path-traced render");
    pt.destroy(ctx);
    frame
}

/// Pixels both renderers see on the same surface where the rasterizer is lit (luminance
/// above 0.2) and the path tracer is not a tenth of that: (such pixels, compared pixels).
fn black_where_raster_is_lit(raster: &Frame, traced: &Frame) -> (usize, usize) {
    let (mut black, mut compared) = (0, 0);
    for i in 0..raster.color.len() {
        if raster.id[i] == NO_HIT || raster.id[i] != traced.id[i] {
            continue;
        }
        let lit = luminance(raster.color[i]);
        if lit <= 0.2 {
            continue;
        }
        compared += 1;
        if luminance(traced.color[i]) < 0.1 * lit {
            black += 1;
        }
    }
    (black, compared)
}

#[test]
fn normal_mapped_smooth_metal_is_not_black_in_the_path_tracer() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
        "lucent-normal-mapping",
    ));
    if !ctx.ray_tracing() {
        assert!(
            !lucent_testdata::data_required(),
            "the device has no ray tracing, which this test requires here"
        );
        eprintln!("skipped: the device has no ray tracing");
        return;
    }
    let path = &corpus.model("NormalTangentTest").path;
    let mut scene = Scene::load(path, &Default::default()).expect("loads");
    let camera = Camera::framing(&scene, SIZE.0 as f32 / SIZE.1 as f32);
    let gpu = GpuScene::new(&ctx, &mut scene).expect("GPU scene");
    let r = raster(&ctx, &gpu, &scene, camera);
    let t = traced(&ctx, &gpu, &scene, camera);
    gpu.destroy(&ctx);
    let (black, compared) = black_where_raster_is_lit(&r, &t);
    eprintln!("{black} of {compared} lit pixels are black in the path tracer");
    assert!(compared > 1000, "only {compared} pixels compared");
    // Noise at 4 spp darkens a few diffuse pixels; the metal crescents were hundreds.
    assert!(
        black * 200 < compared,
        "{black} of {compared} pixels lit in the rasterizer are black in the path tracer"
    );
    lucent_vk::testing::finish_clean(ctx);
}
