//! Compressed and alternative-format data: `EXT_meshopt_compression` and
//! `KHR_draco_mesh_compression` (decoded at load, kept compressed on save), `EXT_texture_webp`
//! (decoded, preferred over a fallback only when it decodes), and `KHR_texture_basisu`
//! (transcoded from KTX2, preferred over a fallback only when it decodes).
//!
//! The fixtures in `tests/data/compressed` were made by independent encoders (gltfpack,
//! gltf-pipeline, Pillow/libwebp, Binomial's basisu; see its README), so every comparison here is between
//! Lucent's decoding and another program's uncompressed output or the original model.

mod common;

use std::path::{Path, PathBuf};

use lucent_scene::codecs::{meshopt, texture};
use lucent_scene::editor::Edit;
use lucent_scene::save::{self, SaveOptions};
use lucent_scene::{accessor, geometry, load, load_from_slice, LoadOptions, Model, Scene};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    common::data_dir().join("compressed").join(name)
}

fn load_fixture(name: &str) -> Model {
    load(fixture(name), &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lucent-compressed-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A copy of the model whose views forget their compression: readers then take the views'
/// own buffer ranges — the uncompressed data the encoder wrote into the fallback buffer.
fn as_uncompressed(model: &Model) -> Model {
    let mut plain = model.clone();
    for view in &mut plain.doc.buffer_views {
        if let Some(ext) = view.extensions.as_mut() {
            ext.remove(meshopt::EXT_MESHOPT_COMPRESSION);
        }
    }
    plain.decoded_views = Default::default();
    plain
}

fn modes(model: &Model) -> Vec<meshopt::Mode> {
    model
        .doc
        .buffer_views
        .iter()
        .filter_map(|v| meshopt::compressed(v)?.ok().map(|c| c.mode))
        .collect()
}

/// Triangles with each one's corners rotated to start at its smallest index (winding kept):
/// meshoptimizer's index codec may rotate a triangle's corners, so only this is preserved.
fn canonical_triangles(indices: &[f32]) -> Vec<[u32; 3]> {
    indices
        .chunks(3)
        .map(|t| {
            let t = [t[0] as u32, t[1] as u32, t[2] as u32];
            let first = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[first], t[(first + 1) % 3], t[(first + 2) % 3]]
        })
        .collect()
}

/// Little-endian indices of `stride` bytes, as floats (the accessor reader's form).
fn indices_of(bytes: &[u8], stride: usize) -> Vec<f32> {
    bytes
        .chunks(stride)
        .map(|b| match stride {
            2 => u16::from_le_bytes([b[0], b[1]]) as f32,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        })
        .collect()
}

/// The meshopt mode of the view accessor `a` reads, if compressed.
fn mode_of(model: &Model, a: usize) -> Option<meshopt::Mode> {
    let view = model.doc.accessors[a].buffer_view?.value();
    Some(
        meshopt::compressed(&model.doc.buffer_views[view])?
            .ok()?
            .mode,
    )
}

/// A triangle list as the values of its corners (position, normal, UV, colour, to 1e-5), each
/// triangle rotated to start at its smallest corner, the list sorted: what is drawn,
/// whatever the vertex order, triangle order or corner rotation.
fn corner_triangles(g: &geometry::PrimitiveGeometry) -> Vec<Vec<Vec<u32>>> {
    let corner = |i: u32| -> Vec<u32> {
        let i = i as usize;
        let mut c: Vec<f32> = g.positions[i].to_vec();
        c.extend(g.normals.get(i).into_iter().flatten());
        c.extend(g.uv0.get(i).into_iter().flatten());
        c.extend(g.colors.get(i).into_iter().flatten());
        // Rounded, so that flat normals computed from rotated corners (±0, last bits)
        // compare equal.
        c.iter().map(|v| (v * 1e5).round() as i64 as u32).collect()
    };
    let mut triangles: Vec<Vec<Vec<u32>>> = g
        .indices
        .chunks(3)
        .map(|t| {
            let c: Vec<Vec<u32>> = t.iter().map(|&i| corner(i)).collect();
            let first = (0..3).min_by_key(|&k| c[k].clone()).unwrap();
            (0..3).map(|k| c[(first + k) % 3].clone()).collect()
        })
        .collect();
    triangles.sort();
    triangles
}

/// Accessor `a` of two models: equal, triangles up to the rotation of their corners.
fn assert_same_accessor(got: &Model, want: &Model, a: usize, what: &str) {
    let (g, _) = accessor::read_f32(got, a).unwrap();
    let (w, _) = accessor::read_f32(want, a).unwrap();
    match mode_of(got, a) {
        Some(meshopt::Mode::Triangles) => {
            assert_eq!(
                canonical_triangles(&g),
                canonical_triangles(&w),
                "{what}: accessor {a}"
            )
        }
        _ => assert_eq!(g, w, "{what}: accessor {a}"),
    }
}

// --- EXT_meshopt_compression ------------------------------------------------------------

#[test]
fn meshopt_views_decode_to_the_bytes_the_encoder_wrote_uncompressed() {
    let mut seen = Vec::new();
    for name in [
        "BoxAnimated_meshopt_fallback.glb",
        "MeshPrimitiveModes_meshopt_fallback.glb",
    ] {
        let model = load_fixture(name);
        assert!(model.warnings.is_empty(), "{name}: {:?}", model.warnings);
        seen.extend(modes(&model));
        let mut compressed = 0;
        for (v, view) in model.doc.buffer_views.iter().enumerate() {
            let Some(decoded) = meshopt::view_bytes(&model, v) else {
                continue;
            };
            compressed += 1;
            let decoded = decoded.unwrap_or_else(|e| panic!("{name} view {v}: {e}"));
            let start = view.offset() as usize;
            let fallback =
                &model.buffers[view.buffer.value()][start..start + view.byte_length as usize];
            let c = meshopt::compressed(view).unwrap().unwrap();
            match c.mode {
                meshopt::Mode::Triangles => {
                    let stride = c.byte_stride as usize;
                    assert_eq!(
                        canonical_triangles(&indices_of(&decoded, stride)),
                        canonical_triangles(&indices_of(fallback, stride)),
                        "{name} view {v}"
                    );
                }
                _ => assert_eq!(&decoded[..], fallback, "{name} view {v}"),
            }
            assert!(
                c.byte_length < view.byte_length,
                "{name} view {v} is really compressed"
            );
        }
        assert!(compressed >= 3, "{name}: {compressed} compressed views");
    }
    for mode in [
        meshopt::Mode::Attributes,
        meshopt::Mode::Triangles,
        meshopt::Mode::Indices,
    ] {
        assert!(seen.contains(&mode), "no fixture has a {mode:?} view");
    }
}

#[test]
fn meshopt_geometry_and_animation_read_the_decoded_bytes() {
    for name in [
        "BoxAnimated_meshopt_fallback.glb",
        "MeshPrimitiveModes_meshopt_fallback.glb",
    ] {
        let model = load_fixture(name);
        let plain = as_uncompressed(&model);
        for a in 0..model.doc.accessors.len() {
            assert_same_accessor(&model, &plain, a, name);
        }
        let scene = Scene::new(model).unwrap();
        let reference = Scene::new(plain).unwrap();
        assert_eq!(scene.render_nodes().len(), reference.render_nodes().len());
        for rp in scene.render_primitives() {
            let (m, p) = (rp.mesh as usize, rp.primitive as usize);
            let got = geometry::decode(scene.model(), m, p, None).unwrap();
            let want = geometry::decode(reference.model(), m, p, None).unwrap();
            assert!(!got.positions.is_empty());
            if got.topology() == geometry::Topology::Triangles {
                // Rotated corners move unwelded (flat-shaded) vertices: compare values.
                assert_eq!(
                    corner_triangles(&got),
                    corner_triangles(&want),
                    "{name} mesh {m} primitive {p}"
                );
                continue;
            }
            assert_eq!(got, want, "{name} mesh {m} primitive {p}");
        }
    }
}

/// Largest difference between two accessors' components, and the largest component.
fn max_difference(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn meshopt_filters_decode_to_the_values_of_the_unfiltered_encoding() {
    // The same model through gltfpack twice: -cc (octahedral normals, quaternion rotations,
    // exponential translations; the extension required, the fallback buffer without data)
    // and -cf (no filters). Filters are lossy: the values agree within their precision.
    let filtered = load_fixture("BoxAnimated_meshopt_filters.glb");
    let required = &filtered.doc.extensions_required;
    assert!(required
        .iter()
        .any(|e| e == meshopt::EXT_MESHOPT_COMPRESSION));
    let plain = load_fixture("BoxAnimated_meshopt_fallback.glb");
    let filter_of = |a: usize| {
        let view = filtered.doc.accessors[a].buffer_view?.value();
        Some(
            meshopt::compressed(&filtered.doc.buffer_views[view])?
                .ok()?
                .filter,
        )
    };
    let mut seen = Vec::new();
    // Animation data: both runs resample the same keyframes, in the same order.
    for anim in &plain.doc.animations {
        for sampler in &anim.samplers {
            let a = sampler.output.value();
            let filter = filter_of(a).unwrap();
            seen.push(filter);
            let (got, _) = accessor::read_f32(&filtered, a).unwrap();
            let (want, _) = accessor::read_f32(&plain, a).unwrap();
            let tolerance = match filter {
                // 16-bit quaternion components (12 bits and more of precision).
                meshopt::Filter::Quaternion => 2e-3,
                // 16-bit and more of mantissa on translations of a few units.
                meshopt::Filter::Exponential => 1e-3,
                _ => 0.0,
            };
            let diff = match filter {
                // q and -q are one rotation; the filter may reconstruct either.
                meshopt::Filter::Quaternion => got
                    .chunks(4)
                    .zip(want.chunks(4))
                    .map(|(g, w)| {
                        let negated: Vec<f32> = w.iter().map(|v| -v).collect();
                        max_difference(g, w).min(max_difference(g, &negated))
                    })
                    .fold(0.0, f32::max),
                _ => max_difference(&got, &want),
            };
            assert!(
                diff <= tolerance,
                "accessor {a} ({filter:?}): off by {diff}"
            );
        }
    }
    // Normals: the runs may order vertices differently; match triangles by their corners'
    // (exactly quantized) positions and compare the normals there.
    for (m, mesh) in plain.doc.meshes.iter().enumerate() {
        for p in 0..mesh.primitives.len() {
            let normal = mesh.primitives[p].attributes.get("NORMAL").unwrap().value();
            seen.push(filter_of(normal).unwrap());
            let got = normals_by_position(&filtered, m, p);
            let want = normals_by_position(&plain, m, p);
            assert_eq!(got.len(), want.len());
            for ((pg, ng), (pw, nw)) in got.iter().zip(&want) {
                assert_eq!(pg, pw, "mesh {m}: the same triangles");
                // 8-bit octahedral against 8-bit normalized components: a few 1/127 steps.
                let diff = max_difference(ng, nw);
                assert!(diff <= 0.05, "mesh {m}: a normal off by {diff}");
                let len = (ng[0] * ng[0] + ng[1] * ng[1] + ng[2] * ng[2]).sqrt();
                assert!(
                    (len - 1.0).abs() < 0.02,
                    "mesh {m}: a normal of length {len}"
                );
            }
        }
    }
    for f in [
        meshopt::Filter::Octahedral,
        meshopt::Filter::Quaternion,
        meshopt::Filter::Exponential,
    ] {
        assert!(seen.contains(&f), "the fixture has no {f:?} view");
    }
    Scene::new(filtered).expect("the filtered model flattens");
}

/// Each triangle of a primitive as its corners' position bits (rotated to start at the
/// smallest) and their normals in the same order, sorted by position.
fn normals_by_position(model: &Model, m: usize, p: usize) -> Vec<(Vec<u32>, Vec<f32>)> {
    let g = geometry::decode(model, m, p, None).unwrap();
    let mut triangles: Vec<(Vec<u32>, Vec<f32>)> = g
        .indices
        .chunks(3)
        .map(|t| {
            let pos = |k: usize| g.positions[t[k] as usize].map(f32::to_bits);
            let first = (0..3).min_by_key(|&k| pos(k)).unwrap();
            let order = [first, (first + 1) % 3, (first + 2) % 3];
            let positions = order.iter().flat_map(|&k| pos(k)).collect();
            let normals = order
                .iter()
                .flat_map(|&k| g.normals[t[k] as usize])
                .collect();
            (positions, normals)
        })
        .collect();
    triangles.sort_by(|a, b| a.0.cmp(&b.0));
    triangles
}

#[test]
fn meshopt_fallback_buffers_without_data_are_no_problem() {
    let model = load_fixture("BoxAnimated_meshopt_filters.glb");
    let fallback = (0..model.doc.buffers.len())
        .find(|&b| meshopt::is_fallback(&model.doc.buffers[b]))
        .expect("a fallback buffer");
    assert!(model.doc.buffers[fallback].uri.is_none());
    assert!(model.buffer_missing(fallback).is_some(), "it has no bytes");
    assert!(
        model.warnings.is_empty(),
        "no warning for it: {:?}",
        model.warnings
    );
}

/// Rebuilds a `.glb` from its JSON (changed by `edit`) and its BIN chunk.
fn edited_glb(path: &Path, edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin = &bytes[20 + json_len..];
    edit(&mut json);
    let mut text = serde_json::to_vec(&json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(bin);
    out
}

/// The first compressed view's index and its extension object, as JSON.
fn first_payload(json: &mut Value) -> (usize, &mut Value) {
    let views = json["bufferViews"].as_array_mut().unwrap();
    let v = views
        .iter()
        .position(|v| v.pointer("/extensions/EXT_meshopt_compression").is_some())
        .unwrap();
    (
        v,
        views[v]
            .pointer_mut("/extensions/EXT_meshopt_compression")
            .unwrap(),
    )
}

/// A change to a meshopt payload's JSON.
type PayloadEdit = Box<dyn Fn(&mut Value)>;

#[test]
fn malformed_meshopt_payloads_are_refused_naming_the_view() {
    let path = fixture("BoxAnimated_meshopt_filters.glb");
    let mut view = 0;
    let cases: [(&str, PayloadEdit); 4] = [
        (
            "not a multiple of 4",
            Box::new(|p| p["byteStride"] = 6.into()),
        ),
        (
            "do not fill",
            Box::new(|p| p["count"] = (p["count"].as_u64().unwrap() + 1).into()),
        ),
        (
            "exceed buffer",
            Box::new(|p| p["byteLength"] = 1_000_000.into()),
        ),
        // Cut short, the stream ends before its tail: meshoptimizer refuses it.
        (
            "do not decode",
            Box::new(|p| p["byteLength"] = (p["byteLength"].as_u64().unwrap() / 2).into()),
        ),
    ];
    for (expected, change) in cases {
        let bytes = edited_glb(&path, |json| {
            let (v, payload) = first_payload(json);
            view = v;
            change(payload);
        });
        let err = load_from_slice(&bytes, path.parent().unwrap(), &LoadOptions::default())
            .err()
            .unwrap_or_else(|| panic!("a payload whose data {expected} loaded"))
            .to_string();
        assert!(err.contains(&format!("buffer view {view}")), "{err}");
        assert!(
            err.contains("EXT_meshopt_compression") && err.contains(expected),
            "{err}"
        );
    }
}

/// Each compressed view's payload and the compressed bytes it names.
fn compressed_bytes(model: &Model) -> Vec<(usize, Vec<u8>)> {
    model
        .doc
        .buffer_views
        .iter()
        .enumerate()
        .filter_map(|(v, view)| {
            let c = meshopt::compressed(view)?.unwrap();
            let start = c.byte_offset as usize;
            let data = &model.buffers[c.buffer as usize][start..start + c.byte_length as usize];
            Some((v, data.to_vec()))
        })
        .collect()
}

#[test]
fn saving_keeps_meshopt_data_compressed_and_lossless() {
    for name in [
        "BoxAnimated_meshopt_filters.glb",
        "BoxAnimated_meshopt_fallback.glb",
    ] {
        let model = load_fixture(name);
        let original = compressed_bytes(&model);
        let dir = scratch(name.trim_end_matches(".glb"));
        for out in ["saved.glb", "saved.gltf"] {
            let path = dir.join(out);
            save::save(&model, &path, &SaveOptions::default())
                .unwrap_or_else(|e| panic!("{name} → {out}: {e}"));
            let saved = load(&path, &LoadOptions::default()).unwrap();
            assert_eq!(
                compressed_bytes(&saved),
                original,
                "{name} → {out}: the compressed bytes"
            );
            for (v, view) in saved.doc.buffer_views.iter().enumerate() {
                let Some(c) = meshopt::compressed(view) else {
                    continue;
                };
                let (c, was) = (
                    c.unwrap(),
                    meshopt::compressed(&model.doc.buffer_views[v])
                        .unwrap()
                        .unwrap(),
                );
                assert_eq!(
                    (c.mode, c.filter, c.count, c.byte_stride),
                    (was.mode, was.filter, was.count, was.byte_stride)
                );
            }
            for a in 0..model.doc.accessors.len() {
                // The same compressed bytes: equal, triangle corners and all.
                assert_eq!(
                    accessor::read_f32(&saved, a).unwrap(),
                    accessor::read_f32(&model, a).unwrap(),
                    "{name} → {out}: accessor {a}"
                );
            }
            // No decoded copy: the written data is no larger than what was read.
            let written: usize = saved.buffers.iter().map(Vec::len).sum();
            let read: usize = model.buffers.iter().map(Vec::len).sum();
            assert!(
                written <= read + 64,
                "{name} → {out}: {written} bytes written, {read} read"
            );
            let fallbacks = saved
                .doc
                .buffers
                .iter()
                .filter(|b| meshopt::is_fallback(b))
                .count();
            // A fallback buffer stays one, unless a .glb merged its data into the BIN chunk.
            let merged = out.ends_with(".glb") && model.buffer_missing(1).is_none();
            assert_eq!(
                fallbacks,
                usize::from(!merged),
                "{name} → {out}: the fallback buffer"
            );
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_merged_meshopt_model_reads_its_own_compressed_buffer() {
    let path = fixture("BoxAnimated_meshopt_filters.glb");
    let alone = Scene::new(load(&path, &LoadOptions::default()).unwrap()).unwrap();
    let mut scene = Scene::new(lucent_scene::demo::car_model()).unwrap();
    let accessors = scene.model().doc.accessors.len();
    scene.apply(Edit::MergeScene { path }).unwrap();
    for a in 0..alone.model().doc.accessors.len() {
        assert_eq!(
            accessor::read_f32(scene.model(), accessors + a).unwrap(),
            accessor::read_f32(alone.model(), a).unwrap(),
            "merged accessor {a}"
        );
    }
    let err = scene.apply(Edit::Compact).unwrap_err().to_string();
    assert!(err.contains("EXT_meshopt_compression"), "{err}");
}

// --- EXT_texture_webp -------------------------------------------------------------------

/// The pattern `make_texture_fixtures.py` draws, texel by texel.
fn pattern() -> Vec<u8> {
    (0..8u8)
        .flat_map(|y| {
            (0..8u8).flat_map(move |x| [x * 32 + 16, y * 32 + 16, ((x + y) % 2) * 255, 255])
        })
        .collect()
}

#[test]
fn a_required_webp_texture_decodes_to_its_pixels() {
    let model = load_fixture("quad_webp.gltf");
    let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
    assert!(passed.is_empty(), "{passed:?}");
    assert_eq!((rgba.width, rgba.height), (8, 8));
    assert_eq!(rgba.pixels, pattern(), "lossless WebP is exact");
    let png = load_fixture("quad_png.gltf");
    let (from_png, _) = texture::decode_texture(&png, &png.doc.textures[0]).unwrap();
    assert_eq!(from_png.pixels, rgba.pixels, "the same pixels as the PNG");
    Scene::new(model).expect("a required EXT_texture_webp flattens");
}

#[test]
fn a_used_webp_is_preferred_over_its_fallback_only_when_it_decodes() {
    let mut model = load_fixture("quad_webp_fallback.gltf");
    let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
    assert_eq!(rgba.image, 1, "the WebP image");
    assert!(passed.is_empty(), "{passed:?}");
    // A WebP whose data is damaged: the PNG fallback shows, and the reason is reported.
    let webp = model.images[1].bytes.as_mut().unwrap();
    webp.truncate(20);
    let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
    assert_eq!(
        (rgba.image, &rgba.pixels),
        (0, &pattern()),
        "the PNG fallback"
    );
    assert_eq!(passed.len(), 1, "{passed:?}");
    assert!(
        passed[0].contains("image 1 (EXT_texture_webp)"),
        "{passed:?}"
    );
}

#[test]
fn the_validator_webp_images_decode_to_red() {
    let Some(tests) = lucent_testdata::validator_tests() else {
        return;
    };
    let dir = tests.dir().join("ext/EXT_texture_webp/data");
    let images = load(dir.join("image/valid.gltf"), &LoadOptions::default()).unwrap();
    assert_eq!(images.doc.images.len(), 6);
    for i in 0..images.doc.images.len() {
        let bytes = texture::image_bytes(&images, i).unwrap();
        let (w, h, pixels) =
            texture::decode_rgba(bytes).unwrap_or_else(|e| panic!("image {i}: {e}"));
        assert!(w > 0 && h > 0);
        // Lossy VP8 may stray a few steps; every visible texel is red.
        for px in pixels.chunks(4).filter(|p| p[3] > 0) {
            assert!(
                px[0] >= 240 && px[1] <= 16 && px[2] <= 16,
                "image {i}: texel {px:?}"
            );
        }
    }
    let textures = load(dir.join("texture/valid.gltf"), &LoadOptions::default()).unwrap();
    let (rgba, passed) = texture::decode_texture(&textures, &textures.doc.textures[0]).unwrap();
    assert_eq!(rgba.image, 1, "the WebP over the PNG fallback ({passed:?})");
}

// --- KHR_texture_basisu -----------------------------------------------------------------

/// The texels of the blocks image, from its PNG (decoded by the `image` crate).
fn blocks_png() -> Vec<u8> {
    let png = load_fixture("quad_blocks_png.gltf");
    let (rgba, passed) = texture::decode_texture(&png, &png.doc.textures[0]).unwrap();
    assert!(passed.is_empty(), "{passed:?}");
    assert_eq!((rgba.width, rgba.height), (16, 16));
    rgba.pixels
}

/// The largest difference of any channel of any texel.
fn largest_difference(a: &[u8], b: &[u8]) -> u8 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

#[test]
fn required_basisu_textures_transcode_to_the_encoded_image() {
    let want = blocks_png();
    // UASTC keeps a block of one colour exactly; ETC1S quantizes colours to 5 bits (a step of
    // 8) with intensity offsets, and the encoder's own report is within 5 steps here.
    for (name, tolerance) in [("quad_basisu.gltf", 1), ("quad_basisu_etc1s.gltf", 8)] {
        let model = load_fixture(name);
        let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
        assert!(passed.is_empty(), "{name}: {passed:?}");
        assert_eq!((rgba.width, rgba.height), (16, 16), "{name}");
        let off = largest_difference(&rgba.pixels, &want);
        assert!(off <= tolerance, "{name}: a channel is {off} off the PNG");
        Scene::new(model).unwrap_or_else(|e| panic!("{name} flattens: {e}"));
    }
    // The blocks differ by 64 a step: an image flipped or mirrored would be far off.
    let mut flipped = want.clone();
    flipped.reverse();
    assert!(largest_difference(&flipped, &want) > 8);
}

#[test]
fn a_used_basisu_texture_is_preferred_over_its_fallback_only_when_it_decodes() {
    let mut model = load_fixture("quad_basisu_fallback.gltf");
    let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
    assert_eq!(rgba.image, 1, "the KTX2 image");
    assert!(passed.is_empty(), "{passed:?}");
    // A KTX2 whose data is cut short: the PNG shows, and the reason is reported.
    let ktx2 = model.images[1].bytes.as_mut().unwrap();
    ktx2.truncate(ktx2.len() - 40);
    let (rgba, passed) = texture::decode_texture(&model, &model.doc.textures[0]).unwrap();
    assert_eq!((rgba.image, &rgba.pixels), (0, &blocks_png()), "the PNG");
    assert_eq!(passed.len(), 1, "{passed:?}");
    assert!(
        passed[0].contains("image 1 (KHR_texture_basisu)"),
        "{passed:?}"
    );
}

/// Every prefix of the file and every byte set to 0x00, 0xFF and 0x55 in turn.
fn damaged_copies(bytes: &[u8]) -> impl Iterator<Item = Vec<u8>> + '_ {
    let cut = (0..bytes.len()).map(|n| bytes[..n].to_vec());
    let set = (0..bytes.len()).flat_map(move |i| {
        [0u8, 0xff, 0x55].map(|v| {
            let mut b = bytes.to_vec();
            b[i] = v;
            b
        })
    });
    cut.chain(set)
}

#[test]
fn damaged_ktx2_files_are_an_error_or_an_image_never_a_panic_or_a_huge_allocation() {
    // A header byte set to 0xFF once made the transcoder allocate 16 GB (a 4-billion-texel
    // width) or 4 GB (a level's stated Zstandard length): the container is checked first.
    for name in ["blocks_uastc.ktx2", "blocks_etc1s.ktx2"] {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let (mut decoded, mut refused) = (0, 0);
        for damaged in damaged_copies(&bytes) {
            match texture::dimensions(&damaged) {
                Some((w, h)) if w > 16384 || h > 16384 => assert!(
                    lucent_scene::codecs::basisu::decode_rgba(&damaged).is_err(),
                    "{name}: a {w}×{h} image decoded"
                ),
                _ => {}
            }
            match lucent_scene::codecs::basisu::decode_rgba(&damaged) {
                Ok((w, h, pixels)) => {
                    assert_eq!(pixels.len(), (w * h * 4) as usize, "{name}");
                    decoded += 1;
                }
                Err(_) => refused += 1,
            }
        }
        // Bytes the transcoder never reads (padding, key-value data) may change freely.
        assert!(
            decoded > 0 && refused > 0,
            "{name}: {decoded} decoded, {refused} refused"
        );
        // Whole header fields set to what one flipped byte cannot reach: a section offset
        // near 2^64 (the transcoder's own bound check overflowed on it), key/value data not a
        // whole number of words (its parser ran past the end), a size claiming 16384² texels.
        let field = |at: usize, value: &[u8]| {
            let mut b = bytes.clone();
            b[at..at + value.len()].copy_from_slice(value);
            b
        };
        let kvd_length = u32::from_le_bytes(bytes[60..64].try_into().unwrap());
        for (what, damaged) in [
            ("sgd offset", field(64, &(u64::MAX - 8).to_le_bytes())),
            ("kvd offset", field(56, &u32::MAX.to_le_bytes())),
            ("kvd length", field(60, &(kvd_length + 1).to_le_bytes())),
            ("size", field(20, &[0, 0x40, 0, 0, 0, 0x40, 0, 0])),
        ] {
            let err = lucent_scene::codecs::basisu::decode_rgba(&damaged)
                .expect_err(&format!("{name}: a damaged {what} decoded"));
            assert!(err.contains("KTX2"), "{name}, {what}: {err}");
        }
    }
}

// --- KHR_draco_mesh_compression ---------------------------------------------------------

/// A primitive's triangles as (corner positions, corner normals), positions on a 1/100 grid
/// and rotated to start at the smallest, sorted: comparable across vertex orders and within
/// Draco's quantization.
fn triangles_on_grid(model: &Model) -> Vec<(Vec<i64>, Vec<f32>)> {
    let g = geometry::decode(model, 0, 0, None).unwrap();
    let mut out: Vec<(Vec<i64>, Vec<f32>)> = g
        .indices
        .chunks(3)
        .map(|t| {
            let pos = |k: usize| g.positions[t[k] as usize].map(|v| (v * 100.0).round() as i64);
            let first = (0..3).min_by_key(|&k| pos(k)).unwrap();
            let order = [first, (first + 1) % 3, (first + 2) % 3];
            let normals = order.iter().flat_map(|&k| g.normals[t[k] as usize]);
            (
                order.iter().flat_map(|&k| pos(k)).collect(),
                normals.collect(),
            )
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The decoded Box against the original: the same triangles, positions within Draco's
/// 11-bit and normals within its 8-bit quantization (gltf-pipeline's defaults).
fn assert_is_the_box(model: &Model, what: &str) {
    let original = load(
        common::data_dir().join("Box/Box.gltf"),
        &LoadOptions::default(),
    )
    .unwrap();
    let (got, want) = (triangles_on_grid(model), triangles_on_grid(&original));
    assert_eq!(got.len(), 12, "{what}");
    for ((pg, ng), (pw, nw)) in got.iter().zip(&want) {
        assert_eq!(pg, pw, "{what}: the same triangles");
        let diff = max_difference(ng, nw);
        assert!(diff <= 0.02, "{what}: a normal off by {diff}");
    }
    let (positions, _) = accessor::read_f32(
        model,
        geometry::attribute(&model.doc.meshes[0].primitives[0], "POSITION").unwrap(),
    )
    .unwrap();
    let largest = positions.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    assert!(
        (largest - 0.5).abs() <= 1e-3,
        "{what}: positions reach {largest}"
    );
}

#[test]
fn a_required_draco_model_decodes_to_the_box() {
    let model = load_fixture("Box_draco.glb");
    assert!(model
        .doc
        .extensions_required
        .iter()
        .any(|e| e == "KHR_draco_mesh_compression"));
    let prim = &model.doc.meshes[0].primitives[0];
    let position = geometry::attribute(prim, "POSITION").unwrap();
    assert!(
        model.doc.accessors[position].buffer_view.is_none(),
        "no fallback data"
    );
    assert_is_the_box(&model, "Box_draco.glb");
    Scene::new(model).expect("it flattens");
}

#[test]
fn a_used_draco_model_reads_the_draco_data_not_the_fallback() {
    let mut model = load_fixture("Box_draco_fallback.glb");
    assert_is_the_box(&model, "Box_draco_fallback.glb");
    // Zero every fallback accessor's bytes: what is read stays the Box.
    let prim = model.doc.meshes[0].primitives[0].clone();
    let fallbacks = prim
        .attributes
        .values()
        .map(|a| a.value())
        .chain(prim.indices.map(|i| i.value()));
    for a in fallbacks {
        let view = &model.doc.buffer_views[model.doc.accessors[a].buffer_view.unwrap().value()];
        let (start, len) = (view.offset() as usize, view.byte_length as usize);
        model.buffers[view.buffer.value()][start..start + len].fill(0);
    }
    assert_is_the_box(&model, "Box_draco_fallback.glb without its fallback");
}

#[test]
fn damaged_draco_data_is_refused_naming_the_primitive() {
    let path = fixture("Box_draco.glb");
    let bytes = edited_glb(&path, |json| {
        let view = &mut json["bufferViews"][0];
        view["byteLength"] = (view["byteLength"].as_u64().unwrap() / 2).into();
    });
    let err = load_from_slice(&bytes, path.parent().unwrap(), &LoadOptions::default())
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("mesh 0 primitive 0") && err.contains("KHR_draco_mesh_compression"),
        "{err}"
    );
}

#[test]
fn saving_keeps_draco_data_compressed() {
    let model = load_fixture("Box_draco.glb");
    let bitstream = |m: &Model| {
        let payload = lucent_scene::codecs::draco::payload(&m.doc.meshes[0].primitives[0])
            .unwrap()
            .unwrap();
        let view = &m.doc.buffer_views[payload.buffer_view as usize];
        let start = view.offset() as usize;
        (
            payload.attributes.clone(),
            m.buffers[view.buffer.value()][start..start + view.byte_length as usize].to_vec(),
        )
    };
    let dir = scratch("draco");
    for out in ["saved.glb", "saved.gltf"] {
        let path = dir.join(out);
        save::save(&model, &path, &SaveOptions::default()).unwrap();
        let saved = load(&path, &LoadOptions::default()).unwrap();
        assert_eq!(
            bitstream(&saved),
            bitstream(&model),
            "{out}: the same bitstream"
        );
        let position = geometry::attribute(&saved.doc.meshes[0].primitives[0], "POSITION").unwrap();
        assert!(
            saved.doc.accessors[position].buffer_view.is_none(),
            "{out}: no decoded copy"
        );
        assert_is_the_box(&saved, out);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn damaged_compressed_bytes_are_an_error_or_a_model_never_a_panic() {
    // Every byte of the Draco bitstream and of the first meshopt streams flipped in turn.
    for (name, range) in [
        ("Box_draco.glb", 0..118usize),
        ("BoxAnimated_meshopt_filters.glb", 0..400),
    ] {
        let path = fixture(name);
        let bytes = std::fs::read(&path).unwrap();
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let bin = 20 + json_len + 8;
        for at in range {
            let mut damaged = bytes.clone();
            damaged[bin + at] ^= 0x5a;
            let outcome = std::panic::catch_unwind(|| {
                if let Ok(model) =
                    load_from_slice(&damaged, path.parent().unwrap(), &LoadOptions::default())
                {
                    let _ = Scene::new(model);
                }
            });
            assert!(outcome.is_ok(), "{name}: byte {at} flipped: a panic");
        }
    }
}
