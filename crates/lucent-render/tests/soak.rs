//! Soak: a long run of random edits of every kind `lucent_scene::editor::Edit` has, with undo
//! and redo mixed in, on the demo scene (plus tests/data models merged into it). After every
//! step the GPU mirror is synced (`update_scene_changes`, which takes the scene's dirty
//! flags) and read back by the validator: 0 mismatches, no validation-layer warning or error,
//! nothing left dirty, and a second sync finds nothing to do. An undo straight after an edit
//! must give back the render nodes from before it, and a redo straight after that those from
//! after it; an edit that is refused must change nothing.
//!
//! `LUCENT_SOAK_EDITS` sets the number of steps (default 300, a few seconds on lavapipe),
//! `LUCENT_SOAK_SEED` the seed. With 1000 steps or more, the resident set after all of them
//! must be within 10% of the one after the first tenth. Below that the first tenth (under 100
//! steps) still falls in the warm-up — allocator pools, pipeline and descriptor caches, the
//! scene growing to its working size — so a comparison there would measure warm-up, not a
//! leak. (With Debian's validation layer 1.3.239 and synchronization validation on, the
//! layer's own growth fails that check; docs/RELIABILITY.md has the figures.) A failure names
//! the seed, the step and the edit, which reproduces it.

mod common;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;

use common::Rng;
use lucent_render::{GpuScene, GpuSceneOptions};
use lucent_scene::editor::Edit;
use lucent_scene::{RenderNode, Scene};
use serde_json::{json, Value};

const DEFAULT_STEPS: usize = 300;
const DEFAULT_SEED: u64 = 0x50A6_2026;
/// Above these the scene only shrinks (delete or undo), so that a long run stays small;
/// below the minimums a delete becomes a duplicate or a merge, so that it does not dwindle.
const MAX_NODES: usize = 64;
const MAX_RENDER_NODES: usize = 400;
const MIN_NODES: usize = 12;
const MIN_RENDER_NODES: usize = 8;
/// The memory check applies from this many steps on (see the top of the file).
const MEMORY_CHECK_FROM: usize = 1000;
const MEMORY_GROWTH_LIMIT: f64 = 1.10;
/// tests/data models `MergeScene` appends.
const MERGE_FILES: &[&str] = &[
    "Box/Box.gltf",
    "AnimatedMorphCube/AnimatedMorphCube.gltf",
    "MeshPrimitiveModes/MeshPrimitiveModes.gltf",
    "SimpleInstancing/SimpleInstancing.glb",
    "SimpleSparseAccessor/SimpleSparseAccessor.gltf",
    "TriangleWithoutIndices/TriangleWithoutIndices.gltf",
];

/// One step of the run.
#[derive(Debug, Clone)]
enum Step {
    Edit(Edit),
    Undo,
    Redo,
}

/// The kinds of step, for the tally; `Edit` kinds in the order of `EditOp`.
const KINDS: &[&str] = &[
    "set_trs",
    "translate",
    "set_matrix",
    "set_visible",
    "rename",
    "duplicate",
    "delete",
    "add_node",
    "reparent",
    "set_material",
    "set_light",
    "set_camera",
    "assign_material",
    "merge_mesh",
    "merge_scene",
    "compact",
    "undo",
    "redo",
];

fn kind_of(step: &Step) -> usize {
    match step {
        Step::Edit(e) => match e {
            Edit::SetTrs { .. } => 0,
            Edit::Translate { .. } => 1,
            Edit::SetMatrix { .. } => 2,
            Edit::SetVisible { .. } => 3,
            Edit::Rename { .. } => 4,
            Edit::Duplicate { .. } => 5,
            Edit::Delete { .. } => 6,
            Edit::AddNode { .. } => 7,
            Edit::Reparent { .. } => 8,
            Edit::SetMaterial { .. } => 9,
            Edit::SetLight { .. } => 10,
            Edit::SetCamera { .. } => 11,
            Edit::AssignMaterial { .. } => 12,
            Edit::MergeMesh { .. } => 13,
            Edit::MergeScene { .. } => 14,
            Edit::Compact => 15,
        },
        Step::Undo => 16,
        Step::Redo => 17,
    }
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => {
            let v = v.trim();
            let parsed = match v.strip_prefix("0x") {
                Some(hex) => u64::from_str_radix(hex, 16)
                    .ok()
                    .and_then(|n| n.to_string().parse().ok()),
                None => v.parse().ok(),
            };
            parsed.unwrap_or_else(|| panic!("{name}={v:?} is not a number"))
        }
        Err(_) => default,
    }
}

