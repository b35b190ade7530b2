//! Random edit sequences: after every `update_scene_changes` the validator finds the mirror in
//! sync, and what was uploaded matches the edit exactly.

mod common;

use common::Rng;
use lucent_render::{GltfRenderNode, GpuScene, SyncReport, TlasOp};
use lucent_scene::doc;
use lucent_scene::{extensions, Scene, Trs, ALL_DIRTY_FRACTION};
use lucent_vk::{Context, TlasInstance};

const NODE_BYTES: u64 = std::mem::size_of::<GltfRenderNode>() as u64;
const INSTANCE_BYTES: u64 = std::mem::size_of::<TlasInstance>() as u64;

fn in_scene_nodes(scene: &Scene) -> Vec<usize> {
    (0..scene.model().doc.nodes.len())
        .filter(|&n| scene.node_world(n).is_some())
        .collect()
}

/// In-scene leaves with render nodes and no light: a TRS edit moves exactly their render nodes.
fn leaves(scene: &Scene) -> Vec<usize> {
    in_scene_nodes(scene)
        .into_iter()
        .filter(|&n| {
            let node = &scene.model().doc.nodes[n];
            node.children.is_empty()
                && extensions::node_light(node).is_none()
                && !scene.registry().render_nodes_for_node(n).is_empty()
        })
        .collect()
}

fn nudge(rng: &mut Rng, node: &doc::Node) -> Trs {
    let mut trs = Trs::of_node(node);
    trs.translation[rng.below(3) as usize] += 0.1 + rng.unit();
    if rng.below(2) == 0 {
        let q =
            glam::Quat::from_rotation_y(rng.unit() * 3.0) * glam::Quat::from_array(trs.rotation);
        trs.rotation = q.normalize().to_array();
    }
    if rng.below(8) == 0 {
        // A mirroring scale: the instance must get TRIANGLE_FLIP_FACING.
        trs.scale[0] = -trs.scale[0];
    }
    trs
}

fn assert_leaf_edit(report: &SyncReport, count: usize, total: usize, what: &str) {
    let all = count as f64 > ALL_DIRTY_FRACTION * total as f64;
    let entries = if all { total } else { count };
    assert_eq!(report.render_node_entries, entries, "{what}: SSBO entries");
    assert_eq!(
        report.render_node_bytes,
        entries as u64 * NODE_BYTES,
        "{what}: SSBO bytes"
    );
    assert_eq!(report.render_nodes_full, all, "{what}: full upload");
    assert_eq!(report.tlas_instances, entries, "{what}: TLAS instances");
    assert_eq!(
        report.tlas_instance_bytes,
        entries as u64 * INSTANCE_BYTES,
        "{what}: TLAS bytes"
    );
    assert_ne!(
        report.tlas_op,
        TlasOp::None,
        "{what}: TLAS refit or rebuild"
    );
    assert_eq!(report.blas_built, 0, "{what}: no BLAS work");
    assert_eq!(report.geometry_bytes, 0, "{what}: no vertex upload");
    assert_eq!(report.material_entries, 0, "{what}: no material upload");
    assert_eq!(report.light_entries, 0, "{what}: no light upload");
    assert!(!report.scene_table_written, "{what}: scene table untouched");
    assert_eq!(
        report.staged_bytes,
        report.render_node_bytes + report.tlas_instance_bytes,
        "{what}: nothing else staged"
    );
}

