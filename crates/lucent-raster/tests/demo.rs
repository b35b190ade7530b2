//! The demo scene: AOV coverage and consistency with the render nodes, the sky behind it, draw
//! i = render node i (hiding and moving nodes), and frame timings.

mod common;

use std::collections::BTreeSet;

use common::{px, Rig};
use glam::{Vec2, Vec3};
use lucent_raster::{sky_radiance, RasterSettings};
use lucent_render::view::{Camera, Frame, Projection, DEFAULT_MATERIAL_ID, NO_HIT};
use lucent_scene::{demo::demo_model, Trs};

const W: u32 = 96;
const H: u32 = 64;

/// World direction through the centre of pixel (x, y) of a perspective camera.
fn pixel_dir(camera: &Camera, frame: &Frame, x: u32, y: u32) -> Vec3 {
    let Projection::Perspective { yfov, .. } = camera.projection else {
        panic!("perspective expected")
    };
    let aspect = frame.width as f32 / frame.height as f32;
    let ndc = Vec2::new(
        (x as f32 + 0.5) / frame.width as f32 * 2.0 - 1.0,
        (y as f32 + 0.5) / frame.height as f32 * 2.0 - 1.0,
    );
    let t = (yfov * 0.5).tan();
    let view = Vec3::new(ndc.x * t * aspect, -ndc.y * t, -1.0);
    camera.world_from_camera.transform_vector3(view).normalize()
}

fn ids(frame: &Frame) -> BTreeSet<u32> {
    frame.id.iter().copied().filter(|&i| i != NO_HIT).collect()
}

#[test]
fn demo_aovs_match_render_nodes_and_sky_matches_lucent_sky() {
    let mut rig = Rig::new(demo_model());
    let camera = Camera::from_scene(&rig.scene, 0).expect("demo camera");
    for samples in [4, 1] {
        let settings = RasterSettings {
            msaa_samples: samples,
            ..RasterSettings::new(W, H, camera)
        };
        let frame = rig.render(&settings);
        assert_eq!(frame.color.len(), (W * H) as usize);
        let nodes = rig.scene.render_nodes();
        let seen = ids(&frame);
        assert_eq!(
            seen,
            (0..nodes.len() as u32).collect(),
            "every demo render node (car parts and ground) is visible"
        );
        let mut sky = 0;
        for y in 0..H {
            for x in 0..W {
                let i = px(&frame, x, y);
                let id = frame.id[i];
                let c = frame.color[i];
                assert!(c.iter().all(|v| v.is_finite()), "finite colour at {x},{y}");
                if id == NO_HIT {
                    assert_eq!(frame.material[i], NO_HIT);
                    assert_eq!(frame.primitive[i], NO_HIT);
                    assert_eq!(frame.depth[i], f32::INFINITY);
                    // Edge pixels mix sky and geometry under MSAA: check interior sky only.
                    let interior = (-1i32..=1).all(|dy| {
                        (-1i32..=1).all(|dx| {
                            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                            nx < 0
                                || ny < 0
                                || nx >= W as i32
                                || ny >= H as i32
                                || frame.id[px(&frame, nx as u32, ny as u32)] == NO_HIT
                        })
                    });
                    if interior {
                        let want = sky_radiance(pixel_dir(&camera, &frame, x, y));
                        let got = Vec3::new(c[0], c[1], c[2]);
                        assert!(
                            (got - want).abs().max_element() < 1e-2,
                            "sky at {x},{y}: {got} vs {want}"
                        );
                        sky += 1;
                    }
                    continue;
                }
                let rn = nodes.get(id as usize).expect("id is a render node index");
                let material = rn.material().unwrap_or(DEFAULT_MATERIAL_ID);
                assert_eq!(frame.material[i], material, "material at {x},{y}");
                assert_eq!(frame.primitive[i], rn.render_prim, "primitive at {x},{y}");
                assert!(frame.depth[i] > 0.0 && frame.depth[i].is_finite());
                let n = Vec3::from(frame.normal[i]);
                assert!(
                    (n.length() - 1.0).abs() < 1e-2,
                    "unit normal at {x},{y}: {n}"
                );
                assert!(c[3] > 0.99 || samples > 1, "covered pixel is opaque");
            }
        }
        assert!(sky > 50, "some sky visible ({sky} pixels)");
    }
    rig.finish();
}

#[test]
fn draw_i_is_render_node_i_hide_and_move() {
    let mut rig = Rig::new(demo_model());
    let camera = Camera::from_scene(&rig.scene, 0).expect("demo camera");
    let settings = RasterSettings {
        msaa_samples: 1,
        ..RasterSettings::new(W, H, camera)
    };
    let before = rig.render(&settings);
    let all = ids(&before);

    // Hide the body (render node 0: the car's first child in DFS order).
    let body = rig.scene.render_nodes()[0].node as usize;
    rig.scene.set_node_visible(body, false).unwrap();
    rig.sync();
    let hidden = rig.render(&settings);
    let mut expect = all.clone();
    expect.remove(&0);
    let got = ids(&hidden);
    assert!(!got.contains(&0), "the hidden node's id disappears");
    for id in &expect {
        assert!(got.contains(id), "render node {id} stays visible");
    }
    rig.scene.set_node_visible(body, true).unwrap();
    rig.sync();

    // Move the front wheel (a render node of its own) up by one metre.
    let (wheel_rn, wheel) = rig
        .scene
        .render_nodes()
        .iter()
        .enumerate()
        .find(|(_, r)| {
            rig.scene.model().doc.nodes[r.node as usize].name.as_deref() == Some("WheelFront")
        })
        .map(|(i, r)| (i as u32, r.node as usize))
        .expect("front wheel");
    let pixels =
        |f: &Frame| -> Vec<usize> { (0..f.id.len()).filter(|&i| f.id[i] == wheel_rn).collect() };
    let centroid = |p: &[usize]| -> Vec2 {
        p.iter()
            .map(|&i| Vec2::new((i as u32 % W) as f32, (i as u32 / W) as f32))
            .sum::<Vec2>()
            / p.len().max(1) as f32
    };
    let restored = rig.render(&settings);
    let p0 = pixels(&restored);
    assert!(!p0.is_empty());
    rig.scene
        .set_node_trs(
            wheel,
            Trs {
                translation: [0.0, 1.38, 1.3],
                ..Trs::default()
            },
        )
        .unwrap();
    rig.sync();
    let moved = rig.render(&settings);
    let p1 = pixels(&moved);
    assert!(!p1.is_empty());
    let (c0, c1) = (centroid(&p0), centroid(&p1));
    assert!(
        c1.y < c0.y - 3.0,
        "the wheel moved up on screen: {c0} -> {c1}"
    );
    rig.finish();
}

#[test]
fn demo_frame_timings() {
    let mut rig = Rig::new(demo_model());
    let camera = Camera::from_scene(&rig.scene, 0).expect("demo camera");
    for (w, h) in [(96, 64), (256, 256)] {
        for samples in [4, 1] {
            let settings = RasterSettings {
                msaa_samples: samples,
                ..RasterSettings::new(w, h, camera)
            };
            let (frame, ms) = rig
                .raster
                .render_timed(&rig.ctx, &rig.gpu, &rig.scene, &settings, 10)
                .expect("timed render");
            assert_eq!(frame.width, w);
            common::dump(&frame, &format!("demo_{w}x{h}_msaa{samples}"));
            println!("demo {w}x{h} msaa {samples}: {ms:.2} ms/frame (median of 10)");
        }
    }
    rig.finish();
}
