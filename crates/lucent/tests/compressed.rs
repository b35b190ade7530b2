//! Compressed and alternative-format data reaches the GPU decoded: a quad textured through
//! `EXT_texture_webp` renders exactly as the same quad with the PNG does (and one whose
//! WebP is used beside a PNG fallback, too), and a model compressed with
//! `EXT_meshopt_compression` renders exactly as its encoder's uncompressed copy, and the Box
//! compressed with `KHR_draco_mesh_compression` (required, no fallback) as the Box does,
//! within Draco's quantization, and a quad whose texture is a Basis Universal KTX2
//! (`KHR_texture_basisu`, UASTC) as the quad with the PNG it was encoded from. Fixtures: `tests/data/compressed` (see its README).

use std::path::PathBuf;

use lucent_render::view::{Camera, Environment, Frame};
use lucent_render::GpuScene;
use lucent_scene::codecs::meshopt;
use lucent_scene::{LoadOptions, Scene};
use lucent_vk::Context;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/compressed")
        .join(name)
}

fn context() -> Context {
    lucent_vk::testing::validated_context(lucent_vk::testing::validated_config("lucent-tests"))
}

/// The raster frame of a scene from a fixed camera, and the GPU mirror's warnings.
fn render(
    ctx: &Context,
    raster: &mut lucent_raster::RasterRenderer,
    mut scene: Scene,
    camera: Camera,
) -> (Frame, Vec<String>) {
    let gpu = GpuScene::new(ctx, &mut scene).unwrap();
    let settings = lucent_raster::RasterSettings {
        width: 48,
        height: 48,
        camera,
        environment: Environment::Sky,
        msaa_samples: 1,
        shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
    };
    let frame = raster.render(ctx, &gpu, &scene, &settings).unwrap();
    let warnings = gpu.warnings().to_vec();
    gpu.destroy(ctx);
    (frame, warnings)
}

fn load(name: &str) -> Scene {
    Scene::load(fixture(name), &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Pixels of the frame the quad covers (id AOV), with their colours.
fn covered(frame: &Frame) -> Vec<(usize, [f32; 4])> {
    (0..frame.id.len())
        .filter(|&i| frame.id[i] != lucent_render::view::NO_HIT)
        .map(|i| (i, frame.color[i]))
        .collect()
}

/// Renders the quad of `reference` (a PNG texture) and each of `others`, straight on, and
/// checks each covers the same pixels with the same colours, without warnings; returns the
/// reference's pixels.
fn assert_render_like(reference: &str, others: &[&str]) -> Vec<(usize, [f32; 4])> {
    let ctx = context();
    let mut raster = lucent_raster::RasterRenderer::new(&ctx).unwrap();
    // Straight at the quad (z = 0, two units wide), filling most of the frame.
    let camera = Camera::look_at([0.0, 0.0, 2.2].into(), [0.0; 3].into(), 1.0, 0.1, None);
    let (png, warnings) = render(&ctx, &mut raster, load(reference), camera);
    assert!(warnings.is_empty(), "{warnings:?}");
    let pixels = covered(&png);
    assert!(pixels.len() > 48 * 48 / 2, "the quad fills the frame");
    for name in others {
        let (frame, warnings) = render(&ctx, &mut raster, load(name), camera);
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        assert!(
            covered(&frame) == pixels,
            "{name}: the image differs from {reference}'s"
        );
    }
    raster.destroy(&ctx);
    lucent_vk::testing::finish_clean(ctx);
    pixels
}

fn distinct_colours(pixels: &[(usize, [f32; 4])]) -> usize {
    let set: std::collections::BTreeSet<[u32; 4]> =
        pixels.iter().map(|(_, c)| c.map(f32::to_bits)).collect();
    set.len()
}

#[test]
fn webp_textures_render_like_the_png() {
    let reference = assert_render_like(
        "quad_png.gltf",
        &["quad_webp.gltf", "quad_webp_fallback.gltf"],
    );
    let distinct = distinct_colours(&reference);
    assert!(distinct >= 32, "the pattern's texels show ({distinct})");
}

#[test]
fn basisu_textures_render_like_the_png_they_were_encoded_from() {
    // UASTC keeps each one-colour block of the image exactly (the scene crate's tests).
    let reference = assert_render_like(
        "quad_blocks_png.gltf",
        &["quad_basisu.gltf", "quad_basisu_fallback.gltf"],
    );
    let distinct = distinct_colours(&reference);
    assert!(distinct >= 16, "the blocks show ({distinct})");
}

#[test]
fn meshopt_models_render_like_their_uncompressed_copy() {
    let ctx = context();
    let mut raster = lucent_raster::RasterRenderer::new(&ctx).unwrap();
    let compressed = load("BoxAnimated_meshopt_fallback.glb");
    // The same file with its views' compression forgotten reads the fallback buffer: the
    // uncompressed data gltfpack wrote.
    let mut model = compressed.model().clone();
    for view in &mut model.doc.buffer_views {
        if let Some(ext) = view.extensions.as_mut() {
            assert!(ext.remove(meshopt::EXT_MESHOPT_COMPRESSION).is_some());
        }
    }
    model.decoded_views = Default::default();
    let plain = Scene::new(model).unwrap();
    let camera = Camera::framing(&plain, 1.0);
    let (want, _) = render(&ctx, &mut raster, plain, camera);
    let (got, warnings) = render(&ctx, &mut raster, compressed, camera);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert!(covered(&want).len() > 100, "the model is in view");
    assert!(got.id == want.id, "the same coverage");
    // meshoptimizer's index codec may rotate a triangle's corners: interpolation may then
    // differ in the last bits, nothing more.
    let diff = got
        .color
        .iter()
        .zip(&want.color)
        .flat_map(|(g, w)| g.iter().zip(w).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f32::max);
    assert!(diff <= 1e-4, "the same image (off by {diff})");
    raster.destroy(&ctx);
    lucent_vk::testing::finish_clean(ctx);
}

#[test]
fn a_draco_box_renders_like_the_box() {
    let ctx = context();
    let mut raster = lucent_raster::RasterRenderer::new(&ctx).unwrap();
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    let original = Scene::load(data.join("Box/Box.gltf"), &LoadOptions::default()).unwrap();
    let camera = Camera::framing(&original, 1.0);
    let (want, _) = render(&ctx, &mut raster, original, camera);
    let (got, warnings) = render(&ctx, &mut raster, load("Box_draco.glb"), camera);
    assert!(warnings.is_empty(), "{warnings:?}");
    let (want_px, got_px) = (covered(&want), covered(&got));
    assert!(want_px.len() > 100, "the box is in view");
    // Positions quantized to 11 bits move the silhouette by at most a pixel: a few edge
    // pixels may differ, the faces' shading (8-bit normals) hardly.
    let differ = got.id.iter().zip(&want.id).filter(|(a, b)| a != b).count();
    assert!(differ <= 48, "{differ} pixels covered differently");
    let shared: Vec<usize> = (0..got.id.len())
        .filter(|&i| got.id[i] == want.id[i] && got.id[i] != lucent_render::view::NO_HIT)
        .collect();
    let mean: f32 = shared
        .iter()
        .map(|&i| {
            (0..3)
                .map(|c| (got.color[i][c] - want.color[i][c]).abs())
                .sum::<f32>()
        })
        .sum::<f32>()
        / (3 * shared.len()) as f32;
    assert!(mean < 0.01, "mean colour difference {mean}");
    assert!(got_px.len().abs_diff(want_px.len()) <= 48);
    raster.destroy(&ctx);
    lucent_vk::testing::finish_clean(ctx);
}