/// Resident set size from /proc/self/statm (its second field, in pages of 4 KiB on the
/// x86-64 and aarch64 Linux machines this runs on).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("read /proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|f| f.parse().ok())
        .expect("statm has a resident field");
    pages * 4096
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

/// The model's node and material counts: the only numbers the generator reads from the
/// document itself.
fn node_count(scene: &Scene) -> usize {
    scene.model().doc.nodes.len()
}

fn material_count(scene: &Scene) -> usize {
    scene.model().doc.materials.len()
}

/// A node index: mostly an existing node (in the scene or not), now and then one past the
/// end, which the edit must refuse.
fn pick_node(rng: &mut Rng, scene: &Scene) -> usize {
    let n = node_count(scene);
    if n == 0 || rng.below(40) == 0 {
        n + rng.below(3) as usize
    } else {
        rng.below(n as u64) as usize
    }
}

/// A (node, primitive) pair of a render node, when there is one.
fn pick_drawn(rng: &mut Rng, scene: &Scene) -> Option<(usize, usize)> {
    let nodes = scene.render_nodes();
    (!nodes.is_empty()).then(|| {
        let rn = nodes[rng.below(nodes.len() as u64) as usize];
        (rn.node as usize, rn.primitive as usize)
    })
}

/// Render nodes whose render primitive another node draws too: most likely the nodes share
/// a mesh (the demo's wheels, duplicates), which `AssignMaterial` then splits.
fn shared_drawn(scene: &Scene) -> Vec<RenderNode> {
    let nodes = scene.render_nodes();
    nodes
        .iter()
        .filter(|a| {
            nodes
                .iter()
                .any(|b| b.render_prim == a.render_prim && b.node != a.node)
        })
        .copied()
        .collect()
}

fn vec3(rng: &mut Rng, spread: f32) -> [f32; 3] {
    [
        (rng.unit() - 0.5) * spread,
        (rng.unit() - 0.5) * spread,
        (rng.unit() - 0.5) * spread,
    ]
}

fn rotation(rng: &mut Rng) -> [f32; 4] {
    let axis = glam::Vec3::from(vec3(rng, 2.0)).try_normalize();
    let q = axis.map_or(glam::Quat::IDENTITY, |a| {
        glam::Quat::from_axis_angle(a, rng.unit() * std::f32::consts::TAU)
    });
    // Not always normalized: the edit must normalize it.
    (q * (0.5 + rng.unit())).to_array()
}

fn scale(rng: &mut Rng) -> [f32; 3] {
    match rng.below(10) {
        0 => [0.0, 1.0, 1.0], // flat: a singular world matrix (see zero_scale_instances_stay_in_sync)
        1 => [-1.0, 1.0, 1.0], // mirroring: flips facing
        _ => {
            let s = 0.5 + rng.unit();
            [s, s * (0.8 + 0.4 * rng.unit()), s]
        }
    }
}

fn color(rng: &mut Rng) -> Value {
    json!([rng.unit(), rng.unit(), rng.unit(), 0.2 + 0.8 * rng.unit()])
}

/// A JSON merge patch for a material: one of the properties the GPU material table and the
/// TLAS instance flags read.
fn material_patch(rng: &mut Rng) -> Value {
    match rng.below(10) {
        0 => json!({ "doubleSided": rng.below(2) == 0 }),
        1 => {
            let mode = ["OPAQUE", "MASK", "BLEND"][rng.below(3) as usize];
            json!({ "alphaMode": mode })
        }
        2 => json!({ "alphaMode": "MASK", "alphaCutoff": rng.unit() }),
        3 => json!({ "pbrMetallicRoughness": { "baseColorFactor": color(rng) } }),
        4 => json!({ "pbrMetallicRoughness": {
            "metallicFactor": rng.unit(), "roughnessFactor": rng.unit() } }),
        5 => json!({ "emissiveFactor": [rng.unit(), rng.unit(), rng.unit()] }),
        6 => json!({ "extensions": { "KHR_materials_transmission": {
            "transmissionFactor": rng.unit() } } }),
        7 => json!({ "extensions": { "KHR_materials_emissive_strength": {
            "emissiveStrength": 1.0 + 4.0 * rng.unit() } } }),
        8 => json!({ "extensions": null }),
        // A texture the demo does not have: refused.
        _ => json!({ "normalTexture": { "index": 7 } }),
    }
}

