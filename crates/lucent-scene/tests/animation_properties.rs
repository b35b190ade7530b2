//! Property test: random TRS channels on random synthetic hierarchies, posed at random
//! times. The fast path (mark the changed posed nodes, walk their subtrees) lands on exactly
//! the state of a full flattening of the same posed scene, and its dirty sets are exactly
//! the render nodes whose state changed — all of them under animated nodes.

mod common;

use common::animations::{add_channel, push_floats};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::synthetic::{synthetic_scene, SplitMix, SyntheticParams};
use lucent_scene::{Model, RenderNode, Scene};
use proptest::prelude::*;
use serde_json::json;

/// Adds one animation with TRS channels on a random subset of nodes.
fn animate(model: &mut Model, rng: &mut SplitMix, share: f32) -> Vec<usize> {
    let nodes = model.doc.nodes.len();
    let mut animated = Vec::new();
    for n in 0..nodes {
        if rng.unit() >= share {
            continue;
        }
        animated.push(n);
        for path in ["translation", "rotation", "scale"] {
            if rng.below(2) == 0 {
                continue;
            }
            let keys = 1 + rng.below(4) as usize;
            let mut t = rng.range(-1.0, 1.0);
            let times: Vec<f32> = (0..keys)
                .map(|_| {
                    t += rng.range(0.05, 1.0);
                    t
                })
                .collect();
            let interpolation = ["STEP", "LINEAR", "CUBICSPLINE"][rng.below(3) as usize];
            let per_key = if interpolation == "CUBICSPLINE" { 3 } else { 1 };
            let mut values = Vec::new();
            for _ in 0..keys * per_key {
                match path {
                    "rotation" => values.extend(rng.unit_quat()),
                    "scale" => values.extend([rng.range(0.5, 2.0); 3]),
                    _ => values.extend([
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                    ]),
                }
            }
            let input = push_floats(model, &times, "SCALAR");
            let kind = if path == "rotation" { "VEC4" } else { "VEC3" };
            let output = push_floats(model, &values, kind);
            add_channel(
                model,
                0,
                json!({"node": n, "path": path}),
                input,
                output,
                interpolation,
            );
        }
    }
    animated
}

fn bytes(v: &[RenderNode]) -> &[u8] {
    bytemuck::cast_slice(v)
}

/// Whether `node` is `animated` or below one of them, walking the document's parents.
fn under_animated(model: &Model, node: usize, animated: &[bool]) -> bool {
    let mut parent = vec![None; model.doc.nodes.len()];
    for (p, n) in model.doc.nodes.iter().enumerate() {
        for c in &n.children {
            parent[c.value()] = Some(p);
        }
    }
    let mut at = Some(node);
    while let Some(n) = at {
        if animated[n] {
            return true;
        }
        at = parent[n];
    }
    false
}

fn worlds(scene: &Scene) -> Vec<Option<[u32; 12]>> {
    (0..scene.model().doc.nodes.len())
        .map(|n| {
            scene.node_world(n).map(|w| {
                let a = w.to_cols_array();
                std::array::from_fn(|i| a[i].to_bits())
            })
        })
        .collect()
}

/// Poses `scene` at `t` and checks the fast path against a full flattening and the dirty
/// sets against the render nodes that actually changed.
fn check_pose(scene: &mut Scene, t: f32, animated: &[bool]) -> Result<(), TestCaseError> {
    let before = scene.render_nodes().to_vec();
    scene.take_dirty();
    scene.set_pose(&AnimationSelection::All, t).unwrap();
    let dirty = scene.take_dirty();

    let mut full = scene.clone();
    full.parse_scene().unwrap();
    prop_assert_eq!(
        bytes(full.render_nodes()),
        bytes(scene.render_nodes()),
        "render nodes at {}",
        t
    );
    prop_assert!(worlds(&full) == worlds(scene), "world matrices at {}", t);

    let changed: Vec<u32> = before
        .iter()
        .zip(scene.render_nodes())
        .enumerate()
        .filter(|(_, (a, b))| bytes(std::slice::from_ref(*a)) != bytes(std::slice::from_ref(*b)))
        .map(|(i, _)| i as u32)
        .collect();
    for &i in &changed {
        let node = scene.render_nodes()[i as usize].node as usize;
        prop_assert!(
            under_animated(scene.model(), node, animated),
            "render node {} moved",
            i
        );
    }
    for set in [&dirty.ssbo, &dirty.tlas] {
        if set.is_all() {
            // The set switches to all-dirty only past its share of changed entries.
            let share = lucent_scene::ALL_DIRTY_FRACTION * scene.render_nodes().len() as f64;
            prop_assert!(
                changed.len() as f64 > share,
                "all dirty, {} changed",
                changed.len()
            );
        } else {
            prop_assert_eq!(set.sorted_indices(), changed.clone(), "dirty set at {}", t);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn posed_fast_path_equals_full_flattening_with_exact_dirty_sets(
        seed in any::<u64>(),
        nodes in 2usize..120,
        share in 0.02f32..0.3,
        times in proptest::collection::vec(-2.0f32..6.0, 1..4),
    ) {
        let mut model = synthetic_scene(&SyntheticParams {
            nodes,
            meshes: 4,
            materials: 2,
            max_depth: 6,
            mesh_fraction: 0.7,
            seed,
            animated_nodes: 0,
        });
        let mut rng = SplitMix::new(seed ^ 0x5eed);
        let list = animate(&mut model, &mut rng, share);
        let mut animated = vec![false; model.doc.nodes.len()];
        for &n in &list {
            animated[n] = true;
        }
        let authored = model.clone();
        let mut scene = Scene::new(model).unwrap();
        for &t in &times {
            check_pose(&mut scene, t, &animated)?;
        }
        // Clearing returns to a fresh flattening of the authored model.
        scene.clear_pose();
        let fresh = Scene::new(authored).unwrap();
        prop_assert_eq!(bytes(scene.render_nodes()), bytes(fresh.render_nodes()));
        prop_assert!(worlds(&scene) == worlds(&fresh));
    }
}

/// Which nodes the model's animations drive.
fn animated_mask(model: &Model) -> Vec<bool> {
    let mut animated = vec![false; model.doc.nodes.len()];
    let channels = model.doc.animations.iter().flat_map(|a| &a.channels);
    for node in channels.filter_map(|c| c.target.node) {
        animated[node.value()] = true;
    }
    animated
}

/// Thousands of moving nodes: animated leaves only (no dirty node under another: the walks
/// run in parallel) and animated nodes anywhere (some under others: the walks run in order).
/// Both agree with a full flattening, with exact dirty sets, on four threads (the leaves are
/// also enough to write their results back in parallel).
#[test]
fn posing_thousands_of_nodes_agrees_with_a_full_flattening_on_either_path() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap();
    pool.install(|| {
        let leaves = synthetic_scene(&SyntheticParams {
            animated_nodes: 6000,
            ..SyntheticParams::with_nodes(24_000)
        });
        let mut anywhere = synthetic_scene(&SyntheticParams::with_nodes(24_000));
        animate(&mut anywhere, &mut SplitMix::new(7), 0.25);
        for (name, model) in [("leaves", leaves), ("anywhere", anywhere)] {
            let animated = animated_mask(&model);
            let count = animated.iter().filter(|&&a| a).count();
            assert!(count >= 5000, "{name}: {count} animated");
            let mut scene = Scene::new(model).unwrap();
            for t in [0.25, 0.8, 1.9] {
                check_pose(&mut scene, t, &animated)
                    .unwrap_or_else(|e| panic!("{name} at {t}: {e}"));
            }
        }
    });
}
