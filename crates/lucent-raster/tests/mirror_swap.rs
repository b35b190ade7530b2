//! One rasterizer, one mirror after another: its cached descriptor set must follow the mirror
//! it is given, also when a new mirror's textures get the Vulkan handles of a destroyed one's.
//!
//! The validation layer wraps every handle in an id it never reuses, which hides exactly the
//! reuse this test is about, so this test runs without it. Between two rendered mirrors one is
//! created and destroyed unrendered: on lavapipe that makes the next rendered mirror's image
//! view and sampler land at the addresses of the previous rendered one.

mod common;

use common::{add_material, add_plane, ortho, px, settings};
use glam::Vec3;
use lucent_raster::RasterRenderer;
use lucent_render::view::Environment;
use lucent_render::{GpuScene, TextureBinding};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::{Model, Scene, Trs};
use lucent_vk::{Context, ContextConfig};
use serde_json::json;

const N: u32 = 16;

/// A 1×1 PNG of one colour.
fn png(rgba: [u8; 4]) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut out,
        &rgba,
        1,
        1,
        image::ColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .expect("encode png");
    out.into_inner()
}

/// An unlit plane filling the view, its base colour from a 1×1 texture of `rgba`.
fn textured_plane(rgba: [u8; 4]) -> Model {
    let mut b = ModelBuilder::new();
    let m = add_material(
        &mut b,
        json!({
            "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } },
            "extensions": { "KHR_materials_unlit": {} }
        }),
    );
    let mesh = add_plane(&mut b, 2.0, Some(m));
    let n = b.add_node("Plane", Some(mesh), Trs::default());
    b.add_scene("S", &[n]);
    let mut model = b.build();
    let doc = &mut model.doc;
    doc.extensions_used.push("KHR_materials_unlit".into());
    doc.images.push(
        serde_json::from_value(json!({ "mimeType": "image/png", "uri": "texel.png" })).unwrap(),
    );
    doc.textures
        .push(serde_json::from_value(json!({ "source": 0 })).unwrap());
    model.images.push(lucent_scene::ImageBytes {
        bytes: Some(png(rgba)),
        mime: Some("image/png".into()),
    });
    model
}

/// Render a fresh mirror of a plane textured `rgba`, destroy it; returns the centre colour
/// and the mirror's texture handles.
fn render_once(
    ctx: &Context,
    raster: &mut RasterRenderer,
    rgba: [u8; 4],
) -> (Vec3, Vec<TextureBinding>) {
    let mut scene = Scene::new(textured_plane(rgba)).unwrap();
    let gpu = GpuScene::new(ctx, &mut scene).unwrap();
    let cam = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0);
    let frame = raster
        .render(
            ctx,
            &gpu,
            &scene,
            &settings(N, N, cam, Environment::Uniform([0.0; 3])),
        )
        .unwrap();
    let handles = gpu.textures().to_vec();
    gpu.destroy(ctx);
    let c = frame.color[px(&frame, N / 2, N / 2)];
    (Vec3::new(c[0], c[1], c[2]), handles)
}

#[test]
fn every_new_mirror_gets_its_own_descriptor_set_even_when_its_handles_repeat() {
    let ctx = Context::new(&ContextConfig {
        app_name: "lucent-raster-mirror-swap".into(),
        ..Default::default()
    })
    .unwrap();
    let mut raster = RasterRenderer::new(&ctx).unwrap();
    let palette = [[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255]];
    let mut previous: Option<Vec<TextureBinding>> = None;
    let mut repeats = 0;
    for i in 0..12 {
        let rgba = palette[i % palette.len()];
        let before = raster.descriptor_sets_built();
        let (seen, handles) = render_once(&ctx, &mut raster, rgba);
        let want = Vec3::new(rgba[0] as f32, rgba[1] as f32, rgba[2] as f32) / 255.0;
        assert!(
            (seen - want).abs().max_element() < 1e-3,
            "mirror {i}, texture {rgba:?}: the plane shows {seen}"
        );
        repeats += (previous.as_ref() == Some(&handles)) as usize;
        assert_eq!(
            raster.descriptor_sets_built(),
            before + 1,
            "mirror {i}: its textures are bound anew (handles repeat the previous mirror's: {})",
            previous.as_ref() == Some(&handles)
        );
        previous = Some(handles);
        // An unrendered mirror in between.
        let mut scene = Scene::new(textured_plane(rgba)).unwrap();
        GpuScene::new(&ctx, &mut scene).unwrap().destroy(&ctx);
    }
    eprintln!("texture handles repeated the previous mirror's {repeats} time(s) in 12");
    raster.destroy(&ctx);
    assert_eq!(ctx.live_resources(), 0, "resources leaked");
    drop(ctx.finish());
}