fn light_patch(rng: &mut Rng) -> Value {
    match rng.below(6) {
        0 => json!({ "intensity": 10.0 * rng.unit() }),
        1 => json!({ "color": [rng.unit(), rng.unit(), rng.unit()] }),
        2 => json!({ "range": 0.5 + 20.0 * rng.unit() }),
        3 => json!({ "type": "point", "range": null }),
        4 => json!({ "type": "spot", "spot": {
            "innerConeAngle": 0.3 * rng.unit(), "outerConeAngle": 0.4 + 0.5 * rng.unit() } }),
        // Cone angles out of order: refused.
        _ => json!({ "type": "spot", "spot": { "innerConeAngle": 1.0, "outerConeAngle": 0.5 } }),
    }
}

fn camera_patch(rng: &mut Rng) -> Value {
    match rng.below(4) {
        0 => json!({ "perspective": { "yfov": 0.2 + 1.5 * rng.unit() } }),
        1 => json!({ "perspective": { "znear": 0.01 + rng.unit(), "zfar": null } }),
        2 => json!({ "name": "patched" }),
        // zfar before znear: refused.
        _ => json!({ "perspective": { "znear": 5.0, "zfar": 1.0 } }),
    }
}

fn merge_file(rng: &mut Rng, data: &std::path::Path) -> PathBuf {
    data.join(MERGE_FILES[rng.below(MERGE_FILES.len() as u64) as usize])
}

