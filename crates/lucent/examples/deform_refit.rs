//! Measurement behind the deformed-BLAS refit rule (crates/lucent-render/README.md): poses a
//! skinned model frame by frame (every joint turned 0.06 rad further per frame) and, with refits
//! only and with a rebuild every frame, times the path tracer (1 spp, best of 3) after each
//! sync, plus `bench_deform`'s phase times.
//!
//! `cargo run --release -p lucent --example deform_refit -- MODEL.gltf [FRAMES]`

use std::time::Instant;

use lucent_render::view::{Camera, Environment};
use lucent_render::{GpuScene, GpuSceneOptions};
use lucent_scene::{Scene, Trs};

fn pose(scene: &mut Scene, rest: &[(usize, Trs)], f: usize) -> lucent_scene::Result<()> {
    for (i, (n, trs)) in rest.iter().enumerate() {
        let axis = [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z][i % 3];
        let q = glam::Quat::from_array(trs.rotation)
            * glam::Quat::from_axis_angle(axis, 0.06 * (f + 1) as f32);
        scene.set_node_trs(
            *n,
            Trs {
                rotation: q.normalize().to_array(),
                ..*trs
            },
        )?;
    }
    scene.update_world_matrices();
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("model path");
    let frames: usize = args.get(2).and_then(|f| f.parse().ok()).unwrap_or(24);
    let size: u32 = args.get(3).and_then(|f| f.parse().ok()).unwrap_or(512);
    let ctx = lucent_vk::Context::new(&lucent_vk::ContextConfig {
        app_name: "deform_refit".into(),
        ray_tracing: true,
        ..Default::default()
    })?;
    println!("device: {}", ctx.info().name);
    let mut scene = Scene::load(path, &Default::default())?;
    let rest: Vec<(usize, Trs)> = scene
        .model()
        .doc
        .skins
        .iter()
        .flat_map(|s| s.joints.iter().map(|j| j.value()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .map(|n| (n, Trs::of_node(&scene.model().doc.nodes[n])))
        .collect();
    let rest0 = rest.clone();
    let report =
        lucent_render::bench_deform(&ctx, &mut scene, frames, false, true, &mut |s, f| {
            pose(s, &rest0, f)
        })?;
    println!("{}", serde_json::to_string(&report)?);
    for (label, max_refits) in [("refit-only", u32::MAX), ("rebuilt", 0)] {
        for (n, trs) in &rest {
            scene.set_node_trs(*n, *trs)?;
        }
        scene.update_world_matrices();
        let options = GpuSceneOptions {
            validate_after_sync: false,
            max_blas_refits_before_rebuild: max_refits,
            ..Default::default()
        };
        let mut gpu = GpuScene::with_options(&ctx, &mut scene, options)?;
        let (lo, hi) = gpu.deformed_bounds(&ctx, &scene)?;
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        let distance = radius / 22.5f32.to_radians().sin() * 1.05;
        let eye = centre + glam::Vec3::new(0.55, 0.35, 1.0).normalize() * distance;
        let camera = Camera::look_at(eye, centre, 45f32.to_radians(), distance * 0.01, None);
        let mut pt = lucent_pathtrace::PathTracer::new(&ctx, &gpu)?;
        let settings = lucent_pathtrace::PathTraceSettings {
            width: size,
            height: size,
            camera,
            environment: Environment::Sky,
            spp: 1,
            max_bounces: 4,
            firefly_clamp: Some(10.0),
            seed: 7,
            ..Default::default()
        };
        let mut line = Vec::new();
        for f in 0..frames {
            pose(&mut scene, &rest, f)?;
            gpu.update_scene_changes(&ctx, &mut scene)?;
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let t = Instant::now();
                pt.render(&ctx, &gpu, &scene, &settings, &mut |_, _| {})?;
                best = best.min(t.elapsed().as_secs_f64() * 1e3);
            }
            line.push(format!("{best:.3}"));
        }
        println!("trace ms {label}: {}", line.join(" "));
        pt.destroy(&ctx);
        gpu.destroy(&ctx);
    }
    ctx.finish();
    Ok(())
}
