//! BLAS/TLAS builds, ray-tracing pipeline + SBT, and traced results against CPU expectations.

mod common;

use lucent_vk::{
    build_blases, vk, AccelStruct, AsBuildFlags, BlasBuildOptions, BlasDesc, Buffer, BufferDesc,
    Context, DescriptorBinding, DescriptorPool, DescriptorSetLayout, DescriptorWrite, HitGroup,
    MemLocation, PipelineLayout, RtPipeline, RtPipelineDesc, ShaderBindingTable, StagingUploader,
    Tlas, TlasInstance, TriangleGeometry, AS_INPUT_USAGE,
};

const W: u32 = 32;
const H: u32 = 32;
const MISS: u32 = u32::MAX;

/// A k x k grid of quads covering [-0.5, 0.5]^2 at z = 0; positions padded to 16 bytes.
struct Mesh {
    vertices: Vec<[f32; 4]>,
    indices: Vec<u32>,
}

fn grid_mesh(k: u32) -> Mesh {
    let mut vertices = Vec::new();
    for y in 0..=k {
        for x in 0..=k {
            vertices.push([
                x as f32 / k as f32 - 0.5,
                y as f32 / k as f32 - 0.5,
                0.0,
                1.0,
            ]);
        }
    }
    let mut indices = Vec::new();
    let v = |x: u32, y: u32| y * (k + 1) + x;
    for y in 0..k {
        for x in 0..k {
            indices.extend_from_slice(&[v(x, y), v(x + 1, y), v(x + 1, y + 1)]);
            indices.extend_from_slice(&[v(x, y), v(x + 1, y + 1), v(x, y + 1)]);
        }
    }
    Mesh { vertices, indices }
}

/// Upload meshes into one vertex and one index buffer; returns the geometry descriptions.
fn upload_meshes(
    ctx: &Context,
    up: &mut StagingUploader,
    meshes: &[Mesh],
) -> (Buffer, Buffer, Vec<TriangleGeometry>) {
    let vbytes: u64 = meshes.iter().map(|m| m.vertices.len() as u64 * 16).sum();
    let ibytes: u64 = meshes.iter().map(|m| m.indices.len() as u64 * 4).sum();
    let usage = AS_INPUT_USAGE | vk::BufferUsageFlags::TRANSFER_DST;
    let vb = Buffer::create(
        ctx,
        &BufferDesc::new("vertices", vbytes, usage, MemLocation::GpuOnly),
    )
    .unwrap();
    let ib = Buffer::create(
        ctx,
        &BufferDesc::new("indices", ibytes, usage, MemLocation::GpuOnly),
    )
    .unwrap();
    let (mut vo, mut io) = (0u64, 0u64);
    let mut geoms = Vec::new();
    for m in meshes {
        up.write_pod(ctx, &vb, vo, &m.vertices).unwrap();
        up.write_pod(ctx, &ib, io, &m.indices).unwrap();
        geoms.push(TriangleGeometry {
            vertex_address: vb.address().unwrap() + vo,
            vertex_stride: 16,
            vertex_count: m.vertices.len() as u32,
            index_address: ib.address().unwrap() + io,
            index_count: m.indices.len() as u32,
            opaque: true,
        });
        vo += m.vertices.len() as u64 * 16;
        io += m.indices.len() as u64 * 4;
    }
    up.flush(ctx).unwrap();
    (vb, ib, geoms)
}

/// Pipeline, SBT and output buffer for tracing W x H rays; hit group 0 records the hit,
/// hit group 1 ignores every intersection (any-hit).
struct Tracer {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: RtPipeline,
    sbt: ShaderBindingTable,
    pool: DescriptorPool,
    set: vk::DescriptorSet,
    out: Buffer,
}

