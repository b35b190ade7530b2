//! Generated tangents on real models follow glTF's tangent-space convention and are valid
//! TANGENT data: checked against the tangents the models' authors exported (a frame Lucent
//! did not compute), against a frame computed per triangle from the UV derivatives, and for
//! unit length, orthogonality and w = ±1 on every vertex.

use glam::{Vec2, Vec3};
use lucent_scene::geometry::{self, PrimitiveGeometry};
use lucent_scene::{LoadOptions, Scene};

/// One primitive's tangents: as the file has them, and as Lucent generates them.
struct TangentPair {
    authored: Vec<[f32; 4]>,
    generated: Vec<[f32; 4]>,
}

/// Per primitive of `name` that has a TANGENT attribute: the authored tangents, and the
/// tangents Lucent generates from the same positions, normals, UVs and indices.
fn authored_and_generated(name: &str) -> Option<Vec<TangentPair>> {
    let corpus = lucent_testdata::corpus()?;
    let model = lucent_scene::load(&corpus.model(name).path, &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut out = Vec::new();
    for (m, mesh) in model.doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if geometry::attribute(prim, "TANGENT").is_none() {
                continue;
            }
            let g = geometry::decode(&model, m, p, None).expect("decodes");
            assert!(!g.generated_tangents && g.tangents.len() == g.positions.len());
            let generated =
                geometry::generate_tangents(&g.positions, &g.normals, &g.uv0, &g.indices);
            out.push(TangentPair {
                authored: g.tangents,
                generated,
            });
        }
    }
    assert!(
        !out.is_empty(),
        "{name}: no primitive has authored tangents"
    );
    Some(out)
}

/// Generated tangents agree with the exported ones: the same handedness (w) almost
/// everywhere — a flipped bitangent convention gets it wrong almost everywhere — and the same
/// direction within a few degrees on most vertices (exporters weld and split vertices their
/// own way, which moves tangents at seams).
fn assert_generated_tangents_match_the_authored_ones(name: &str) {
    let Some(prims) = authored_and_generated(name) else {
        return;
    };
    let (mut vertices, mut same_w, mut close) = (0usize, 0usize, 0usize);
    for pair in &prims {
        for (a, g) in pair.authored.iter().zip(&pair.generated) {
            let (ta, tg) = (Vec3::new(a[0], a[1], a[2]), Vec3::new(g[0], g[1], g[2]));
            vertices += 1;
            same_w += usize::from((a[3] < 0.0) == (g[3] < 0.0));
            let cos = ta.normalize_or_zero().dot(tg.normalize_or_zero());
            close += usize::from(cos > 10f32.to_radians().cos());
        }
    }
    let same_w = same_w as f64 / vertices as f64;
    let close = close as f64 / vertices as f64;
    eprintln!("{name}: {vertices} vertices, same w {same_w:.4}, direction within 10° {close:.4}");
    assert!(vertices > 50, "{name}: only {vertices} vertices");
    assert!(
        same_w > 0.99,
        "{name}: handedness agrees on {same_w:.4} of the vertices"
    );
    assert!(
        close > 0.9,
        "{name}: direction agrees on {close:.4} of the vertices"
    );
}

#[test]
fn generated_tangents_match_the_authored_ones_on_lights_punctual_lamp() {
    assert_generated_tangents_match_the_authored_ones("LightsPunctualLamp");
}

#[test]
fn generated_tangents_match_the_authored_ones_on_alpha_blend_mode_test() {
    assert_generated_tangents_match_the_authored_ones("AlphaBlendModeTest");
}

/// The primitives of a corpus model whose tangents Lucent generated.
fn generated(name: &str) -> Option<Vec<PrimitiveGeometry>> {
    let corpus = lucent_testdata::corpus()?;
    let scene = Scene::load(&corpus.model(name).path, &Default::default()).expect("loads");
    let all: Vec<PrimitiveGeometry> = (0..scene.render_primitives().len())
        .filter_map(|i| scene.generated_geometry(i))
        .filter(|g| g.generated_tangents)
        .map(|g| (**g).clone())
        .collect();
    assert!(
        !all.is_empty(),
        "{name}: no primitive got generated tangents"
    );
    Some(all)
}

