//! The demo scene (car on a ground plane under a sun and the procedural sky) at 96×64, 4 spp:
//! AOVs, the sky behind the scene, the sun's shadow, progress reporting.

mod common;

use std::collections::BTreeSet;

use glam::Vec3;
use lucent_pathtrace::PathTraceSettings;
use lucent_render::view::{Camera, Environment, NO_HIT};
use lucent_scene::Scene;

fn node_render_node(scene: &Scene, name: &str) -> u32 {
    let node = (0..scene.model().doc.nodes.len())
        .find(|&n| scene.model().doc.nodes[n].name.as_deref() == Some(name))
        .unwrap();
    scene.registry().render_nodes_for_node(node).start as u32
}

/// Does the ray from `p` along `d` hit the axis-aligned box [lo, hi]?
fn ray_hits_box(p: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let inv = d.recip();
    let t0 = (lo - p) * inv;
    let t1 = (hi - p) * inv;
    let near = t0.min(t1).max_element();
    let far = t0.max(t1).min_element();
    far >= near.max(0.0)
}

#[test]
fn demo_scene_aovs_sky_and_shadow() {
    let ctx = common::context();
    let scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let camera = Camera::from_scene(&scene, 0).expect("demo camera");
    let mut rig = common::Rig::new(&ctx, scene);
    let settings = PathTraceSettings {
        width: 96,
        height: 64,
        camera,
        environment: Environment::Sky,
        spp: 4,
        max_bounces: 4,
        samples_per_batch: Some(1),
        ..Default::default()
    };
    let mut calls = Vec::new();
    let frame = rig
        .pt
        .render(&ctx, &rig.gpu, &rig.scene, &settings, &mut |d, t| {
            calls.push((d, t))
        })
        .unwrap();
    common::assert_frame_sane(&frame, &settings);
    common::dump(&frame, "demo");
    assert_eq!(
        calls,
        vec![(1, 4), (2, 4), (3, 4), (4, 4)],
        "progress per batch"
    );
    let stats = rig.pt.last_stats();
    eprintln!(
        "demo 96x64 4 spp: {:.0} samples/s ({:.2?} tracing)",
        stats.samples_per_second, stats.trace_time
    );

    let scene = &rig.scene;
    let nodes = scene.render_nodes().len() as u32;
    let body = node_render_node(scene, "Body");
    let ground = node_render_node(scene, "Ground");
    let ids: BTreeSet<u32> = frame.id.iter().copied().collect();
    assert!(ids.contains(&body), "the car body is seen: {ids:?}");
    assert!(ids.contains(&ground), "the ground is seen: {ids:?}");
    assert!(ids.contains(&NO_HIT), "some sky is seen");
    for (i, &id) in frame.id.iter().enumerate() {
        assert!(id == NO_HIT || id < nodes, "pixel {i}: id {id}");
        if id == NO_HIT {
            assert_eq!(frame.material[i], NO_HIT);
            assert_eq!(frame.primitive[i], NO_HIT);
            assert_eq!(frame.depth[i], f32::INFINITY);
        } else {
            let rn = &scene.render_nodes()[id as usize];
            assert_eq!(frame.primitive[i], rn.render_prim, "pixel {i}");
            assert_eq!(
                frame.material[i],
                rn.material()
                    .map_or(lucent_render::view::DEFAULT_MATERIAL_ID, |m| m)
            );
            assert!(frame.depth[i] > 0.0 && frame.depth[i].is_finite());
            let n = Vec3::from(frame.normal[i]);
            assert!((n.length() - 1.0).abs() < 1e-3, "pixel {i}: normal {n}");
        }
    }

    // Sky: where no sample hit anything (alpha 0), the colour is lucent_sky() averaged over
    // the pixel's jittered directions: within the range the sky takes over the pixel's
    // footprint (+1e-3). For the pixel-centre sample alone this is the 1e-3 check of the
    // centre direction (see sky_pixels_match_the_shared_sky_formula).
    let (w, h) = (settings.width, settings.height);
    let mut sky_pixels = 0;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if frame.id[i] != NO_HIT || frame.color[i][3] != 0.0 {
                continue;
            }
            sky_pixels += 1;
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            let (mut ymin, mut ymax) = (f32::INFINITY, f32::NEG_INFINITY);
            for sy in 0..=4 {
                for sx in 0..=4 {
                    let (_, d) = common::camera_ray(
                        &settings,
                        x as f32 + sx as f32 / 4.0,
                        y as f32 + sy as f32 / 4.0,
                    );
                    ymin = ymin.min(d.y);
                    ymax = ymax.max(d.y);
                    let c = common::sky(d);
                    for k in 0..3 {
                        lo[k] = lo[k].min(c[k]);
                        hi[k] = hi[k].max(c[k]);
                    }
                }
            }
            // The sky is monotonic in dir.y on either side of the horizon, where it peaks:
            // a footprint that straddles it also takes the horizon's value.
            if ymin < 0.0 && ymax > 0.0 {
                let c = common::sky(Vec3::X);
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            for k in 0..3 {
                let v = frame.color[i][k];
                assert!(
                    v >= lo[k] - 1e-3 && v <= hi[k] + 1e-3,
                    "sky pixel ({x}, {y}) channel {k}: {v} outside [{}, {}]",
                    lo[k],
                    hi[k]
                );
            }
        }
    }
    assert!(sky_pixels > 100, "{sky_pixels} sky pixels");

    // The sun's shadow: ground points whose ray to the sun crosses the car body are darker
    // than ground points whose ray misses the whole car.
    let sun_dir = -Vec3::new(-0.4, -1.0, -0.5).normalize();
    let body_lo = Vec3::new(-0.9, 0.38, -2.0);
    let body_hi = Vec3::new(0.9, 0.98, 2.0);
    let car_lo = Vec3::new(-1.0, 0.0, -2.1);
    let car_hi = Vec3::new(1.0, 1.6, 2.1);
    let forward = -settings.camera.world_from_camera.z_axis.truncate();
    let (mut lit, mut shadowed) = (Vec::new(), Vec::new());
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if frame.id[i] != ground {
                continue;
            }
            let (_, d) = common::camera_ray(&settings, x as f32 + 0.5, y as f32 + 0.5);
            let p = settings.camera.position() + d * (frame.depth[i] / d.dot(forward));
            assert!(p.y.abs() < 1e-2, "ground pixel ({x}, {y}) at {p}");
            let lum = common::luminance(frame.color[i]);
            if ray_hits_box(p, sun_dir, body_lo, body_hi) {
                shadowed.push(lum);
            } else if !ray_hits_box(p, sun_dir, car_lo, car_hi) {
                lit.push(lum);
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(
        lit.len() > 50 && shadowed.len() >= 3,
        "{} lit / {} shadowed ground pixels",
        lit.len(),
        shadowed.len()
    );
    let (ml, ms) = (mean(&lit), mean(&shadowed));
    eprintln!(
        "ground: lit {ml:.3} ({} px), shadowed {ms:.3} ({} px)",
        lit.len(),
        shadowed.len()
    );
    assert!(ml > 2.0 * ms, "lit ground {ml} vs shadowed {ms}");

    common::assert_clean_so_far(&ctx);
    rig.destroy(&ctx);
    common::finish(ctx);
}