impl Tracer {
    fn new(ctx: &Context) -> Self {
        let stages = vk::ShaderStageFlags::RAYGEN_KHR;
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[
                DescriptorBinding::new(0, vk::DescriptorType::ACCELERATION_STRUCTURE_KHR, stages),
                DescriptorBinding::new(1, vk::DescriptorType::STORAGE_BUFFER, stages),
            ],
        )
        .unwrap();
        let layout = PipelineLayout::create(ctx, &[&set_layout], 4, stages).unwrap();
        let rgen = spirv!("trace.rgen");
        let rmiss = spirv!("trace.rmiss");
        let rchit = spirv!("trace.rchit");
        let rahit = spirv!("ignore.rahit");
        let misses: [&[u32]; 1] = [&rmiss];
        let hit_groups = [
            HitGroup {
                closest_hit: Some(&rchit),
                any_hit: None,
            },
            HitGroup {
                closest_hit: Some(&rchit),
                any_hit: Some(&rahit),
            },
        ];
        let pipeline = RtPipeline::create(
            ctx,
            &layout,
            &RtPipelineDesc {
                raygen: &rgen,
                misses: &misses,
                hit_groups: &hit_groups,
                max_recursion_depth: 1,
            },
        )
        .unwrap();
        assert_eq!(pipeline.group_count(), 4);
        let sbt = ShaderBindingTable::create(ctx, &pipeline).unwrap();
        let props = ctx.rt_properties().unwrap();
        let base = props.shader_group_base_alignment as u64;
        for region in [sbt.raygen, sbt.miss, sbt.hit] {
            assert_eq!(region.device_address % base, 0);
        }
        assert_eq!(sbt.raygen.size, sbt.raygen.stride);
        assert_eq!(sbt.hit.size, 2 * sbt.hit.stride);
        let pool = DescriptorPool::for_layouts(ctx, &[&set_layout], 1).unwrap();
        let set = pool.allocate(ctx, &set_layout).unwrap();
        let out = Buffer::create(
            ctx,
            &BufferDesc::new(
                "trace output",
                (W * H * 16) as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
                MemLocation::GpuOnly,
            ),
        )
        .unwrap();
        Self {
            set_layout,
            layout,
            pipeline,
            sbt,
            pool,
            set,
            out,
        }
    }

    /// Trace with cull mask `mask`; returns (instance id, custom index) per pixel, MISS on miss.
    fn trace(&self, ctx: &Context, tlas: &AccelStruct, mask: u32) -> Vec<(u32, u32)> {
        lucent_vk::write_descriptor_set(
            ctx,
            self.set,
            &[
                DescriptorWrite::AccelerationStructure {
                    binding: 0,
                    accel: tlas,
                },
                DescriptorWrite::StorageBuffer {
                    binding: 1,
                    buffer: &self.out,
                },
            ],
        );
        ctx.submit_and_wait(|cmd| {
            self.pipeline.pipeline().cmd_bind(
                ctx,
                cmd,
                &self.layout,
                &[self.set],
                bytemuck::bytes_of(&mask),
                vk::ShaderStageFlags::RAYGEN_KHR,
            );
            self.sbt.cmd_trace_rays(ctx, cmd, W, H, 1).unwrap();
        })
        .unwrap();
        let words = common::u32s(&ctx.read_buffer(&self.out, 0, (W * H * 16) as u64).unwrap());
        words
            .chunks_exact(4)
            .map(|p| {
                if p[0] == MISS {
                    assert_eq!(p[3], 0);
                } else {
                    assert_eq!(p[3], 1, "geometry index 0 expected");
                }
                (p[0], p[1])
            })
            .collect()
    }

    fn destroy(self, ctx: &Context) {
        self.out.destroy(ctx);
        self.pool.destroy(ctx);
        self.sbt.destroy(ctx);
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.set_layout.destroy(ctx);
    }
}

/// A CPU model of one instance of the unit square: scale s, translation t.
#[derive(Clone, Copy)]
struct Placed {
    s: f32,
    t: [f32; 3],
    custom: u32,
    mask: u8,
    /// false: blas address 0 (inactive).
    active: bool,
    /// Uses the ignoring any-hit group (and is forced non-opaque).
    see_through: bool,
}