/// Runs `steps` random edits on `scene`, syncing and validating after each.
fn run(ctx: &Context, mut scene: Scene, steps: usize, seed: u64, name: &str) {
    let mut rng = Rng(seed);
    let mut gpu = GpuScene::new(ctx, &mut scene).expect("GpuScene::new");
    common::assert_in_sync(ctx, &gpu, &scene, &format!("{name}: initial"));
    let mut removed_root: Option<doc::Index<doc::Node>> = None;
    let mut kinds = [0usize; 7];
    for step in 0..steps {
        let what = format!("{name} step {step}");
        let kind = rng.below(12) as usize;
        let mut expect_leaf: Option<usize> = None;
        let mut expect_material = false;
        let mut expect_primitives = false;
        let nodes = in_scene_nodes(&scene);
        let leaf_list = leaves(&scene);
        let k = match kind {
            0..=4 if !leaf_list.is_empty() => {
                let n = leaf_list[rng.below(leaf_list.len() as u64) as usize];
                let trs = nudge(&mut rng, &scene.model().doc.nodes[n]);
                scene.set_node_trs(n, trs).unwrap();
                scene.update_world_matrices();
                expect_leaf = Some(scene.registry().render_nodes_for_node(n).len());
                0
            }
            5 | 6 if !nodes.is_empty() => {
                // Any node, inner ones included: whole subtrees move.
                for _ in 0..1 + rng.below(3) {
                    let n = nodes[rng.below(nodes.len() as u64) as usize];
                    let trs = nudge(&mut rng, &scene.model().doc.nodes[n]);
                    scene.set_node_trs(n, trs).unwrap();
                }
                scene.update_world_matrices();
                1
            }
            7 if !nodes.is_empty() => {
                let n = nodes[rng.below(nodes.len() as u64) as usize];
                let visible = extensions::node_visible(&scene.model().doc.nodes[n]);
                scene.set_node_visible(n, !visible).unwrap();
                scene.update_world_matrices();
                2
            }
            8 | 9 if !scene.model().doc.materials.is_empty() => {
                let doc = &mut scene.model_mut().doc;
                let m = rng.below(doc.materials.len() as u64) as usize;
                let mat = &mut doc.materials[m];
                if rng.below(2) == 0 {
                    mat.double_sided = Some(!mat.double_sided());
                } else {
                    mat.pbr_metallic_roughness
                        .get_or_insert_with(Default::default)
                        .roughness_factor = Some(f64::from(rng.unit()));
                }
                if rng.below(4) == 0 {
                    mat.alpha_mode = Some(if mat.alpha_mode() == doc::AlphaMode::Opaque {
                        doc::AlphaMode::Mask
                    } else {
                        doc::AlphaMode::Opaque
                    });
                }
                scene.parse_scene().unwrap();
                expect_material = true;
                3
            }
            10 => {
                // Structural: take a root out of the scene, or put it back (count changes).
                let s = scene.scene_index().unwrap_or(0);
                let roots = &mut scene.model_mut().doc.scenes[s].nodes;
                match removed_root.take() {
                    Some(r) => roots.push(r),
                    None if roots.len() > 1 => removed_root = roots.pop(),
                    None => {}
                }
                scene.parse_scene().unwrap();
                4
            }
            11 => {
                // Geometry: flip a triangle primitive to points and back (BLAS rebuild; points
                // get no BLAS).
                let doc = &mut scene.model_mut().doc;
                let Some(mesh) = doc.meshes.first_mut() else {
                    continue;
                };
                let prim = &mut mesh.primitives[0];
                prim.mode = Some(match prim.mode() {
                    doc::Mode::Points => doc::Mode::Triangles,
                    doc::Mode::Triangles => doc::Mode::Points,
                    _ => continue,
                });
                scene.parse_scene().unwrap();
                expect_primitives = true;
                5
            }
            _ => 6,
        };
        kinds[k] += 1;
        let dirty_primitives = scene.dirty().primitives;
        let report = gpu.update_scene_changes(ctx, &mut scene).expect("sync");
        common::assert_in_sync(ctx, &gpu, &scene, &what);
        if let Some(count) = expect_leaf {
            assert_leaf_edit(&report, count, scene.render_nodes().len(), &what);
        }
        if expect_material {
            assert!(
                report.material_entries <= 1,
                "{what}: one material entry at most"
            );
            assert_eq!(
                report.blas_built, 0,
                "{what}: no BLAS work for a material edit"
            );
        }
        if expect_primitives {
            assert!(dirty_primitives, "{what}: mode change marks primitives");
            let traceable = gpu
                .geometry()
                .records()
                .iter()
                .filter(|r| r.flags & lucent_render::gpu_types::PRIM_HAS_BLAS != 0)
                .count();
            assert_eq!(
                report.blas_built, traceable,
                "{what}: every traceable BLAS rebuilt"
            );
            assert_eq!(report.tlas_op, TlasOp::Build, "{what}: TLAS rebuilt");
        }
        if !dirty_primitives {
            assert_eq!(
                report.blas_built, 0,
                "{what}: BLAS only when primitives change"
            );
        }
        // Nothing left to do: a second sync is a no-op.
        let again = gpu.update_scene_changes(ctx, &mut scene).expect("sync");
        assert!(again.is_noop(), "{what}: second sync did work: {again:?}");
    }
    eprintln!("{name}: {steps} steps (leaf TRS, subtree TRS, visibility, material, structure, geometry, skipped) = {kinds:?}");
    gpu.destroy(ctx);
    common::assert_clean_so_far(ctx);
}

#[test]
fn random_edits_on_the_demo() {
    let ctx = common::context();
    let scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    run(&ctx, scene, 60, 0x5EED, "demo");
    common::finish(ctx);
}