#[test]
fn sky_pixels_match_the_shared_sky_formula() {
    // At 1 spp only the pixel-centre ray is traced: sky pixels equal lucent_sky(dir).
    let ctx = common::context();
    let scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
    let camera = Camera::from_scene(&scene, 0).expect("demo camera");
    let mut rig = common::Rig::new(&ctx, scene);
    let settings = PathTraceSettings {
        width: 48,
        height: 32,
        camera,
        environment: Environment::Sky,
        spp: 1,
        max_bounces: 1,
        ..Default::default()
    };
    let frame = rig.render(&ctx, &settings);
    let mut n = 0;
    for y in 0..settings.height {
        for x in 0..settings.width {
            let i = (y * settings.width + x) as usize;
            if frame.id[i] != NO_HIT {
                continue;
            }
            n += 1;
            let (_, d) = common::camera_ray(&settings, x as f32 + 0.5, y as f32 + 0.5);
            let want = common::sky(d);
            for k in 0..3 {
                assert!(
                    (frame.color[i][k] - want[k]).abs() < 1e-3,
                    "({x}, {y}): {:?} vs {want:?}",
                    frame.color[i]
                );
            }
            assert_eq!(frame.color[i][3], 0.0, "no coverage on the sky");
        }
    }
    assert!(n > 50);
    rig.destroy(&ctx);
    common::finish(ctx);
}