fn random_step(
    rng: &mut Rng,
    scene: &Scene,
    data: &std::path::Path,
    after_undo: bool,
    planned: &mut VecDeque<Step>,
) -> Step {
    if let Some(step) = planned.pop_front() {
        return step;
    }
    // A redo is only possible right after undos: give it a real chance there.
    if after_undo && rng.below(3) == 0 {
        return Step::Redo;
    }
    let full = node_count(scene) >= MAX_NODES || scene.render_nodes().len() >= MAX_RENDER_NODES;
    if full {
        return match rng.below(2) {
            0 => Step::Undo,
            _ => Step::Edit(Edit::Delete {
                node: pick_node(rng, scene),
            }),
        };
    }
    let edit = match rng.below(100) {
        0..=7 => {
            let node = pick_node(rng, scene);
            let mut e = Edit::SetTrs {
                node,
                translation: (rng.below(3) != 0).then(|| vec3(rng, 4.0)),
                rotation: (rng.below(2) == 0).then(|| rotation(rng)),
                scale: (rng.below(3) == 0).then(|| scale(rng)),
            };
            if let Edit::SetTrs {
                translation: t @ None,
                rotation: None,
                scale: None,
                ..
            } = &mut e
            {
                *t = Some(vec3(rng, 1.0));
            }
            e
        }
        8..=15 => Edit::Translate {
            node: pick_node(rng, scene),
            offset: vec3(rng, 1.0),
        },
        16..=20 => {
            let mut m = glam::Mat4::from_scale_rotation_translation(
                glam::Vec3::from(scale(rng)),
                glam::Quat::from_array(rotation(rng)).normalize(),
                glam::Vec3::from(vec3(rng, 4.0)),
            );
            if rng.below(4) == 0 {
                m.y_axis.x += 0.5; // a shear: not decomposable into TRS
            }
            Edit::SetMatrix {
                node: pick_node(rng, scene),
                matrix: m.to_cols_array(),
            }
        }
        21..=28 => Edit::SetVisible {
            node: pick_node(rng, scene),
            visible: rng.below(2) == 0,
        },
        29..=31 => Edit::Rename {
            node: pick_node(rng, scene),
            name: (rng.below(4) != 0).then(|| format!("soak-{}", rng.below(1000))),
        },
        32..=37 => Edit::Duplicate {
            node: pick_node(rng, scene),
        },
        38..=44 => {
            let small =
                node_count(scene) < MIN_NODES || scene.render_nodes().len() < MIN_RENDER_NODES;
            match (small, rng.below(3)) {
                (false, _) => Edit::Delete {
                    node: pick_node(rng, scene),
                },
                (true, 0) => Edit::MergeScene {
                    path: merge_file(rng, data),
                },
                (true, _) => Edit::Duplicate {
                    node: pick_node(rng, scene),
                },
            }
        }
        45..=49 => Edit::AddNode {
            parent: (rng.below(3) != 0).then(|| pick_node(rng, scene)),
            name: (rng.below(2) == 0).then(|| format!("added-{}", rng.below(1000))),
        },
        50..=57 => Edit::Reparent {
            node: pick_node(rng, scene),
            parent: (rng.below(4) != 0).then(|| pick_node(rng, scene)),
            keep_world: rng.below(2) == 0,
        },
        66..=67 => Edit::SetCamera {
            camera: rng.below(scene.model().doc.cameras.len() as u64 + 1) as usize,
            patch: camera_patch(rng),
        },
        64..=65 => Edit::SetLight {
            light: rng.below(lucent_scene::extensions::light_count(&scene.model().doc) as u64 + 1)
                as usize,
            patch: light_patch(rng),
        },
        58..=63 => {
            let materials = material_count(scene);
            Edit::SetMaterial {
                material: rng.below(materials as u64 + 1) as usize,
                patch: material_patch(rng),
            }
        }
        68..=73 => {
            let (node, primitive) =
                pick_drawn(rng, scene).unwrap_or_else(|| (pick_node(rng, scene), 0));
            let materials = material_count(scene);
            Edit::AssignMaterial {
                node,
                primitive: if rng.below(10) == 0 { 5 } else { primitive },
                material: (rng.below(5) != 0).then(|| rng.below(materials as u64 + 1) as usize),
            }
        }
        74..=76 => match shared_drawn(scene) {
            // Split a shared mesh off and merge it back: give one node's primitive another
            // material (the mesh is copied), then its own again (the copy now equals the
            // mesh it came from), then merge the copy away.
            shared if !shared.is_empty() && material_count(scene) > 0 && rng.below(4) != 0 => {
                let rn = shared[rng.below(shared.len() as u64) as usize];
                let (node, primitive) = (rn.node as usize, rn.primitive as usize);
                let own = rn.material().map(|m| m as usize);
                let materials = material_count(scene);
                let other = match own {
                    Some(m) if materials > 1 => {
                        Some((m + 1 + rng.below(materials as u64 - 1) as usize) % materials)
                    }
                    Some(_) => None,
                    None => Some(rng.below(materials as u64) as usize),
                };
                planned.push_back(Step::Edit(Edit::AssignMaterial {
                    node,
                    primitive,
                    material: own,
                }));
                planned.push_back(Step::Edit(Edit::MergeMesh { node }));
                Edit::AssignMaterial {
                    node,
                    primitive,
                    material: other,
                }
            }
            _ => Edit::MergeMesh {
                node: pick_drawn(rng, scene).map_or_else(|| pick_node(rng, scene), |(n, _)| n),
            },
        },
        77..=78 => Edit::MergeScene {
            path: merge_file(rng, data),
        },
        79..=80 => Edit::Compact,
        81..=93 => return Step::Undo,
        _ => return Step::Redo,
    };
    Step::Edit(edit)
}

/// Runs `f`; if it panics (a library assertion, say), says which step it was first.
fn with_context<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(payload) => {
            eprintln!("soak: the panic above happened at {what}");
            std::panic::resume_unwind(payload)
        }
    }
}

/// What an undo straight after an edit, or a redo straight after that undo, must restore.
enum Expect {
    Nothing,
    /// The last step was a successful edit: render nodes before and after it.
    Undo(Vec<RenderNode>, Vec<RenderNode>),
    /// The last step undid that edit: its render nodes after it.
    Redo(Vec<RenderNode>),
}