fn to_instances(placed: &[Placed], blas: &[u64]) -> Vec<TlasInstance> {
    placed
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (sbt, flags) = if p.see_through {
                (1, vk::GeometryInstanceFlagsKHR::FORCE_NO_OPAQUE)
            } else {
                (0, vk::GeometryInstanceFlagsKHR::empty())
            };
            TlasInstance::new(
                TlasInstance::scale_translate([p.s, p.s, 1.0], p.t),
                p.custom,
                p.mask,
                sbt,
                flags,
                if p.active { blas[i % blas.len()] } else { 0 },
            )
        })
        .collect()
}

/// Which instance the ray through each pixel centre hits first (largest z), CPU side.
fn expected(placed: &[Placed], ray_mask: u8) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for py in 0..H {
        for px in 0..W {
            let x = (px as f32 + 0.5) / W as f32 * 2.0 - 1.0;
            let y = (py as f32 + 0.5) / H as f32 * 2.0 - 1.0;
            let mut best: Option<(usize, f32)> = None;
            for (i, p) in placed.iter().enumerate() {
                if !p.active || p.see_through || p.mask & ray_mask == 0 {
                    continue;
                }
                let h = p.s / 2.0;
                let inside = (x - p.t[0]).abs() < h && (y - p.t[1]).abs() < h;
                if inside && best.is_none_or(|(_, z)| p.t[2] > z) {
                    best = Some((i, p.t[2]));
                }
            }
            out.push(match best {
                Some((i, _)) => (i as u32, placed[i].custom),
                None => (MISS, MISS),
            });
        }
    }
    out
}

fn diff(got: &[(u32, u32)], want: &[(u32, u32)]) -> String {
    let mut s = String::new();
    let mut bad = 0;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        if g != w {
            bad += 1;
            if bad <= 10 {
                s += &format!(
                    "pixel ({}, {}): got {g:?}, want {w:?}\n",
                    i as u32 % W,
                    i as u32 / W
                );
            }
        }
    }
    format!("{bad} pixels differ\n{s}")
}

fn write_instances(ctx: &Context, buf: &mut Buffer, instances: &[TlasInstance]) {
    let _ = ctx;
    buf.write_pod(0, instances).unwrap();
}

