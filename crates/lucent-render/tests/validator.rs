//! The validator reads the GPU: each test corrupts GPU memory behind the mirror's back (a
//! staging write into one of its buffers; the mirror's own records stay as they were) and
//! checks that the validator names what was corrupted.

mod common;

use lucent_render::gpu_types::{GltfMaterial, GltfRenderPrimitive};
use lucent_render::{GltfRenderNode, GpuScene, Mismatch, MismatchKind};
use lucent_scene::Scene;
use lucent_vk::{Buffer, Context, StagingUploader};

fn demo(ctx: &Context) -> (Scene, GpuScene) {
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let gpu = GpuScene::new(ctx, &mut scene).unwrap();
    common::assert_in_sync(ctx, &gpu, &scene, "fresh demo mirror");
    (scene, gpu)
}

/// Overwrite `bytes` at `offset` of `buffer` on the GPU.
fn poke(ctx: &Context, buffer: &Buffer, offset: u64, bytes: &[u8]) {
    let mut up = StagingUploader::new(ctx, 1 << 16).unwrap();
    up.write(ctx, buffer, offset, bytes).unwrap();
    up.flush(ctx).unwrap();
    up.destroy(ctx);
}

fn found(ctx: &Context, gpu: &GpuScene, scene: &Scene) -> Vec<Mismatch> {
    let m = gpu.validate(ctx, scene).unwrap();
    eprintln!(
        "{}",
        m.iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
    m
}

fn has(m: &[Mismatch], kind: MismatchKind, index: Option<usize>, text: &str) -> bool {
    m.iter()
        .any(|m| m.kind == kind && m.index == index && m.message.contains(text))
}

#[test]
fn a_corrupted_vertex_stream_fails_its_checksum() {
    let ctx = common::context();
    let (scene, gpu) = demo(&ctx);
    let rec = gpu.geometry().records()[1];
    let chunk = gpu.geometry().chunk(0).unwrap();
    let offset = rec.normals - chunk.address().unwrap();
    poke(&ctx, chunk, offset + 4, &7.5f32.to_le_bytes());
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Geometry, Some(1), "normals checksum"),
        "{m:?}"
    );
    assert_eq!(m.len(), 1, "only that stream: {m:?}");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_corrupted_primitive_table_entry_is_named() {
    let ctx = common::context();
    let (scene, gpu) = demo(&ctx);
    let mut rec: GltfRenderPrimitive = gpu.geometry().records()[0];
    rec.index_count -= 3;
    rec.uv1 = rec.positions;
    poke(&ctx, gpu.geometry().table(), 0, bytemuck::bytes_of(&rec));
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Primitive, Some(0), "index count"),
        "{m:?}"
    );
    assert!(has(&m, MismatchKind::Primitive, Some(0), "uv1 at"), "{m:?}");
    // Entry 1 untouched.
    assert!(!m.iter().any(|m| m.index == Some(1)), "{m:?}");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_corrupted_texture_index_is_named() {
    let ctx = common::context();
    let (scene, gpu) = demo(&ctx);
    let mut mat = bytemuck::pod_read_unaligned::<GltfMaterial>(
        &ctx.read_buffer(
            gpu.material_buffer(),
            2 * std::mem::size_of::<GltfMaterial>() as u64,
            std::mem::size_of::<GltfMaterial>() as u64,
        )
        .unwrap(),
    );
    assert_eq!(mat.base_color_texture.index, -1, "the demo has no textures");
    mat.base_color_texture.index = 0;
    poke(
        &ctx,
        gpu.material_buffer(),
        2 * std::mem::size_of::<GltfMaterial>() as u64,
        bytemuck::bytes_of(&mat),
    );
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Material, Some(2), "base_color_texture"),
        "{m:?}"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_corrupted_scene_table_is_named() {
    let ctx = common::context();
    let (scene, gpu) = demo(&ctx);
    let mut table = *gpu.scene_table_contents();
    table.primitive_count += 1;
    // The render-node address now points into the materials buffer.
    table.render_nodes = table.materials + 16;
    poke(&ctx, gpu.scene_table(), 0, bytemuck::bytes_of(&table));
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Table, None, "render primitives"),
        "{m:?}"
    );
    assert!(
        has(
            &m,
            MismatchKind::Table,
            None,
            "points into the materials buffer"
        ),
        "{m:?}"
    );
    assert!(
        has(
            &m,
            MismatchKind::Table,
            None,
            "copy handed to the rasterizer"
        ),
        "{m:?}"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_corrupted_render_node_is_named() {
    let ctx = common::context();
    let (scene, gpu) = demo(&ctx);
    let size = std::mem::size_of::<GltfRenderNode>() as u64;
    let mut rn = gpu.read_render_nodes(&ctx).unwrap()[3];
    rn.render_prim_id += 1;
    rn.object_to_world[13] += 0.5;
    poke(
        &ctx,
        gpu.render_node_buffer(),
        3 * size,
        bytemuck::bytes_of(&rn),
    );
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::RenderNode, Some(3), "renderPrimID"),
        "{m:?}"
    );
    assert!(
        has(&m, MismatchKind::RenderNode, Some(3), "objectToWorld"),
        "{m:?}"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn pending_node_edits_are_reported() {
    let ctx = common::context();
    let (mut scene, gpu) = demo(&ctx);
    let mut trs = lucent_scene::Trs::of_node(&scene.model().doc.nodes[1]);
    trs.translation[0] += 1.0;
    scene.set_node_trs(1, trs).unwrap();
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Scene, None, "update_world_matrices"),
        "{m:?}"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn a_tlas_not_rebuilt_after_its_instances_changed_is_named() {
    let ctx = common::context();
    let (mut scene, gpu) = demo(&ctx);
    let wheel = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some("WheelFront"))
        .unwrap();
    let i = scene.registry().render_nodes_for_node(wheel).start;
    let mut trs = lucent_scene::Trs::of_node(&scene.model().doc.nodes[wheel]);
    trs.translation[0] += 2.0;
    scene.set_node_trs(wheel, trs).unwrap();
    scene.update_world_matrices();
    scene.take_dirty();
    // Bring the SSBO entry and the instance entry up to date by hand, the TLAS not.
    let rn = &scene.render_nodes()[i];
    let entry = GltfRenderNode::from_render_node(rn);
    let size = std::mem::size_of::<GltfRenderNode>() as u64;
    poke(
        &ctx,
        gpu.render_node_buffer(),
        i as u64 * size,
        bytemuck::bytes_of(&entry),
    );
    let mut inst = gpu.read_tlas_instances(&ctx).unwrap()[i];
    inst.transform = rn.world.to_rows_3x4();
    poke(
        &ctx,
        gpu.tlas_instance_buffer().unwrap(),
        i as u64 * 64,
        bytemuck::bytes_of(&inst),
    );
    let m = found(&ctx, &gpu, &scene);
    assert!(
        has(&m, MismatchKind::Tlas, Some(i), "misses the instance"),
        "{m:?}"
    );
    assert!(
        m.iter().all(|m| m.kind == MismatchKind::Tlas),
        "only the TLAS is stale: {m:?}"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}
