//! Not a test: a measurement, run by hand (it asserts nothing about time).
//!
//! `CARGO_PROFILE_DEV_OPT_LEVEL=3 cargo test -p lucent-scene --test animation_bench -- --ignored --nocapture`
//!
//! 100,000 animated nodes (translation and rotation, LINEAR, 4 keys each) in a
//! 1,000,000-node synthetic scene: the time of one `set_pose` per frame — evaluation, the
//! diff against the previous pose and the world-matrix update of the animated subtrees.

mod common;

use std::time::Instant;

use common::animations::{add_channel, push_floats};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::synthetic::{synthetic_scene, SplitMix, SyntheticParams};
use lucent_scene::Scene;
use serde_json::json;

/// Animates every `stride`-th node (leaves only when `leaves`), then times `set_pose`.
fn measure(stride: usize, leaves: bool) {
    let mut model = synthetic_scene(&SyntheticParams::with_nodes(1_000_000));
    let mut rng = SplitMix::new(7);
    let times = push_floats(&mut model, &[0.0, 1.0, 2.0, 3.0], "SCALAR");
    let mut animated = 0;
    for n in (0..model.doc.nodes.len()).step_by(stride) {
        let node = &model.doc.nodes[n];
        if node.matrix.is_some() || (leaves && !node.children.is_empty()) {
            continue;
        }
        let t: Vec<f32> = (0..12).map(|_| rng.range(-3.0, 3.0)).collect();
        let r: Vec<f32> = (0..4).flat_map(|_| rng.unit_quat()).collect();
        let t_out = push_floats(&mut model, &t, "VEC3");
        let r_out = push_floats(&mut model, &r, "VEC4");
        add_channel(
            &mut model,
            0,
            json!({"node": n, "path": "translation"}),
            times,
            t_out,
            "LINEAR",
        );
        add_channel(
            &mut model,
            0,
            json!({"node": n, "path": "rotation"}),
            times,
            r_out,
            "LINEAR",
        );
        animated += 1;
    }
    let mut scene = Scene::new(model).unwrap();
    let all = AnimationSelection::All;
    let start = Instant::now();
    let report = scene.set_pose(&all, 0.0).unwrap();
    println!(
        "{animated} animated nodes ({}) of {}: first set_pose (compiles) {:.1} ms, {} posed",
        if leaves { "leaves" } else { "any" },
        scene.model().doc.nodes.len(),
        start.elapsed().as_secs_f64() * 1e3,
        report.posed_nodes
    );
    let mut frames = Vec::new();
    for f in 1..=20 {
        scene.take_dirty();
        let start = Instant::now();
        scene.set_pose(&all, f as f32 / 7.0).unwrap();
        frames.push(start.elapsed().as_secs_f64() * 1e3);
    }
    let dirty = scene.take_dirty();
    frames.sort_by(f64::total_cmp);
    // The share of the transform fast path: the same starts walked again, nothing changed.
    let posed: Vec<usize> = scene.pose().posed_nodes().collect();
    let mut walks = Vec::new();
    for _ in 0..5 {
        let start = Instant::now();
        for &n in &posed {
            scene.mark_node_dirty(n);
        }
        scene.update_world_matrices();
        walks.push(start.elapsed().as_secs_f64() * 1e3);
    }
    walks.sort_by(f64::total_cmp);
    println!(
        "  mark + update_world_matrices alone, unchanged: median {:.2} ms",
        walks[2]
    );
    scene.clear_pose();
    let mut walks = Vec::new();
    for _ in 0..5 {
        let start = Instant::now();
        for &n in &posed {
            scene.mark_node_dirty(n);
        }
        scene.update_world_matrices();
        walks.push(start.elapsed().as_secs_f64() * 1e3);
    }
    walks.sort_by(f64::total_cmp);
    println!("  the same without a pose: median {:.2} ms", walks[2]);
    println!(
        "  per frame: median {:.2} ms, min {:.2} ms, max {:.2} ms; last frame {} SSBO-dirty (all: {})",
        frames[frames.len() / 2],
        frames[0],
        frames[frames.len() - 1],
        dirty.ssbo.count(),
        dirty.ssbo.is_all()
    );
}

#[test]
#[ignore = "a measurement: run by hand with --ignored --nocapture"]
fn pose_100k_animated_nodes_in_a_1m_node_scene() {
    // Animated leaves: the cost of evaluation and marking, little subtree work.
    measure(6, true);
    // Animated nodes anywhere: most of the scene lies below one of them.
    measure(10, false);
}