#[test]
fn random_edits_on_corpus_models() {
    let Some(corpus) = lucent_testdata::corpus() else {
        return;
    };
    let ctx = common::context();
    for (i, name) in [
        "2CylinderEngine",
        "SimpleInstancing",
        "MeshPrimitiveModes",
        "VirtualCity",
        "CesiumMilkTruck",
    ]
    .iter()
    .enumerate()
    {
        let scene = Scene::load(&corpus.model(name).path, &Default::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        run(&ctx, scene, 25, 0xC0FFEE + i as u64, name);
    }
    common::finish(ctx);
}

#[test]
fn one_leaf_edit_uploads_exactly_its_entries() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let wheel = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some("WheelFront"))
        .unwrap();
    let range = scene.registry().render_nodes_for_node(wheel);
    let mut trs = Trs::of_node(&scene.model().doc.nodes[wheel]);
    trs.translation[0] += 0.5;
    scene.set_node_trs(wheel, trs).unwrap();
    scene.update_world_matrices();
    let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert_eq!(range.len(), 1);
    assert_leaf_edit(&report, 1, scene.render_nodes().len(), "wheel");
    assert_eq!(report.render_node_bytes, NODE_BYTES);
    assert_eq!(report.tlas_op, TlasOp::Update, "a move refits");
    let gpu_nodes = gpu.read_render_nodes(&ctx).unwrap();
    assert_eq!(
        gpu_nodes[range.start],
        GltfRenderNode::from_render_node(&scene.render_nodes()[range.start])
    );
    common::assert_in_sync(&ctx, &gpu, &scene, "after wheel edit");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// A duplicate appends: once the arrays have grown (with headroom), the next copy uploads
/// only its own render nodes and TLAS instances, the TLAS is rebuilt for the new count, and
/// the mirror stays in sync through the copy and its undo.
#[test]
fn a_duplicate_uploads_only_the_copy() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let wheel = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some("WheelFront"))
        .unwrap();
    let copies = scene.registry().render_nodes_for_node(wheel).len();
    for round in 0..3 {
        let what = format!("duplicate {round}");
        let before = scene.render_nodes().len();
        scene
            .apply(lucent_scene::editor::Edit::Duplicate { node: wheel })
            .unwrap();
        assert_eq!(scene.render_nodes().len(), before + copies, "{what}");
        let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        common::assert_in_sync(&ctx, &gpu, &scene, &what);
        if round > 0 {
            assert!(
                !report.render_nodes_full,
                "{what}: no full upload: {before} + {copies}, {report:?}"
            );
            assert_eq!(report.render_node_entries, copies, "{what}: SSBO entries");
            assert_eq!(report.tlas_instances, copies, "{what}: TLAS instances");
            assert_eq!(
                report.tlas_op,
                TlasOp::Build,
                "{what}: new count, new build"
            );
            assert_eq!(report.blas_built, 0, "{what}: geometry reused");
        }
    }
    scene.undo().unwrap();
    gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    common::assert_in_sync(&ctx, &gpu, &scene, "after undo");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn the_validator_catches_drift() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    // Edit the scene and throw the dirty flags away: the GPU is now stale.
    let body = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some("Body"))
        .unwrap();
    let mut trs = Trs::of_node(&scene.model().doc.nodes[body]);
    trs.translation[1] += 1.0;
    scene.set_node_trs(body, trs).unwrap();
    scene.set_node_visible(body, false).unwrap();
    scene.update_world_matrices();
    scene.model_mut().doc.materials[0].double_sided = Some(true);
    scene.parse_scene().unwrap();
    scene.take_dirty();
    let found = gpu.validate(&ctx, &scene).unwrap();
    let kinds: std::collections::BTreeSet<_> =
        found.iter().map(|m| format!("{:?}", m.kind)).collect();
    eprintln!(
        "{}",
        found
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
    for k in ["RenderNode", "TlasInstance", "Tlas", "Material"] {
        assert!(kinds.contains(k), "{k} drift not reported: {kinds:?}");
    }
    assert!(
        found.iter().any(|m| m.message.contains("mask 0xff != 0x0")),
        "hidden node still unmasked in the instance buffer"
    );
    assert!(
        found
            .iter()
            .any(|m| m.message.contains("hits this render node, which is hidden")),
        "hidden node still hit in the built TLAS"
    );
    assert!(
        found.iter().any(|m| m.message.contains("flags")),
        "double-sided flag change"
    );
    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// A light edit (`SetLight`) reaches the GPU on the next sync: the lights are uploaded, no
/// render node or TLAS instance is, and the validator finds the lights SSBO equal to the
/// lights computed from the edited document; undo does the same back.
#[test]
fn a_light_edit_uploads_the_lights_and_nothing_else() {
    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let patch = serde_json::json!({"intensity": 9.0, "color": [0.2, 0.4, 1.0]});
    scene
        .apply(lucent_scene::editor::Edit::SetLight { light: 0, patch })
        .unwrap();
    for what in ["after the edit", "after its undo"] {
        let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_eq!(report.light_entries, scene.lights().len(), "{what}");
        assert!(report.light_bytes > 0, "{what}");
        assert_eq!(report.render_node_entries, 0, "{what}");
        assert_eq!(report.tlas_op, TlasOp::None, "{what}");
        common::assert_in_sync(&ctx, &gpu, &scene, what);
        scene.undo().unwrap();
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}
