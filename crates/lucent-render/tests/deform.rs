//! Skinned and morphed geometry deformed on the GPU: the deformed vertices read back against
//! the scene's CPU reference (`lucent_scene::deform_reference`) in the bind pose and after
//! posing (joint TRS edits, morph weights), what one sync deforms, uploads, refits and
//! rebuilds, and edits of deformed characters (duplicate, delete, undo) with the validator
//! clean after each.

mod common;

use std::collections::BTreeSet;

use glam::{Quat, Vec3};
use lucent_render::{GpuScene, TlasOp, DEFAULT_BLAS_REFITS};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::editor::Edit;
use lucent_scene::flatten::NONE;
use lucent_scene::{deform_reference, Scene, Trs};
use lucent_vk::Context;

/// Positions may differ from the reference by this fraction of the deformed bounds' diagonal.
const POSITION_TOLERANCE: f32 = 1e-4;
/// Normals and tangent directions (unit vectors) may differ by this much per component.
const DIRECTION_TOLERANCE: f32 = 1e-3;

/// The skinned and morphed corpus models (BrainStem is the largest: ~35k deformed vertices).
const MODELS: &[&str] = &[
    "RiggedSimple",
    "CesiumMan",
    "MorphStressTest",
    "AnimatedMorphCube",
    "AG_Animation_Skin_02",
    "BrainStem",
];

fn load(name: &str) -> Option<Scene> {
    let corpus = lucent_testdata::corpus()?;
    let path = &corpus.model(name).path;
    Some(Scene::load(path, &Default::default()).unwrap_or_else(|e| panic!("{name}: {e}")))
}

fn max_abs<const N: usize>(got: &[[f32; N]], want: &[[f32; N]]) -> f32 {
    got.iter()
        .zip(want)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(
            0.0f32,
            |m, e| if e.is_nan() { f32::INFINITY } else { m.max(e) },
        )
}

fn diagonal(p: &[[f32; 3]]) -> f32 {
    let lo = p.iter().fold(Vec3::INFINITY, |m, v| m.min(Vec3::from(*v)));
    let hi = p
        .iter()
        .fold(Vec3::NEG_INFINITY, |m, v| m.max(Vec3::from(*v)));
    if p.is_empty() {
        0.0
    } else {
        (hi - lo).length()
    }
}

/// Worst errors over every deformation: (position error / diagonal, direction error).
fn compare_with_reference(ctx: &Context, gpu: &GpuScene, scene: &Scene, label: &str) -> (f32, f32) {
    let defs = scene.deformations();
    assert_eq!(gpu.deformation_count(), defs.len(), "{label}: deformations");
    let (mut worst_p, mut worst_d) = (0.0f32, 0.0f32);
    for (d, def) in defs.iter().enumerate() {
        let got = gpu
            .read_deformed_vertices(ctx, d)
            .expect("readback")
            .expect("deformation exists");
        let geometry = scene.primitive_geometry(def.render_prim).expect("geometry");
        let inputs = scene.deform_inputs(def.render_prim).expect("inputs");
        let joints = (def.skin != NONE).then(|| scene.joint_matrices(def.skin));
        let want = deform_reference(&geometry, &inputs, &def.weights, joints);
        assert_eq!(got.positions.len(), want.positions.len(), "{label} #{d}");
        assert_eq!(got.normals.len(), want.normals.len(), "{label} #{d}");
        assert_eq!(got.tangents.len(), want.tangents.len(), "{label} #{d}");
        let diag = diagonal(&want.positions).max(f32::MIN_POSITIVE);
        let p = max_abs(&got.positions, &want.positions) / diag;
        let n = max_abs(&got.normals, &want.normals);
        let t = max_abs(&got.tangents, &want.tangents);
        assert!(
            p <= POSITION_TOLERANCE,
            "{label}: deformation {d} positions off by {p:e} of the diagonal {diag}"
        );
        assert!(
            n <= DIRECTION_TOLERANCE && t <= DIRECTION_TOLERANCE,
            "{label}: deformation {d} normals off by {n:e}, tangents by {t:e}"
        );
        worst_p = worst_p.max(p);
        worst_d = worst_d.max(n).max(t);
    }
    (worst_p, worst_d)
}

/// Every deformation's deformed positions, read back.
fn deformed_positions(ctx: &Context, gpu: &GpuScene) -> Vec<Vec<[f32; 3]>> {
    (0..gpu.deformation_count())
        .map(|d| {
            gpu.read_deformed_vertices(ctx, d)
                .unwrap()
                .unwrap()
                .positions
        })
        .collect()
}