/// dP/du and dP/dv of a triangle, from its corners' positions and UVs; `None` where the UVs
/// are degenerate (no parametrisation).
fn uv_derivatives(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<(Vec3, Vec3)> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if det.abs() < 1e-12 {
        return None;
    }
    let dpdu = (e1 * d2.y - e2 * d1.y) / det;
    let dpdv = (e2 * d1.x - e1 * d2.x) / det;
    Some((dpdu, dpdv))
}

/// Over every triangle corner with a usable parametrisation: the fraction whose tangent
/// follows +dP/du, and the fraction whose bitangent (cross(n, t) × w) points up the image.
/// glTF's UV origin is the image's top-left corner, so "up" is -dP/dv.
fn agreement(g: &PrimitiveGeometry) -> (f64, f64, usize) {
    let (mut along_u, mut up, mut corners) = (0usize, 0usize, 0usize);
    for tri in g.indices.chunks_exact(3) {
        let v = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let p = v.map(|i| Vec3::from(g.positions[i]));
        let uv = v.map(|i| Vec2::from(g.uv0[i]));
        let Some((dpdu, dpdv)) = uv_derivatives(p, uv) else {
            continue;
        };
        for &i in &v {
            let n = Vec3::from(g.normals[i]).normalize();
            let t = g.tangents[i];
            let (t, w) = (Vec3::new(t[0], t[1], t[2]), t[3]);
            // Only what lies in the tangent plane says anything about the frame.
            let u_dir = dpdu - n * n.dot(dpdu);
            let up_dir = -(dpdv - n * n.dot(dpdv));
            if u_dir.length() < 1e-6 || up_dir.length() < 1e-6 {
                continue;
            }
            corners += 1;
            along_u += usize::from(t.dot(u_dir) > 0.0);
            up += usize::from((n.cross(t) * w).dot(up_dir) > 0.0);
        }
    }
    let total = corners.max(1) as f64;
    (along_u as f64 / total, up as f64 / total, corners)
}

fn assert_frames_follow_the_uvs(name: &str) {
    let Some(prims) = generated(name) else {
        return;
    };
    for (k, g) in prims.iter().enumerate() {
        let (along_u, up, corners) = agreement(g);
        eprintln!(
            "{name} #{k}: {corners} corners, tangent along +U {along_u:.4}, bitangent up {up:.4}"
        );
        assert!(corners > 100, "{name} #{k}: only {corners} usable corners");
        // Seams and vertices shared by mirrored UV islands disagree; almost nothing else may.
        assert!(
            along_u > 0.97,
            "{name} #{k}: tangent along +U at {along_u:.4}"
        );
        assert!(up > 0.97, "{name} #{k}: bitangent up the image at {up:.4}");
    }
}

#[test]
fn generated_bitangents_point_up_the_texture_on_damaged_helmet() {
    assert_frames_follow_the_uvs("DamagedHelmet");
}

#[test]
fn generated_bitangents_point_up_the_texture_on_normal_tangent_test() {
    assert_frames_follow_the_uvs("NormalTangentTest");
}

/// What the Khronos validator asks of a TANGENT accessor (unit xyz, w = ±1), and what
/// normal mapping needs (xyz orthogonal to the normal), on every vertex — degenerate UVs
/// included (DamagedHelmet has some, e.g. around vertex 2760).
#[test]
fn every_generated_tangent_on_damaged_helmet_is_a_unit_vector_orthogonal_to_the_normal() {
    let Some(prims) = generated("DamagedHelmet") else {
        return;
    };
    for g in &prims {
        assert_eq!(g.tangents.len(), g.positions.len());
        for (i, (t, n)) in g.tangents.iter().zip(&g.normals).enumerate() {
            let xyz = Vec3::new(t[0], t[1], t[2]);
            assert!(
                (xyz.length() - 1.0).abs() < 5e-4,
                "vertex {i}: tangent {t:?} is not unit length"
            );
            assert!(t[3] == 1.0 || t[3] == -1.0, "vertex {i}: w = {}", t[3]);
            let n = Vec3::from(*n).normalize();
            assert!(
                xyz.dot(n).abs() < 1e-3,
                "vertex {i}: tangent {t:?} not orthogonal to normal {n:?}"
            );
        }
    }
}
