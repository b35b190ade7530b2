//! Alpha modes, facing, mirroring and KHR_texture_transform on small planes seen from above
//! by an orthographic camera.

mod common;

use common::{add_material, add_plane, ortho, px, settings, Rig};
use glam::Vec3;
use lucent_render::view::{Environment, Frame, NO_HIT};
use lucent_scene::builder::ModelBuilder;
use lucent_scene::Trs;
use serde_json::json;

const N: u32 = 32;

fn above() -> lucent_render::view::Camera {
    ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 1.0)
}

fn unlit(color: [f32; 4], extra: serde_json::Value) -> serde_json::Value {
    let mut m = json!({
        "pbrMetallicRoughness": { "baseColorFactor": color },
        "extensions": { "KHR_materials_unlit": {} }
    });
    if let (Some(m), Some(e)) = (m.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            m.insert(k.clone(), v.clone());
        }
    }
    m
}

fn at(t: [f32; 3]) -> Trs {
    Trs {
        translation: t,
        ..Trs::default()
    }
}

fn rgb(frame: &Frame, x: u32, y: u32) -> Vec3 {
    let c = frame.color[px(frame, x, y)];
    Vec3::new(c[0], c[1], c[2])
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() < tol
}

/// One plane (half size 2: fills the view) with the given material.
fn single_plane(material: serde_json::Value, trs: Trs) -> lucent_scene::Model {
    let mut b = ModelBuilder::new();
    let m = add_material(&mut b, material);
    let mesh = add_plane(&mut b, 2.0, Some(m));
    let n = b.add_node("Plane", Some(mesh), trs);
    b.add_scene("S", &[n]);
    let mut model = b.build();
    model.doc.extensions_used.push("KHR_materials_unlit".into());
    model
}

#[test]
fn alpha_mask_discards_below_cutoff() {
    let blue = Environment::Uniform([0.0, 0.0, 1.0]);
    for (alpha, drawn) in [(0.3, false), (0.7, true)] {
        let mut rig = Rig::new(single_plane(
            unlit(
                [1.0, 0.0, 0.0, alpha],
                json!({ "alphaMode": "MASK", "alphaCutoff": 0.5 }),
            ),
            Trs::default(),
        ));
        for samples in [1, 4] {
            let s = lucent_raster::RasterSettings {
                msaa_samples: samples,
                ..settings(N, N, above(), blue.clone())
            };
            let f = rig.render(&s);
            let c = rgb(&f, N / 2, N / 2);
            if drawn {
                assert_eq!(f.id[px(&f, N / 2, N / 2)], 0);
                assert!(close(c, Vec3::X, 1e-3), "{c}");
                assert!((f.color[0][3] - 1.0).abs() < 1e-3, "opaque coverage");
            } else {
                assert!(
                    f.id.iter().all(|&i| i == NO_HIT),
                    "masked out in the AOVs too"
                );
                assert!(close(c, Vec3::Z, 1e-3), "background visible: {c}");
                assert_eq!(f.color[0][3], 0.0);
            }
        }
        rig.finish();
    }
}

