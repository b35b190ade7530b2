//! Buffers, staging uploads, readback and the no-ray-tracing path.

mod common;

use common::Rng;
use lucent_vk::{vk, Buffer, BufferDesc, ContextConfig, MemLocation, StagingUploader};

const DST_USAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::from_raw(
    vk::BufferUsageFlags::TRANSFER_DST.as_raw()
        | vk::BufferUsageFlags::TRANSFER_SRC.as_raw()
        | vk::BufferUsageFlags::STORAGE_BUFFER.as_raw(),
);

#[test]
fn host_buffer_roundtrip_and_device_address() {
    let ctx = common::context();
    let mut b = Buffer::create(
        &ctx,
        &BufferDesc::new(
            "host",
            1024,
            DST_USAGE | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
            MemLocation::CpuToGpu,
        ),
    )
    .unwrap();
    assert!(b.device_address().is_some_and(|a| a != 0));
    let data: Vec<u32> = (0..256).map(|i| i * 7 + 3).collect();
    b.write_pod(0, &data).unwrap();
    assert_eq!(b.read_pod::<u32>(0, 256).unwrap(), data);
    // GPU copy path of read_buffer.
    let bytes = ctx.read_buffer(&b, 40, 100).unwrap();
    assert_eq!(bytes, bytemuck::cast_slice::<u32, u8>(&data)[40..140]);
    // Errors are typed.
    assert!(b.write_bytes(1000, &[0; 100]).is_err());
    assert!(ctx.read_buffer(&b, 1000, 100).is_err());
    b.destroy(&ctx);

    let gpu = Buffer::create(
        &ctx,
        &BufferDesc::new("gpu", 64, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    assert!(gpu.device_address().is_none());
    assert!(gpu.read_bytes(0, 4).is_err(), "GpuOnly is not host visible");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn staging_scattered_small_writes_land_exactly() {
    let ctx = common::context();
    const SIZE: usize = 256 * 1024;
    let a = Buffer::create(
        &ctx,
        &BufferDesc::new("a", SIZE as u64, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    let b = Buffer::create(
        &ctx,
        &BufferDesc::new("b", SIZE as u64 / 2, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    let mut up = StagingUploader::new(&ctx, 1 << 20).unwrap();
    // Zero both first (one big write each), then 1000 scattered small writes.
    up.write(&ctx, &a, 0, &vec![0u8; SIZE]).unwrap();
    up.write(&ctx, &b, 0, &vec![0u8; SIZE / 2]).unwrap();
    let mut expect_a = vec![0u8; SIZE];
    let mut expect_b = vec![0u8; SIZE / 2];
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for i in 0..1000 {
        let (dst, expect) = if i % 3 == 0 {
            (&b, &mut expect_b)
        } else {
            (&a, &mut expect_a)
        };
        let len = 1 + rng.below(64) as usize;
        let off = rng.below((expect.len() - len) as u64) as usize;
        let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        up.write(&ctx, dst, off as u64, &bytes).unwrap();
        expect[off..off + len].copy_from_slice(&bytes);
    }
    // Overlapping rewrites keep order (last write wins).
    up.write(&ctx, &a, 100, &[1; 50]).unwrap();
    up.write(&ctx, &a, 120, &[2; 10]).unwrap();
    expect_a[100..150].fill(1);
    expect_a[120..130].fill(2);
    up.flush(&ctx).unwrap();
    let stats = up.stats();
    println!("{stats:?}");
    assert_eq!(stats.writes, 1004);
    assert_eq!(stats.submissions, 1, "{stats:?}");
    assert!(
        stats.buffer_regions <= 1004 && stats.buffer_regions > 900,
        "{stats:?}"
    );
    // Barriers split overlapping batches, but copies are merged per destination buffer.
    assert!(stats.copy_commands <= 10, "{stats:?}");
    assert_eq!(ctx.read_buffer(&a, 0, SIZE as u64).unwrap(), expect_a);
    assert_eq!(ctx.read_buffer(&b, 0, SIZE as u64 / 2).unwrap(), expect_b);
    up.destroy(&ctx);
    a.destroy(&ctx);
    b.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn staging_larger_than_capacity_flushes_in_chunks() {
    let ctx = common::context();
    const CAP: u64 = 64 * 1024;
    let big = 1_000_003usize;
    let dst = Buffer::create(
        &ctx,
        &BufferDesc::new("big", big as u64 + 16, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    let mut up = StagingUploader::new(&ctx, CAP).unwrap();
    let mut rng = Rng(99);
    let data: Vec<u8> = (0..big).map(|_| rng.next_u64() as u8).collect();
    up.write(&ctx, &dst, 16, &data).unwrap();
    // Consecutive small writes merge into one region.
    for i in 0..16u8 {
        up.write(&ctx, &dst, i as u64, &[i]).unwrap();
    }
    let stats_before_flush = up.stats();
    up.flush(&ctx).unwrap();
    let s = up.stats();
    let expected_subs = (big as u64 + 16).div_ceil(CAP);
    assert_eq!(s.submissions, expected_subs, "{s:?}");
    assert!(stats_before_flush.submissions >= expected_subs - 1);
    assert_eq!(s.bytes, big as u64 + 16);
    assert_eq!(s.buffer_regions, s.submissions + 1, "{s:?}");
    let back = ctx.read_buffer(&dst, 0, big as u64 + 16).unwrap();
    assert_eq!(&back[..16], &(0..16u8).collect::<Vec<_>>()[..]);
    assert!(back[16..] == data[..], "chunked upload mismatch");
    let final_stats = up.finish(&ctx).unwrap();
    assert_eq!(final_stats, s);
    dst.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn compute_pipeline_runs_on_uploaded_data() {
    let ctx = common::context();
    let n = 1000u32;
    let buf = Buffer::create(
        &ctx,
        &BufferDesc::new("values", n as u64 * 4, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    let mut up = StagingUploader::new(&ctx, 4096).unwrap();
    let values: Vec<u32> = (0..n).collect();
    up.write_pod(&ctx, &buf, 0, &values).unwrap();
    up.flush(&ctx).unwrap();

    use lucent_vk::{
        DescriptorBinding, DescriptorPool, DescriptorSetLayout, DescriptorWrite, Pipeline,
        PipelineLayout,
    };
    let set_layout = DescriptorSetLayout::create(
        &ctx,
        &[DescriptorBinding::new(
            0,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::ShaderStageFlags::COMPUTE,
        )],
    )
    .unwrap();
    let layout =
        PipelineLayout::create(&ctx, &[&set_layout], 12, vk::ShaderStageFlags::COMPUTE).unwrap();
    let pipeline = Pipeline::compute(&ctx, &spirv!("scale.comp"), &layout).unwrap();
    let pool = DescriptorPool::for_layouts(&ctx, &[&set_layout], 1).unwrap();
    let set = pool.allocate(&ctx, &set_layout).unwrap();
    lucent_vk::write_descriptor_set(
        &ctx,
        set,
        &[DescriptorWrite::StorageBuffer {
            binding: 0,
            buffer: &buf,
        }],
    );
    let push: [u32; 3] = [n, 3, 5];
    ctx.submit_and_wait(|cmd| {
        pipeline.cmd_bind(
            &ctx,
            cmd,
            &layout,
            &[set],
            bytemuck::bytes_of(&push),
            vk::ShaderStageFlags::COMPUTE,
        );
        pipeline.cmd_dispatch(&ctx, cmd, n.div_ceil(64), 1, 1);
    })
    .unwrap();
    let out: Vec<u32> = common::u32s(&ctx.read_buffer(&buf, 0, n as u64 * 4).unwrap());
    assert_eq!(out, values.iter().map(|v| v * 3 + 5).collect::<Vec<_>>());
    pool.destroy(&ctx);
    pipeline.destroy(&ctx);
    layout.destroy(&ctx);
    set_layout.destroy(&ctx);
    up.destroy(&ctx);
    buf.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn without_ray_tracing_uploads_still_work() {
    let ctx = common::context_with(ContextConfig {
        ray_tracing: false,
        ..common::validated_config()
    });
    assert!(!ctx.ray_tracing());
    assert!(ctx
        .ray_tracing_unavailable_reason()
        .unwrap()
        .contains("disabled"));
    assert!(ctx.rt_properties().is_none());
    assert!(!ctx.enabled_features().acceleration_structure);
    let Err(err) = ctx.accel_loader() else {
        panic!("accel loader present without ray tracing")
    };
    assert!(err.to_string().contains("disabled"), "{err}");
    assert!(lucent_vk::build_blases(&ctx, &[], &Default::default()).is_err());

    let buf = Buffer::create(
        &ctx,
        &BufferDesc::new("plain", 4096, DST_USAGE, MemLocation::GpuOnly),
    )
    .unwrap();
    let mut up = StagingUploader::new(&ctx, 1024).unwrap();
    let data: Vec<u8> = (0..4096u32).map(|i| (i * 31 % 251) as u8).collect();
    for (i, chunk) in data.chunks(100).enumerate() {
        up.write(&ctx, &buf, i as u64 * 100, chunk).unwrap();
    }
    up.flush(&ctx).unwrap();
    assert_eq!(up.stats().submissions, 4);
    assert_eq!(ctx.read_buffer(&buf, 0, 4096).unwrap(), data);
    up.destroy(&ctx);
    buf.destroy(&ctx);
    common::finish(ctx);
}
