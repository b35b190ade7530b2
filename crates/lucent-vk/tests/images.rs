//! Image upload + readback and samplers.

mod common;

use common::Rng;
use lucent_vk::{
    full_mip_count, vk, AddressMode, Filter, Image, ImageDesc, MipmapMode, Sampler, SamplerDesc,
    StagingUploader,
};

#[test]
fn rgba8_image_with_mips_roundtrips() {
    let ctx = common::context();
    let (w, h) = (37u32, 23u32);
    let mips = full_mip_count(w, h);
    assert_eq!(mips, 6);
    let image = Image::create(
        &ctx,
        &ImageDesc::new(
            "test image",
            w,
            h,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::SAMPLED,
        )
        .with_mips(mips),
    )
    .unwrap();
    let mut up = StagingUploader::new(&ctx, 1 << 20).unwrap();
    let mut rng = Rng(7);
    let mut levels = Vec::new();
    for m in 0..mips {
        let (mw, mh) = image.mip_extent(m);
        let bytes: Vec<u8> = (0..mw * mh * 4).map(|_| rng.next_u64() as u8).collect();
        up.write_image(
            &ctx,
            &image,
            m,
            &bytes,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        )
        .unwrap();
        levels.push(bytes);
    }
    // Wrong size is rejected.
    assert!(up
        .write_image(
            &ctx,
            &image,
            0,
            &[0; 8],
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
        )
        .is_err());
    up.flush(&ctx).unwrap();
    assert_eq!(up.stats().submissions, 1);
    assert_eq!(up.stats().image_regions, mips as u64);
    for (m, expect) in levels.iter().enumerate() {
        let back = ctx
            .read_image_raw(&image, m as u32, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
            .unwrap();
        assert_eq!(&back, expect, "mip {m}");
    }
    assert_eq!(
        ctx.read_image_rgba8(&image, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
            .unwrap(),
        levels[0]
    );
    up.destroy(&ctx);
    image.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn image_larger_than_staging_is_uploaded_in_row_chunks() {
    let ctx = common::context();
    let (w, h) = (64u32, 50u32);
    let image = Image::create(
        &ctx,
        &ImageDesc::new(
            "float image",
            w,
            h,
            vk::Format::R32G32B32A32_SFLOAT,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        ),
    )
    .unwrap();
    // 64 px * 16 B = 1 KiB per row; 8 KiB staging -> 8 rows per submission (7 flushes).
    let mut up = StagingUploader::new(&ctx, 8 * 1024).unwrap();
    let texels: Vec<f32> = (0..w * h * 4).map(|i| i as f32 * 0.25).collect();
    up.write_image(
        &ctx,
        &image,
        0,
        bytemuck::cast_slice(&texels),
        vk::ImageLayout::GENERAL,
    )
    .unwrap();
    up.flush(&ctx).unwrap();
    assert_eq!(up.stats().submissions, 7, "{:?}", up.stats());
    assert_eq!(up.stats().image_regions, 7);
    let back = ctx
        .read_image_raw(&image, 0, vk::ImageLayout::GENERAL)
        .unwrap();
    assert!(back == bytemuck::cast_slice::<f32, u8>(&texels));
    up.destroy(&ctx);
    image.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn samplers_from_plain_descriptions() {
    let ctx = common::context();
    let descs = [
        SamplerDesc::default(),
        SamplerDesc {
            mag_filter: Filter::Nearest,
            min_filter: Filter::Nearest,
            mipmap_mode: MipmapMode::Nearest,
            address_u: AddressMode::ClampToEdge,
            address_v: AddressMode::MirroredRepeat,
            address_w: AddressMode::ClampToBorder,
            max_anisotropy: Some(16.0),
            max_lod: Some(0.0),
            compare: None,
        },
    ];
    let samplers: Vec<Sampler> = descs
        .iter()
        .map(|d| Sampler::create(&ctx, d).unwrap())
        .collect();
    for (s, d) in samplers.iter().zip(&descs) {
        assert_eq!(s.desc(), d);
        assert_ne!(s.raw(), vk::Sampler::null());
    }
    samplers.into_iter().for_each(|s| s.destroy(&ctx));
    common::finish(ctx);
}

#[test]
fn leaked_resource_is_reported() {
    // The leak check of `common::finish` is real: a forgotten buffer shows in both the counter
    // and the validation layer's report at device destruction.
    let ctx = common::context();
    let b = lucent_vk::Buffer::create(
        &ctx,
        &lucent_vk::BufferDesc::new(
            "leak",
            64,
            vk::BufferUsageFlags::TRANSFER_DST,
            lucent_vk::MemLocation::GpuOnly,
        ),
    )
    .unwrap();
    assert_eq!(ctx.live_resources(), 1);
    std::mem::forget(b);
    let msgs = ctx.finish();
    assert!(
        msgs.iter()
            .any(|m| m.is_problem() && m.text.contains("VkBuffer")),
        "expected a leak report, got {msgs:#?}"
    );
}