#[test]
fn soak_random_edits_with_undo_redo() {
    let steps: usize = env_or("LUCENT_SOAK_EDITS", DEFAULT_STEPS);
    let seed: u64 = env_or("LUCENT_SOAK_SEED", DEFAULT_SEED);
    assert!(steps > 0, "LUCENT_SOAK_EDITS must be at least 1");
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    for f in MERGE_FILES {
        assert!(data.join(f).is_file(), "tests/data/{f} is missing");
    }

    let ctx = common::context();
    let mut scene = Scene::new(lucent_scene::demo::demo_model()).expect("demo scene");
    // The mirror's own check after each sync (on in debug builds) is left off: the loop
    // validates after every step itself, and can then say which step failed.
    let options = GpuSceneOptions {
        validate_after_sync: false,
        ..Default::default()
    };
    let mut gpu = GpuScene::with_options(&ctx, &mut scene, options).expect("GpuScene");
    common::assert_in_sync(&ctx, &gpu, &scene, "initial");
    common::assert_clean_so_far(&ctx);

    let mut rng = Rng(seed.max(1));
    let mut applied = vec![0usize; KINDS.len()];
    let mut refused = vec![0usize; KINDS.len()];
    let mut expect = Expect::Nothing;
    let mut after_undo = false;
    let mut planned = VecDeque::new();
    let mut max_nodes = 0;
    let mut max_render_nodes = 0;
    let mut rss_tenth = None;
    let started = Instant::now();

    for i in 0..steps {
        let step = random_step(&mut rng, &scene, &data, after_undo, &mut planned);
        let what = format!("LUCENT_SOAK_SEED={seed:#x}, step {i}: {step:?}");
        let kind = kind_of(&step);
        let before = scene.render_nodes().to_vec();
        let history_before = scene.history().len();
        let outcome = with_context(&what, || match &step {
            Step::Edit(edit) => scene.apply(edit.clone()).map(|_| true),
            Step::Undo => scene.undo(),
            Step::Redo => scene.redo(),
        });
        let done = matches!(outcome, Ok(true));
        after_undo = matches!(step, Step::Undo) && done;
        match outcome {
            Ok(true) => applied[kind] += 1,
            Ok(false) => {
                // Nothing to undo or redo: nothing may change.
                refused[kind] += 1;
                assert!(scene.dirty().is_clean(), "{what}: no-op left dirty flags");
            }
            Err(e) => {
                assert!(
                    matches!(step, Step::Edit(_)),
                    "{what}: undo/redo of a recorded edit failed: {e}"
                );
                refused[kind] += 1;
                assert!(
                    scene.dirty().is_clean(),
                    "{what}: refused ({e}) but left dirty flags"
                );
                assert_eq!(
                    scene.history().len(),
                    history_before,
                    "{what}: refused ({e}) but recorded"
                );
                assert!(
                    scene.render_nodes() == before.as_slice(),
                    "{what}: refused ({e}) but changed the render nodes"
                );
            }
        }
        expect = match (expect, &step, done) {
            (Expect::Undo(old, new), Step::Undo, true) => {
                assert!(
                    scene.render_nodes() == old.as_slice(),
                    "{what}: undo does not restore the render nodes from before the edit"
                );
                Expect::Redo(new)
            }
            (Expect::Redo(new), Step::Redo, true) => {
                assert!(
                    scene.render_nodes() == new.as_slice(),
                    "{what}: redo does not give the render nodes the edit gave"
                );
                Expect::Nothing
            }
            (_, Step::Edit(_), true) => Expect::Undo(before, scene.render_nodes().to_vec()),
            _ => Expect::Nothing,
        };

        with_context(&what, || gpu.update_scene_changes(&ctx, &mut scene))
            .unwrap_or_else(|e| panic!("{what}: sync failed: {e}"));
        assert!(scene.dirty().is_clean(), "{what}: dirty after the sync");
        common::assert_in_sync(&ctx, &gpu, &scene, &what);
        let problems: Vec<String> = ctx
            .validation_problems()
            .iter()
            .map(|m| m.to_string())
            .collect();
        assert!(
            problems.is_empty(),
            "{what}: validation layer:\n{}",
            problems.join("\n")
        );
        let again = gpu
            .update_scene_changes(&ctx, &mut scene)
            .unwrap_or_else(|e| panic!("{what}: second sync failed: {e}"));
        assert!(again.is_noop(), "{what}: a second sync did work: {again:?}");

        max_nodes = max_nodes.max(node_count(&scene));
        max_render_nodes = max_render_nodes.max(scene.render_nodes().len());
        if (i + 1) % steps.div_ceil(10) == 0 || i + 1 == steps {
            let rss = resident_bytes();
            if rss_tenth.is_none() {
                rss_tenth = Some((i + 1, rss));
            }
            let buffers: usize = scene.model().buffers.iter().map(Vec::len).sum();
            eprintln!(
                "soak: after {:>6} steps: resident {:7.1} MiB, {} nodes, {} render nodes, model \
                 buffers {:.2} MiB, undo history {} entries (~{:.2} MiB), {} live GPU resources, \
                 {} validation messages kept",
                i + 1,
                mib(rss),
                node_count(&scene),
                scene.render_nodes().len(),
                mib(buffers as u64),
                scene.history().len(),
                mib(scene.history().approx_bytes() as u64),
                ctx.live_resources(),
                ctx.validation_messages().len()
            );
        }
    }
    let rss_end = resident_bytes();
    let (tenth_steps, rss_tenth) = rss_tenth.expect("measured after a tenth of the steps");

    eprintln!(
        "soak: seed {seed:#x}, {steps} steps in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    for (k, name) in KINDS.iter().enumerate() {
        eprintln!(
            "soak:   {name:<16} {:>6} applied {:>6} refused",
            applied[k], refused[k]
        );
    }
    eprintln!(
        "soak: largest scene {max_nodes} nodes / {max_render_nodes} render nodes; at the end {} \
         nodes, {} render nodes, undo history {} entries (~{:.2} MiB)",
        node_count(&scene),
        scene.render_nodes().len(),
        scene.history().len(),
        mib(scene.history().approx_bytes() as u64)
    );
    eprintln!(
        "soak: resident {:.1} MiB after {tenth_steps} steps, {:.1} MiB after {steps} ({:+.1}%)",
        mib(rss_tenth),
        mib(rss_end),
        (rss_end as f64 / rss_tenth as f64 - 1.0) * 100.0
    );
    for (k, name) in KINDS.iter().enumerate() {
        assert!(
            steps < DEFAULT_STEPS || applied[k] > 0,
            "{name} never applied in {steps} steps: the generator does not reach it"
        );
    }
    if steps >= MEMORY_CHECK_FROM {
        assert!(
            rss_end as f64 <= rss_tenth as f64 * MEMORY_GROWTH_LIMIT,
            "resident memory grew from {:.1} MiB after {tenth_steps} steps to {:.1} MiB after \
             {steps} (limit +10%)",
            mib(rss_tenth),
            mib(rss_end)
        );
    }
    gpu.destroy(&ctx);
    common::finish(ctx);
}

