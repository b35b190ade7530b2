//! Hidden render nodes are TLAS instances with mask 0 that keep their BLAS (read back from
//! the GPU), so hiding and showing refit the TLAS,
//! and a traced image of the demo car shows the hit shader's view of the mirror: its
//! gl_InstanceID indexes renderNodes[] (read through the scene table's device address) and
//! gl_InstanceCustomIndexEXT equals that node's renderPrimID; hidden nodes never appear.

mod common;

use std::collections::BTreeSet;

use lucent_render::GpuScene;
use lucent_scene::Scene;
use lucent_vk::{
    vk, Buffer, BufferDesc, Context, DescriptorBinding, DescriptorPool, DescriptorSetLayout,
    DescriptorWrite, HitGroup, MemLocation, PipelineLayout, RtPipeline, RtPipelineDesc,
    ShaderBindingTable,
};

const W: u32 = 24;
const H: u32 = 24;
const MISS: u32 = u32::MAX;
/// The traced XZ rectangle: the car (|x| < 0.5, |z| < 1.7) and some ground around it.
const RECT: [f32; 4] = [-1.5, -2.5, 1.5, 2.5];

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
        let rgen_stage = vk::ShaderStageFlags::RAYGEN_KHR;
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[
                DescriptorBinding::new(
                    0,
                    vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
                    rgen_stage,
                ),
                DescriptorBinding::new(1, vk::DescriptorType::STORAGE_BUFFER, rgen_stage),
                DescriptorBinding::new(
                    2,
                    vk::DescriptorType::STORAGE_BUFFER,
                    vk::ShaderStageFlags::CLOSEST_HIT_KHR,
                ),
            ],
        )
        .unwrap();
        let layout = PipelineLayout::create(ctx, &[&set_layout], 16, rgen_stage).unwrap();
        let rgen = spirv!("trace.rgen");
        let rmiss = spirv!("trace.rmiss");
        let rchit = spirv!("trace.rchit");
        let misses: [&[u32]; 1] = [&rmiss];
        let hit_groups = [HitGroup {
            closest_hit: Some(&rchit),
            any_hit: None,
        }];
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
        let sbt = ShaderBindingTable::create(ctx, &pipeline).unwrap();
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

    /// Per pixel: (gl_InstanceID, gl_InstanceCustomIndexEXT, renderNodes[id].renderPrimID), or
    /// MISS.
    fn trace(&self, ctx: &Context, gpu: &GpuScene) -> Vec<[u32; 3]> {
        // The TLAS storage may have been re-created by a sync: write descriptors every time.
        lucent_vk::write_descriptor_set(
            ctx,
            self.set,
            &[
                DescriptorWrite::AccelerationStructure {
                    binding: 0,
                    accel: gpu.tlas().expect("TLAS"),
                },
                DescriptorWrite::StorageBuffer {
                    binding: 1,
                    buffer: &self.out,
                },
                DescriptorWrite::StorageBuffer {
                    binding: 2,
                    buffer: gpu.scene_table(),
                },
            ],
        );
        ctx.submit_and_wait(|cmd| {
            self.pipeline.pipeline().cmd_bind(
                ctx,
                cmd,
                &self.layout,
                &[self.set],
                bytemuck::cast_slice(&RECT),
                vk::ShaderStageFlags::RAYGEN_KHR,
            );
            self.sbt.cmd_trace_rays(ctx, cmd, W, H, 1).unwrap();
        })
        .unwrap();
        let bytes = ctx.read_buffer(&self.out, 0, (W * H * 16) as u64).unwrap();
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        words
            .chunks_exact(4)
            .map(|p| {
                if p[3] == 0 {
                    assert_eq!(p[0], MISS);
                }
                [p[0], p[1], p[2]]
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

/// Checks every hit pixel and returns the set of instances hit.
fn check_image(img: &[[u32; 3]], scene: &Scene) -> BTreeSet<u32> {
    let mut hit = BTreeSet::new();
    for (i, &[id, custom, prim]) in img.iter().enumerate() {
        if id == MISS {
            continue;
        }
        let (x, y) = (i as u32 % W, i as u32 / W);
        let rn = scene
            .render_nodes()
            .get(id as usize)
            .unwrap_or_else(|| panic!("pixel ({x}, {y}): instance {id} out of range"));
        assert_eq!(
            custom, prim,
            "pixel ({x}, {y}): custom index != renderNodes[{id}].renderPrimID"
        );
        assert_eq!(
            prim, rn.render_prim,
            "pixel ({x}, {y}): SSBO renderPrimID != CPU"
        );
        assert!(
            rn.is_visible(),
            "pixel ({x}, {y}): hidden render node {id} was hit"
        );
        hit.insert(id);
    }
    hit
}

fn node_named(scene: &Scene, name: &str) -> usize {
    (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some(name))
        .unwrap()
}

#[test]
fn hidden_nodes_are_inactive_and_never_hit() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let tracer = Tracer::new(&ctx);

    let body = node_named(&scene, "Body");
    let ground = node_named(&scene, "Ground");
    let body_rn = scene.registry().render_nodes_for_node(body).start as u32;
    let ground_rn = scene.registry().render_nodes_for_node(ground).start as u32;

    let all = check_image(&tracer.trace(&ctx, &gpu), &scene);
    assert!(
        all.contains(&body_rn) && all.contains(&ground_rn),
        "body and ground seen: {all:?}"
    );

    // Hide the body and the ground: the wheels and the engine show from above.
    scene.set_node_visible(body, false).unwrap();
    scene.set_node_visible(ground, false).unwrap();
    scene.update_world_matrices();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(
        report.tlas_op,
        lucent_render::TlasOp::Update,
        "the same instances stay active: a refit"
    );
    // 2 of 6 render nodes changed: over the all-dirty threshold, so all are rewritten.
    assert_eq!(report.tlas_instances, scene.render_nodes().len());
    common::assert_in_sync(&ctx, &gpu, &scene, "hidden");
    let instances = gpu.read_tlas_instances(&ctx).unwrap();
    for (i, (inst, rn)) in instances.iter().zip(scene.render_nodes()).enumerate() {
        assert_eq!(inst.mask() == 0, !rn.is_visible(), "instance {i}");
        assert_ne!(inst.blas_address, 0, "instance {i} keeps its BLAS");
    }
    assert_eq!(instances[body_rn as usize].mask(), 0);
    assert_eq!(instances[ground_rn as usize].mask(), 0);
    let hidden = check_image(&tracer.trace(&ctx, &gpu), &scene);
    assert!(!hidden.contains(&body_rn) && !hidden.contains(&ground_rn));
    assert!(hidden.len() >= 3, "wheels and engine seen: {hidden:?}");

    // Show them again.
    scene.set_node_visible(body, true).unwrap();
    scene.set_node_visible(ground, true).unwrap();
    scene.update_world_matrices();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(
        report.tlas_op,
        lucent_render::TlasOp::Update,
        "shown: a refit"
    );
    common::assert_in_sync(&ctx, &gpu, &scene, "shown");
    let instances = gpu.read_tlas_instances(&ctx).unwrap();
    assert!(instances
        .iter()
        .all(|i| i.blas_address != 0 && i.mask() != 0));
    let shown = check_image(&tracer.trace(&ctx, &gpu), &scene);
    assert_eq!(shown, all, "the same instances are seen again");

    tracer.destroy(&ctx);
    gpu.destroy(&ctx);
    common::finish(ctx);
}