#[test]
fn trace_tlas_instances_then_refit() {
    let ctx = common::context();
    assert!(ctx.ray_tracing());
    let mut up = StagingUploader::new(&ctx, 1 << 20).unwrap();
    let (vb, ib, geoms) = upload_meshes(&ctx, &mut up, &[grid_mesh(1)]);
    let (blases, stats) = build_blases(
        &ctx,
        &[BlasDesc {
            name: "square".into(),
            geometries: geoms.clone(),
            flags: AsBuildFlags {
                allow_compaction: true,
                ..Default::default()
            },
        }],
        &BlasBuildOptions {
            compact: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(stats.built, 1);
    assert_eq!(stats.compacted, 1);
    assert!(stats.final_bytes <= stats.built_bytes);
    let blas_addr = blases[0].address();
    assert_ne!(blas_addr, 0);

    let mut placed = vec![
        // 0: lower left
        Placed {
            s: 0.5,
            t: [-0.5, -0.5, 0.0],
            custom: 100,
            mask: 0xFF,
            active: true,
            see_through: false,
        },
        // 1: upper right
        Placed {
            s: 0.5,
            t: [0.5, 0.5, 0.0],
            custom: 101,
            mask: 0xFF,
            active: true,
            see_through: false,
        },
        // 2: inactive (blas address 0) covering everything
        Placed {
            s: 4.0,
            t: [0.0, 0.0, 5.0],
            custom: 102,
            mask: 0xFF,
            active: false,
            see_through: false,
        },
        // 3: overlaps 0, closer to the camera
        Placed {
            s: 0.5,
            t: [-0.25, -0.25, 1.0],
            custom: 103,
            mask: 0xFF,
            active: true,
            see_through: false,
        },
        // 4: masked out by the ray's cull mask 0x01
        Placed {
            s: 0.5,
            t: [0.5, -0.5, 0.0],
            custom: 104,
            mask: 0x02,
            active: true,
            see_through: false,
        },
        // 5: non-opaque with the ignoring any-hit: invisible ...
        Placed {
            s: 0.5,
            t: [-0.5, 0.5, 2.0],
            custom: 105,
            mask: 0xFF,
            active: true,
            see_through: true,
        },
        // 6: ... so this smaller one behind it is seen
        Placed {
            s: 0.25,
            t: [-0.5, 0.5, -1.0],
            custom: 106,
            mask: 0xFF,
            active: true,
            see_through: false,
        },
    ];
    let n = placed.len() as u32;
    let mut instances_buf = Buffer::create(
        &ctx,
        &BufferDesc::new(
            "instances",
            n as u64 * 64,
            AS_INPUT_USAGE,
            MemLocation::CpuToGpu,
        ),
    )
    .unwrap();
    write_instances(
        &ctx,
        &mut instances_buf,
        &to_instances(&placed, &[blas_addr]),
    );

    let mut tlas = Tlas::new(
        "tlas",
        AsBuildFlags {
            allow_update: true,
            ..Default::default()
        },
    );
    tlas.build(&ctx, &instances_buf, n).unwrap();
    assert_eq!(tlas.reallocations(), 1);
    let tracer = Tracer::new(&ctx);

    let got = tracer.trace(&ctx, tlas.accel().unwrap(), 0x01);
    let want = expected(&placed, 0x01);
    assert!(got == want, "{}", diff(&got, &want));
    // Sanity of the scene itself: every kind of outcome occurs.
    for id in [0, 1, 3, 6] {
        assert!(got.iter().any(|p| p.0 == id), "instance {id} never hit");
    }
    assert!(!got.iter().any(|p| [2, 4, 5].contains(&p.0)));
    // With the full mask, instance 4 appears.
    let got_all = tracer.trace(&ctx, tlas.accel().unwrap(), 0xFF);
    let want_all = expected(&placed, 0xFF);
    assert!(got_all == want_all, "{}", diff(&got_all, &want_all));
    assert!(got_all.iter().any(|p| p.0 == 4));

    // Refit: move instances 0 and 1, keep the count.
    placed[0].t = [0.0, 0.5, 0.0];
    placed[1].t = [0.5, -0.25, 3.0];
    write_instances(
        &ctx,
        &mut instances_buf,
        &to_instances(&placed, &[blas_addr]),
    );
    tlas.update(&ctx, &instances_buf, n).unwrap();
    let got2 = tracer.trace(&ctx, tlas.accel().unwrap(), 0xFF);
    let want2 = expected(&placed, 0xFF);
    assert!(got2 != got_all, "refit changed nothing");
    assert!(got2 == want2, "{}", diff(&got2, &want2));
    // An update with a different count is refused.
    assert!(tlas.update(&ctx, &instances_buf, n - 1).is_err());

    // Full rebuild with fewer instances reuses the storage.
    tlas.build(&ctx, &instances_buf, 4).unwrap();
    assert_eq!(tlas.reallocations(), 1);
    let got3 = tracer.trace(&ctx, tlas.accel().unwrap(), 0xFF);
    let want3 = expected(&placed[..4], 0xFF);
    assert!(got3 == want3, "{}", diff(&got3, &want3));

    tracer.destroy(&ctx);
    tlas.destroy(&ctx);
    instances_buf.destroy(&ctx);
    blases.into_iter().for_each(|b| b.destroy(&ctx));
    vb.destroy(&ctx);
    ib.destroy(&ctx);
    up.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn batched_blas_builds_under_scratch_budget() {
    let ctx = common::context();
    let mut up = StagingUploader::new(&ctx, 1 << 20).unwrap();
    let meshes: Vec<Mesh> = (1..=12).map(grid_mesh).collect();
    let (vb, ib, geoms) = upload_meshes(&ctx, &mut up, &meshes);
    let descs: Vec<BlasDesc> = geoms
        .iter()
        .enumerate()
        .map(|(i, g)| BlasDesc {
            name: format!("grid {}", i + 1),
            geometries: vec![*g],
            flags: AsBuildFlags {
                allow_compaction: i % 2 == 0,
                ..Default::default()
            },
        })
        .collect();
    // First pass without a budget to learn the scratch size of everything together.
    let (all, free_stats) = build_blases(&ctx, &descs, &BlasBuildOptions::default()).unwrap();
    assert_eq!(free_stats.rounds, 1);
    all.into_iter().for_each(|b| b.destroy(&ctx));
    // A budget of a third forces several rounds sharing one scratch buffer, in one submission.
    let budget = free_stats.scratch_size / 3;
    let (blases, stats) = build_blases(
        &ctx,
        &descs,
        &BlasBuildOptions {
            scratch_budget: budget,
            compact: true,
            max_builds_per_submit: 64,
        },
    )
    .unwrap();
    assert!(stats.rounds >= 3, "{stats:?}");
    assert!(
        stats.scratch_size <= budget.max(stats.scratch_size.min(budget)),
        "{stats:?}"
    );
    assert_eq!(stats.compacted, 6);
    // One build submission plus one compaction submission.
    assert_eq!(stats.submissions, 2, "{stats:?}");
    let mut addrs: Vec<u64> = blases.iter().map(|b| b.address()).collect();
    addrs.sort_unstable();
    addrs.dedup();
    assert_eq!(addrs.len(), 12);

    // Several submissions when capped.
    let (few, capped) = build_blases(
        &ctx,
        &descs[..6],
        &BlasBuildOptions {
            scratch_budget: budget,
            compact: false,
            max_builds_per_submit: 2,
        },
    )
    .unwrap();
    assert_eq!(capped.submissions, 3, "{capped:?}");
    few.into_iter().for_each(|b| b.destroy(&ctx));

    // Trace all twelve in a 4x4 grid of cells: each cell must show its own BLAS's instance.
    let placed: Vec<Placed> = (0..12)
        .map(|i| Placed {
            s: 0.375,
            t: [
                -0.75 + 0.5 * (i % 4) as f32,
                -0.75 + 0.5 * (i / 4) as f32,
                0.0,
            ],
            custom: 1000 + i,
            mask: 0xFF,
            active: true,
            see_through: false,
        })
        .collect();
    let blas_addrs: Vec<u64> = blases.iter().map(|b| b.address()).collect();
    let mut inst = Buffer::create(
        &ctx,
        &BufferDesc::new("instances", 12 * 64, AS_INPUT_USAGE, MemLocation::CpuToGpu),
    )
    .unwrap();
    write_instances(&ctx, &mut inst, &to_instances(&placed, &blas_addrs));
    let mut tlas = Tlas::new("grid tlas", AsBuildFlags::default());
    tlas.build(&ctx, &inst, 12).unwrap();
    let tracer = Tracer::new(&ctx);
    let got = tracer.trace(&ctx, tlas.accel().unwrap(), 0xFF);
    let want = expected(&placed, 0xFF);
    assert!(got == want, "{}", diff(&got, &want));

    tracer.destroy(&ctx);
    tlas.destroy(&ctx);
    inst.destroy(&ctx);
    blases.into_iter().for_each(|b| b.destroy(&ctx));
    vb.destroy(&ctx);
    ib.destroy(&ctx);
    up.destroy(&ctx);
    common::finish(ctx);
}