/// A finding of the soak (seed 0x50a62026, step 145: `SetTrs { node: 8, scale: [0, 1, 1] }`
/// on a merged SimpleInstancing root): a node scaled to zero along one axis gives its
/// instances a singular world matrix. The validator used to report mismatches where the
/// mirror was right (probing through a singular transform, and a flip-facing sign from a
/// different determinant than the upload's); now such a mirror validates clean.
#[test]
fn zero_scale_instances_stay_in_sync() {
    let ctx = common::context();
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    let mut scene = Scene::load(
        data.join("SimpleInstancing/SimpleInstancing.glb"),
        &Default::default(),
    )
    .expect("load SimpleInstancing");
    let options = GpuSceneOptions {
        validate_after_sync: false,
        ..Default::default()
    };
    let mut gpu = GpuScene::with_options(&ctx, &mut scene, options).expect("GpuScene");
    common::assert_in_sync(&ctx, &gpu, &scene, "SimpleInstancing");
    scene
        .apply(Edit::SetTrs {
            node: 0,
            translation: None,
            rotation: None,
            scale: Some([0.0, 1.0, 1.0]),
        })
        .expect("a zero scale is a legal edit");
    gpu.update_scene_changes(&ctx, &mut scene).expect("sync");
    let found = gpu.validate(&ctx, &scene).expect("validate");
    assert!(
        found.is_empty(),
        "a zero-scale instance is mirrored faithfully:\n{}",
        found
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
    gpu.destroy(&ctx);
    common::assert_clean_so_far(&ctx);
    common::finish(ctx);
}