#[test]
fn blend_mixes_over_background_and_sorts_back_to_front() {
    let mut b = ModelBuilder::new();
    let green = add_material(&mut b, unlit([0.0, 1.0, 0.0, 1.0], json!({})));
    let red = add_material(
        &mut b,
        unlit([1.0, 0.0, 0.0, 0.5], json!({ "alphaMode": "BLEND" })),
    );
    let blue = add_material(
        &mut b,
        unlit([0.0, 0.0, 1.0, 0.5], json!({ "alphaMode": "BLEND" })),
    );
    let green_mesh = add_plane(&mut b, 0.5, Some(green));
    let red_mesh = add_plane(&mut b, 0.5, Some(red));
    let blue_mesh = add_plane(&mut b, 0.25, Some(blue));
    // The nearer blended plane comes first in render-node order: drawing in that order
    // would be wrong, so this checks the sort.
    let near_blue = b.add_node("Blue", Some(blue_mesh), at([-0.5, 2.0, 0.0]));
    let red_node = b.add_node(
        "Red",
        Some(red_mesh),
        Trs {
            translation: [0.0, 1.0, 0.0],
            scale: [2.0, 1.0, 1.0],
            ..Trs::default()
        },
    );
    let green_node = b.add_node("Green", Some(green_mesh), at([-0.5, 0.0, 0.0]));
    b.add_scene("S", &[near_blue, red_node, green_node]);
    let mut model = b.build();
    model.doc.extensions_used.push("KHR_materials_unlit".into());
    let mut rig = Rig::new(model);
    let bg = Environment::Uniform([0.0, 0.0, 1.0]);
    let f = rig.render(&settings(N, N, above(), bg));
    common::dump(&f, "blend");
    // World x maps to image -x for this camera (right = -X when looking down with +Z up):
    // find the pixels by their ids instead of by position.
    let mut checked = [false; 3];
    for y in 0..N {
        for x in 0..N {
            let i = px(&f, x, y);
            let c = rgb(&f, x, y);
            let id = f.id[i];
            // Render nodes: 0 blue (near), 1 red, 2 green.
            let neighbours_same =
                [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .all(|(dx, dy)| {
                        let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                        nx >= 0 && ny >= 0 && nx < N as i32 && ny < N as i32 && {
                            let j = px(&f, nx as u32, ny as u32);
                            f.id[j] == id && f.depth[j].is_finite() == f.depth[i].is_finite()
                        }
                    });
            if !neighbours_same {
                continue;
            }
            match id {
                1 if (f.depth[i] - 4.0).abs() < 1e-3 => {
                    // Red over green or over the blue background: the two tell apart by colour.
                    if c.y > 0.25 {
                        assert!(
                            close(c, Vec3::new(0.5, 0.5, 0.0), 1e-2),
                            "red over green {c}"
                        );
                        checked[0] = true;
                    } else {
                        assert!(close(c, Vec3::new(0.5, 0.0, 0.5), 1e-2), "red over sky {c}");
                        assert!((f.color[i][3] - 0.5).abs() < 1e-2, "coverage 0.5");
                        checked[1] = true;
                    }
                }
                // Blue (near) over red over green, back to front.
                0 if c.y > 0.1 => {
                    assert!(
                        close(c, Vec3::new(0.25, 0.25, 0.5), 1e-2),
                        "sorted blend {c}"
                    );
                    checked[2] = true;
                }
                _ => {}
            }
        }
    }
    assert_eq!(checked, [true; 3], "all three cases were seen");
    rig.finish();
}

#[test]
fn double_sided_is_drawn_from_behind_single_sided_is_culled() {
    let below = ortho(Vec3::new(0.0, -5.0, 0.0), Vec3::ZERO, 1.0);
    let bg = Environment::Uniform([0.2, 0.2, 0.2]);
    for double_sided in [false, true] {
        let mut rig = Rig::new(single_plane(
            json!({ "doubleSided": double_sided,
                    "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.5, 0.2, 1.0] } }),
            Trs::default(),
        ));
        let front = rig.render(&settings(N, N, above(), bg.clone()));
        assert!(front.id.iter().all(|&i| i == 0), "front face drawn");
        assert!(close(Vec3::from(front.normal[0]), Vec3::Y, 1e-3));
        let back = rig.render(&settings(N, N, below, bg.clone()));
        if double_sided {
            assert!(
                back.id.iter().all(|&i| i == 0),
                "double-sided back face drawn"
            );
            // The shading normal faces the viewer.
            assert!(close(Vec3::from(back.normal[0]), Vec3::NEG_Y, 1e-3));
        } else {
            assert!(
                back.id.iter().all(|&i| i == NO_HIT),
                "single-sided back face culled"
            );
        }
        rig.finish();
    }
}

#[test]
fn mirrored_single_sided_mesh_keeps_its_front_faces() {
    let mut b = ModelBuilder::new();
    let m = add_material(
        &mut b,
        json!({ "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0] } }),
    );
    let mesh = add_plane(&mut b, 0.5, Some(m));
    let normal = b.add_node("Plain", Some(mesh), at([0.5, 0.0, 0.0]));
    let mirrored = b.add_node(
        "Mirrored",
        Some(mesh),
        Trs {
            translation: [-0.5, 0.0, 0.0],
            scale: [-1.0, 1.0, 1.0],
            ..Trs::default()
        },
    );
    b.add_scene("S", &[normal, mirrored]);
    let mut rig = Rig::new(b.build());
    assert!(rig.scene.render_nodes()[1].world.determinant() < 0.0);
    let f = rig.render(&settings(N, N, above(), Environment::Sky));
    let count = |id: u32| f.id.iter().filter(|&&i| i == id).count();
    assert!(
        count(0) > 100 && count(1) > 100,
        "{} / {}",
        count(0),
        count(1)
    );
    assert!((count(0) as i64 - count(1) as i64).abs() < 40);
    let i = f.id.iter().position(|&i| i == 1).unwrap();
    assert!(
        close(Vec3::from(f.normal[i]), Vec3::Y, 1e-3),
        "mirrored normal still +Y"
    );
    // From below both are culled.
    let below = ortho(Vec3::new(0.0, -5.0, 0.0), Vec3::ZERO, 1.0);
    let f = rig.render(&settings(N, N, below, Environment::Sky));
    assert!(f.id.iter().all(|&i| i == NO_HIT));
    rig.finish();
}

/// A 2x2 checker PNG: red, green / blue, white.
fn checker_png() -> Vec<u8> {
    let texels: [u8; 16] = [
        255, 0, 0, 255, 0, 255, 0, 255, //
        0, 0, 255, 255, 255, 255, 255, 255,
    ];
    let mut out = std::io::Cursor::new(Vec::new());
    image::write_buffer_with_format(
        &mut out,
        &texels,
        2,
        2,
        image::ColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .expect("encode png");
    out.into_inner()
}

fn textured_plane(transform: Option<serde_json::Value>) -> lucent_scene::Model {
    let mut info = json!({ "index": 0 });
    if let Some(t) = transform {
        info["extensions"] = json!({ "KHR_texture_transform": t });
    }
    let mut model = single_plane(
        unlit(
            [1.0; 4],
            json!({ "pbrMetallicRoughness": { "baseColorTexture": info } }),
        ),
        Trs::default(),
    );
    let doc = &mut model.doc;
    doc.samplers
        .push(serde_json::from_value(json!({ "magFilter": 9728, "minFilter": 9728 })).unwrap());
    doc.images.push(
        serde_json::from_value(json!({ "mimeType": "image/png", "uri": "checker.png" })).unwrap(),
    );
    doc.textures
        .push(serde_json::from_value(json!({ "sampler": 0, "source": 0 })).unwrap());
    doc.extensions_used.push("KHR_texture_transform".into());
    model.images.push(lucent_scene::ImageBytes {
        bytes: Some(checker_png()),
        mime: Some("image/png".into()),
    });
    model
}

#[test]
fn texture_transform_offset_and_scale_change_the_sampled_colour() {
    let cam = ortho(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, 2.0);
    let env = Environment::Uniform([0.0; 3]);
    let colours = |f: &Frame| -> Vec<Vec3> {
        [
            (N / 4, N / 4),
            (3 * N / 4, N / 4),
            (N / 4, 3 * N / 4),
            (3 * N / 4, 3 * N / 4),
        ]
        .iter()
        .map(|&(x, y)| rgb(f, x, y))
        .collect()
    };
    let palette = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE];

    let mut rig = Rig::new(textured_plane(None));
    assert!(rig.gpu.warnings().is_empty(), "{:?}", rig.gpu.warnings());
    let plain = colours(&rig.render(&settings(N, N, cam, env.clone())));
    rig.finish();
    // Each quadrant shows one of the four texels.
    for p in palette {
        assert!(plain.iter().any(|c| close(*c, p, 1e-2)), "{p} in {plain:?}");
    }

    // Scale 0.5: only the first texel (red, uv in [0, 0.5]^2) is seen.
    let mut rig = Rig::new(textured_plane(Some(json!({ "scale": [0.5, 0.5] }))));
    let scaled = colours(&rig.render(&settings(N, N, cam, env.clone())));
    rig.finish();
    assert!(
        scaled.iter().all(|c| close(*c, Vec3::X, 1e-2)),
        "{scaled:?}"
    );

    // Offset (0.5, 0) + scale 0.5: only the second texel (green).
    let mut rig = Rig::new(textured_plane(Some(
        json!({ "offset": [0.5, 0.0], "scale": [0.5, 0.5] }),
    )));
    let shifted = colours(&rig.render(&settings(N, N, cam, env)));
    rig.finish();
    assert!(
        shifted.iter().all(|c| close(*c, Vec3::Y, 1e-2)),
        "{shifted:?}"
    );
}