/// The joint nodes of every skin.
fn joints(scene: &Scene) -> BTreeSet<usize> {
    scene
        .model()
        .doc
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().map(|j| j.value()))
        .collect()
}

/// Pose `k`: every joint turned from its rest rotation about an axis of its own by an angle
/// growing with `k` (joint TRS edits through the transform fast path).
fn pose_joints(scene: &mut Scene, rest: &[(usize, Trs)], k: usize) {
    for (i, (n, trs)) in rest.iter().enumerate() {
        let axis = [Vec3::X, Vec3::Y, Vec3::Z][i % 3];
        let angle = 0.15 * k as f32 * (1.0 + (i % 4) as f32 * 0.25);
        let q = Quat::from_array(trs.rotation) * Quat::from_axis_angle(axis, angle);
        scene
            .set_node_trs(
                *n,
                Trs {
                    rotation: q.normalize().to_array(),
                    ..*trs
                },
            )
            .unwrap();
    }
    scene.update_world_matrices();
}

/// Morph pose `k`: every node's (or mesh's) weights set to a pattern of `k`.
fn pose_weights(scene: &mut Scene, k: usize) -> bool {
    let mut changed = false;
    let doc = &mut scene.model_mut().doc;
    let targets: Vec<usize> = doc
        .meshes
        .iter()
        .map(|m| {
            m.primitives
                .iter()
                .map(|p| p.targets.len())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let weights = |n: usize| -> Vec<f64> {
        (0..n)
            .map(|t| (((t + k) % 5) as f64 * 0.2 + 0.1 * k as f64).min(1.0))
            .collect()
    };
    for (m, mesh) in doc.meshes.iter_mut().enumerate() {
        if targets[m] > 0 {
            mesh.weights = Some(weights(targets[m]));
            changed = true;
        }
    }
    for node in doc.nodes.iter_mut() {
        if let (Some(w), Some(m)) = (&mut node.weights, node.mesh) {
            *w = weights(targets[m.value()]);
        }
    }
    if changed {
        scene.parse_scene().unwrap();
    }
    changed
}

#[test]
fn deformed_vertices_match_the_cpu_reference_in_the_bind_pose_and_posed() {
    if lucent_testdata::corpus().is_none() {
        return;
    }
    let ctx = common::context();
    for name in MODELS {
        let mut scene = load(name).unwrap();
        eprintln!("{name}: {} deformations", scene.deformations().len());
        assert!(
            !scene.deformations().is_empty(),
            "{name} has skinned or morphed primitives"
        );
        let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: bind pose"));
        let bind = compare_with_reference(&ctx, &gpu, &scene, &format!("{name}: bind pose"));
        let bind_positions = deformed_positions(&ctx, &gpu);
        eprintln!(
            "{name}: bind pose: max error {:.2e} of the diagonal, {:.2e} directions",
            bind.0, bind.1
        );
        let rest: Vec<(usize, Trs)> = joints(&scene)
            .into_iter()
            .map(|n| (n, Trs::of_node(&scene.model().doc.nodes[n])))
            .collect();
        for k in 1..=2 {
            let label = format!("{name}: pose {k}");
            if !rest.is_empty() {
                pose_joints(&mut scene, &rest, k);
            }
            pose_weights(&mut scene, k);
            let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
            assert!(
                report.mismatches.is_empty(),
                "{label}: {:?}",
                report.mismatches
            );
            assert!(report.deformed > 0, "{label}: nothing deformed: {report:?}");
            common::assert_in_sync(&ctx, &gpu, &scene, &label);
            let e = compare_with_reference(&ctx, &gpu, &scene, &label);
            // The pose moved the geometry (the comparison above is not of two bind poses).
            let moved = deformed_positions(&ctx, &gpu)
                .iter()
                .zip(&bind_positions)
                .map(|(a, b)| max_abs(a, b) / diagonal(b).max(f32::MIN_POSITIVE))
                .fold(0.0f32, f32::max);
            assert!(moved > 1e-2, "{label}: the pose moved nothing ({moved:e})");
            eprintln!(
                "{label}: max error {:.2e} of the diagonal, {:.2e} directions",
                e.0, e.1
            );
        }
        gpu.destroy(&ctx);
    }
    common::finish(ctx);
}

#[test]
fn a_joint_edit_deforms_uploads_and_refits_only_what_it_moved_then_rebuilds_after_the_limit() {
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let ctx = common::context();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    assert_eq!(scene.deformations().len(), 1);
    let skin = scene.deformations()[0].skin;
    let joint_count = scene.joint_matrices(skin).len() as u64;
    let rest: Vec<(usize, Trs)> = joints(&scene)
        .into_iter()
        .take(3)
        .map(|n| (n, Trs::of_node(&scene.model().doc.nodes[n])))
        .collect();
    let vertices = scene
        .primitive_geometry(scene.deformations()[0].render_prim)
        .unwrap()
        .positions
        .len() as u64;
    for k in 1..=DEFAULT_BLAS_REFITS as usize + 1 {
        pose_joints(&mut scene, &rest, k);
        let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_eq!(r.deformed, 1, "frame {k}: {r:?}");
        assert_eq!(r.deformed_vertices, vertices, "frame {k}");
        assert_eq!(
            r.deform_upload_bytes,
            joint_count * 64,
            "frame {k}: one skin's matrices"
        );
        assert!(!r.deformations_recreated, "frame {k}");
        assert_eq!(r.blas_built, 0, "frame {k}: no static BLAS rebuilt");
        if k <= DEFAULT_BLAS_REFITS as usize {
            assert_eq!(
                (r.deformed_blas_refit, r.deformed_blas_rebuilt),
                (1, 0),
                "frame {k}"
            );
        } else {
            assert_eq!(
                (r.deformed_blas_refit, r.deformed_blas_rebuilt),
                (0, 1),
                "frame {k}"
            );
        }
        assert_ne!(
            r.tlas_op,
            TlasOp::None,
            "frame {k}: the TLAS follows its BLAS"
        );
        assert!(r.mismatches.is_empty(), "frame {k}: {:?}", r.mismatches);
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("frame {k}"));
    }
    // Nothing changed: nothing deformed, uploaded or refit.
    let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
    assert!(r.is_noop(), "{r:?}");
    compare_with_reference(&ctx, &gpu, &scene, "after the refits");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// A crowd built together does not rebuild all at once: with the default limit of 8 refits,
/// nine characters posed every frame rebuild one BLAS a frame, each in its turn.
#[test]
fn a_crowd_spreads_its_blas_rebuilds_over_the_frames() {
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let span = DEFAULT_BLAS_REFITS as usize + 1;
    let root = scene.model().doc.scenes[0].nodes[0].value();
    for _ in 1..span {
        scene.apply(Edit::Duplicate { node: root }).unwrap();
    }
    scene.update_world_matrices();
    let ctx = common::context();
    let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    assert_eq!(scene.deformations().len(), span);
    for k in 1..=2 * span {
        scene
            .set_pose(&AnimationSelection::All, k as f32 / 30.0)
            .unwrap();
        let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_eq!(r.deformed, span, "frame {k}: every character moves");
        assert_eq!(
            (r.deformed_blas_refit, r.deformed_blas_rebuilt),
            (span - 1, 1),
            "frame {k}"
        );
        assert!(r.mismatches.is_empty(), "frame {k}: {:?}", r.mismatches);
    }
    common::assert_in_sync(&ctx, &gpu, &scene, "after the crowd's frames");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn deformed_nodes_reference_their_own_entry_and_blas_static_nodes_the_shared_one() {
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let ctx = common::context();
    let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let base = scene.render_primitives().len() as u32;
    let nodes = gpu.read_render_nodes(&ctx).unwrap();
    let instances = gpu.read_tlas_instances(&ctx).unwrap();
    let mut deformed = 0;
    for (i, rn) in scene.render_nodes().iter().enumerate() {
        match scene.deformation_of(i as u32) {
            Some(d) => {
                deformed += 1;
                assert_eq!(nodes[i].render_prim_id as u32, base + d, "SSBO {i}");
                assert_eq!(instances[i].custom_index(), base + d, "instance {i}");
                assert_eq!(
                    instances[i].blas_address,
                    gpu.deformation_blas_address(d as usize)
                );
                assert_ne!(
                    instances[i].blas_address,
                    gpu.blas_address(rn.render_prim as usize)
                );
            }
            None => {
                assert_eq!(nodes[i].render_prim_id as u32, rn.render_prim);
                assert_eq!(
                    instances[i].blas_address,
                    gpu.blas_address(rn.render_prim as usize)
                );
            }
        }
    }
    assert!(deformed > 0);
    // The deformed entry shares UVs and indices with its source and reads deformed positions.
    let records = gpu.geometry().records();
    for (d, def) in scene.deformations().iter().enumerate() {
        let (e, s) = (
            &records[base as usize + d],
            &records[def.render_prim as usize],
        );
        assert_eq!((e.uv0, e.indices, e.colors), (s.uv0, s.indices, s.colors));
        assert_ne!(e.positions, s.positions);
        let out = gpu.deformed_vertex_buffer().unwrap();
        let start = out.device_address().unwrap();
        assert!(e.positions >= start && e.positions < start + out.size());
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn editing_deformed_characters_keeps_the_mirror_in_sync() {
    let ctx = common::context();
    for name in ["RiggedSimple", "CesiumMan"] {
        let Some(mut scene) = load(name) else {
            return;
        };
        let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        let before = scene.deformations().len();
        // The root of the character: the first root node of the scene.
        let roots: Vec<usize> = (0..scene.model().doc.nodes.len())
            .filter(|&n| scene.node_parent(n).is_none())
            .collect();
        let root = roots[0];
        scene.apply(Edit::Duplicate { node: root }).unwrap();
        let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert!(
            r.mismatches.is_empty(),
            "{name} duplicate: {:?}",
            r.mismatches
        );
        assert!(
            scene.deformations().len() > before,
            "{name}: the copy deforms too"
        );
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: duplicated"));
        compare_with_reference(&ctx, &gpu, &scene, &format!("{name}: duplicated"));
        // Move the copy: its deformation moves, the original's does not.
        let copy = scene.model().doc.nodes.len() - 1;
        let copy_root = (0..scene.model().doc.nodes.len())
            .rev()
            .find(|&n| scene.node_parent(n).is_none())
            .unwrap_or(copy);
        let trs = Trs::of_node(&scene.model().doc.nodes[copy_root]);
        scene
            .set_node_trs(
                copy_root,
                Trs {
                    translation: [
                        trs.translation[0] + 1.5,
                        trs.translation[1],
                        trs.translation[2],
                    ],
                    ..trs
                },
            )
            .unwrap();
        scene.update_world_matrices();
        let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert!(
            r.mismatches.is_empty(),
            "{name} moved copy: {:?}",
            r.mismatches
        );
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: copy moved"));
        compare_with_reference(&ctx, &gpu, &scene, &format!("{name}: copy moved"));
        // Delete the copy, then the original; undo both.
        scene.apply(Edit::Delete { node: copy_root }).unwrap();
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_eq!(scene.deformations().len(), before, "{name}: copy deleted");
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: copy deleted"));
        scene.apply(Edit::Delete { node: root }).unwrap();
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: all deleted"));
        assert!(scene.undo().unwrap());
        assert!(scene.undo().unwrap());
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: undone"));
        compare_with_reference(&ctx, &gpu, &scene, &format!("{name}: undone"));
        gpu.destroy(&ctx);
    }
    common::finish(ctx);
}

/// Overwrite `bytes` at `offset` of `buffer` on the GPU, behind the mirror's back.
fn poke(ctx: &Context, buffer: &lucent_vk::Buffer, offset: u64, bytes: &[u8]) {
    let mut up = lucent_vk::StagingUploader::new(ctx, 1 << 16).unwrap();
    up.write(ctx, buffer, offset, bytes).unwrap();
    up.flush(ctx).unwrap();
    up.destroy(ctx);
}

#[test]
fn the_validator_names_wrong_deformed_vertices_entries_and_blas() {
    use lucent_render::MismatchKind as K;
    let Some(mut scene) = load("CesiumMan") else {
        return;
    };
    let ctx = common::context();
    let gpu = GpuScene::new(&ctx, &mut scene).unwrap();
    let base = scene.render_primitives().len();
    let node = (0..scene.render_nodes().len())
        .find(|&i| scene.deformation_of(i as u32) == Some(0))
        .unwrap();
    let has = |m: &[lucent_render::Mismatch], kind, index, text: &str| {
        m.iter()
            .any(|m| m.kind == kind && m.index == index && m.message.contains(text))
    };
    // A deformed position moved by far more than the tolerance.
    let out = gpu.deformed_vertex_buffer().unwrap();
    let entry = gpu.geometry().records()[base];
    let offset = entry.positions - out.device_address().unwrap() + 12 * 5;
    let held = ctx.read_buffer(out, offset, 4).unwrap();
    let x = f32::from_le_bytes(held[..4].try_into().unwrap());
    poke(&ctx, out, offset, &(x + 0.5).to_le_bytes());
    let m = gpu.validate(&ctx, &scene).unwrap();
    assert!(
        has(&m, K::Geometry, Some(base), "deformed positions: vertex 5"),
        "{m:?}"
    );
    poke(&ctx, out, offset, &x.to_le_bytes());
    common::assert_in_sync(&ctx, &gpu, &scene, "restored");

    // The deformed node's SSBO entry pointing at the bind-pose (source) entry.
    let stride = std::mem::size_of::<lucent_render::GltfRenderNode>() as u64;
    let mut rn = gpu.read_render_nodes(&ctx).unwrap()[node];
    rn.render_prim_id = scene.render_nodes()[node].render_prim as i32;
    poke(
        &ctx,
        gpu.render_node_buffer(),
        node as u64 * stride,
        bytemuck::bytes_of(&rn),
    );
    let m = gpu.validate(&ctx, &scene).unwrap();
    assert!(
        has(
            &m,
            K::RenderNode,
            Some(node),
            "the entry of its deformation"
        ),
        "{m:?}"
    );
    rn.render_prim_id = (base) as i32;
    poke(
        &ctx,
        gpu.render_node_buffer(),
        node as u64 * stride,
        bytemuck::bytes_of(&rn),
    );

    // Its TLAS instance referencing the shared (bind-pose) BLAS.
    let mut inst = gpu.read_tlas_instances(&ctx).unwrap()[node];
    let own = inst.blas_address;
    inst.blas_address = gpu.blas_address(scene.render_nodes()[node].render_prim as usize);
    let buffer = gpu.tlas_instance_buffer().unwrap();
    poke(&ctx, buffer, node as u64 * 64, bytemuck::bytes_of(&inst));
    let m = gpu.validate(&ctx, &scene).unwrap();
    let source = scene.render_nodes()[node].render_prim;
    assert!(
        has(
            &m,
            K::TlasInstance,
            Some(node),
            &format!("references the BLAS of primitive entry {source}, expected {base}")
        ),
        "{m:?}"
    );
    inst.blas_address = own;
    poke(&ctx, buffer, node as u64 * 64, bytemuck::bytes_of(&inst));
    common::assert_in_sync(&ctx, &gpu, &scene, "restored");
    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// The models' own animations (`Scene::set_pose`) at several times: every sync deforms what the
/// pose changed, the result matches the CPU reference and the validator is clean; clearing the
/// pose returns to the bind-pose vertices.
#[test]
fn animation_poses_deform_like_the_cpu_reference() {
    use lucent_scene::anim::{summaries, AnimationSelection};
    if lucent_testdata::corpus().is_none() {
        return;
    }
    let ctx = common::context();
    let mut animated = 0;
    for name in MODELS {
        let mut scene = load(name).unwrap();
        let duration = summaries(scene.model())
            .iter()
            .map(|s| s.duration)
            .fold(0.0f32, f32::max);
        if duration == 0.0 {
            eprintln!("{name}: no animation (posed by joint edits in the test above)");
            continue;
        }
        animated += 1;
        let mut gpu = GpuScene::new(&ctx, &mut scene).unwrap();
        let bind = deformed_positions(&ctx, &gpu);
        let mut moved = 0.0f32;
        for f in [0.2f32, 0.45, 0.8] {
            let label = format!("{name} at {:.2} s", f * duration);
            scene
                .set_pose(&AnimationSelection::All, f * duration)
                .unwrap();
            let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
            assert!(r.mismatches.is_empty(), "{label}: {:?}", r.mismatches);
            assert!(r.deformed > 0, "{label}: {r:?}");
            common::assert_in_sync(&ctx, &gpu, &scene, &label);
            let e = compare_with_reference(&ctx, &gpu, &scene, &label);
            eprintln!(
                "{label}: max error {:.2e} of the diagonal, {:.2e} directions",
                e.0, e.1
            );
            moved = deformed_positions(&ctx, &gpu)
                .iter()
                .zip(&bind)
                .map(|(a, b)| max_abs(a, b) / diagonal(b).max(f32::MIN_POSITIVE))
                .fold(moved, f32::max);
        }
        assert!(
            moved > 1e-3,
            "{name}: the animation moved nothing ({moved:e})"
        );
        scene.clear_pose();
        gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        common::assert_in_sync(&ctx, &gpu, &scene, &format!("{name}: pose cleared"));
        let back = deformed_positions(&ctx, &gpu);
        for (d, (a, b)) in back.iter().zip(&bind).enumerate() {
            let e = max_abs(a, b) / diagonal(b).max(f32::MIN_POSITIVE);
            assert!(
                e <= POSITION_TOLERANCE,
                "{name}: deformation {d} not back in the bind pose ({e:e})"
            );
        }
        gpu.destroy(&ctx);
    }
    assert!(animated >= 4, "{animated} animated models");
    common::finish(ctx);
}
