//! Normal mapping in both renderers, on NormalTangentTest (no TANGENT attribute, so Lucent
//! generates the tangents):
//! - each normal-mapped quad shades like the real geometry it was baked from, which sits
//!   beside it: the normal AOVs of the twin cells agree (a flipped bitangent mirrors them);
//! - normal-mapped smooth metal in the path tracer: where the mapped normal would mirror the
//!   view ray into the surface, the path goes on (the shading normal is bent toward the
//!   geometric one) instead of ending black, checked against the rasterizer on the same
//!   pixels.

use glam::{Mat4, Vec3};
use lucent_render::view::{Camera, Environment, Frame, Projection, NO_HIT};
use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::Context;

const SIZE: (u32, u32) = (128, 96);

fn context() -> Option<Context> {
    let ctx = lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
        "lucent-normal-mapping",
    ));
    if !ctx.ray_tracing() {
        assert!(
            !lucent_testdata::data_required(),
            "the device has no ray tracing, which this test requires here"
        );
        eprintln!("skipped: the device has no ray tracing");
        return None;
    }
    Some(ctx)
}

fn luminance(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

fn raster(ctx: &Context, gpu: &GpuScene, scene: &Scene, camera: Camera, size: (u32, u32)) -> Frame {
    let mut r = lucent_raster::RasterRenderer::new(ctx).expect("rasterizer");
    let settings = lucent_raster::RasterSettings {
        width: size.0,
        height: size.1,
        camera,
        environment: Environment::Sky,
        msaa_samples: 1,
        shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
    };
    let frame = r.render(ctx, gpu, scene, &settings).expect("raster render");
    r.destroy(ctx);
    frame
}

fn traced(
    ctx: &Context,
    gpu: &GpuScene,
    scene: &Scene,
    camera: Camera,
    size: (u32, u32),
    spp: u32,
) -> Frame {
    let mut pt = lucent_pathtrace::PathTracer::new(ctx, gpu).expect("path tracer");
    let settings = lucent_pathtrace::PathTraceSettings {
        width: size.0,
        height: size.1,
        camera,
        environment: Environment::Sky,
        spp,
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
    let Some(ctx) = context() else {
        return;
    };
    let path = &corpus.model("NormalTangentTest").path;
    let mut scene = Scene::load(path, &Default::default()).expect("loads");
    let camera = Camera::framing(&scene, SIZE.0 as f32 / SIZE.1 as f32);
    let gpu = GpuScene::new(&ctx, &mut scene).expect("GPU scene");
    let r = raster(&ctx, &gpu, &scene, camera, SIZE);
    let t = traced(&ctx, &gpu, &scene, camera, SIZE, 4);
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

/// NormalTangentTest's layout: 3 columns × 5 rows of pairs of 0.3 × 0.3 cells facing +Z. The
/// left cell of a pair is real geometry (bumps and bowls), the right one, 0.32 further along
/// +X, a flat quad whose normal map was baked from it, its UV island rotated or mirrored
/// differently in each pair. Lower-left corners of the geometry cells:
const CELL_X: [f32; 3] = [-1.11, -0.31, 0.49];
const CELL_Y: [f32; 5] = [-0.95, -0.55, -0.15, 0.25, 0.65];
const CELL: f32 = 0.3;
const TWIN_OFFSET: f32 = 0.32;
/// World units per pixel of the front view: the twin offset is a whole number of pixels.
const PIXEL: f32 = 0.01;
const FRONT: u32 = 256;
const FRONT_CENTRE: [f32; 2] = [0.0, -0.125];

/// An orthographic camera looking down −Z at the model, one pixel `PIXEL` wide.
fn front_camera() -> Camera {
    let half = FRONT as f32 * PIXEL * 0.5;
    Camera {
        world_from_camera: Mat4::from_translation(Vec3::new(FRONT_CENTRE[0], FRONT_CENTRE[1], 2.0)),
        projection: Projection::Orthographic {
            xmag: half,
            ymag: half,
            znear: 0.5,
            zfar: 4.0,
        },
    }
}

/// The pixel whose centre is nearest world point (x, y) in the front view.
fn front_pixel(x: f32, y: f32) -> (i64, i64) {
    let half = FRONT as f32 * PIXEL * 0.5;
    let col = (x - FRONT_CENTRE[0] + half) / PIXEL - 0.5;
    let row = (FRONT_CENTRE[1] + half - y) / PIXEL - 0.5;
    (col.round() as i64, row.round() as i64)
}

fn angle_deg(a: [f32; 3], b: [f32; 3]) -> f32 {
    let (a, b) = (Vec3::from(a).normalize(), Vec3::from(b).normalize());
    a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Per pair of cells: the mean angle between the normal AOV of a geometry-cell pixel and of
/// the pixel `TWIN_OFFSET` to its right, and the mean tilt of the geometry's normals away from
/// +Z (how much there is to get wrong), over the cells' interiors.
fn twin_errors(frame: &Frame) -> Vec<(f32, f32)> {
    let offset = (TWIN_OFFSET / PIXEL).round() as i64;
    // Two pixels in from each edge: the quads' borders and the bowls' rims do not match.
    let margin = 2;
    let mut out = Vec::new();
    for &y0 in &CELL_Y {
        for &x0 in &CELL_X {
            let (c0, r1) = front_pixel(x0, y0);
            let (c1, r0) = front_pixel(x0 + CELL, y0 + CELL);
            let (mut error, mut tilt, mut n) = (0.0f64, 0.0f64, 0usize);
            for row in r0 + margin..=r1 - margin {
                for col in c0 + margin..=c1 - margin {
                    let i = (row * FRONT as i64 + col) as usize;
                    let j = i + offset as usize;
                    assert!(
                        frame.id[i] != NO_HIT && frame.id[j] != NO_HIT,
                        "the front view misses cell ({x0}, {y0}) at pixel ({col}, {row})"
                    );
                    error += f64::from(angle_deg(frame.normal[i], frame.normal[j]));
                    tilt += f64::from(angle_deg(frame.normal[i], [0.0, 0.0, 1.0]));
                    n += 1;
                }
            }
            assert!(n > 400, "cell ({x0}, {y0}): only {n} pixels");
            out.push(((error / n as f64) as f32, (tilt / n as f64) as f32));
        }
    }
    out
}

fn assert_twins_agree(renderer: &str, frame: &Frame) {
    let errors = twin_errors(frame);
    for (k, (error, tilt)) in errors.iter().enumerate() {
        eprintln!("{renderer} pair {k}: mean error {error:.2}°, geometry tilt {tilt:.2}°");
    }
    for (k, (error, tilt)) in errors.iter().enumerate() {
        // Enough relief that a mirrored frame could not pass unnoticed.
        assert!(
            *tilt > 10.0,
            "{renderer} pair {k}: the geometry is flat ({tilt:.2}°)"
        );
        assert!(
            *error < 5.0,
            "{renderer} pair {k}: the normal-mapped quad is {error:.2}° off its geometry \
             (mean over the cell; geometry tilt {tilt:.2}°)"
        );
    }
}

#[test]
fn normal_mapped_quads_with_generated_tangents_match_their_geometry_in_both_renderers() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let Some(ctx) = context() else {
        return;
    };
    let path = &corpus.model("NormalTangentTest").path;
    let mut scene = Scene::load(path, &Default::default()).expect("loads");
    let generated = (0..scene.render_primitives().len())
        .filter_map(|i| scene.generated_geometry(i))
        .any(|g| g.generated_tangents);
    assert!(generated, "NormalTangentTest's tangents must be generated");
    let gpu = GpuScene::new(&ctx, &mut scene).expect("GPU scene");
    let camera = front_camera();
    let size = (FRONT, FRONT);
    let r = raster(&ctx, &gpu, &scene, camera, size);
    let t = traced(&ctx, &gpu, &scene, camera, size, 1);
    gpu.destroy(&ctx);
    assert_twins_agree("raster", &r);
    assert_twins_agree("path tracer", &t);
    lucent_vk::testing::finish_clean(ctx);
}
