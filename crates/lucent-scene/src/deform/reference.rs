//! The plain CPU deformation: the definition the GPU compute pass is checked against.

use glam::{Mat4, Vec3, Vec4};

use super::DeformInputs;
use crate::geometry::PrimitiveGeometry;

/// Deformed vertex streams (the layouts the GPU's deformed buffers use).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeformedVertices {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 4]>,
}

/// Morphs (base + Σ wᵢ·Δᵢ), then skins (Σ weight × joint matrix) the positions, normals and
/// tangents of `geometry`. Normals and tangents are transformed by the skin matrix's linear
/// part and normalized (tangent `w` kept); flat normals are recomputed from the deformed
/// triangles. Joint indices outside `joint_matrices` contribute nothing.
pub fn deform_reference(
    geometry: &PrimitiveGeometry,
    inputs: &DeformInputs,
    weights: &[f32],
    joint_matrices: Option<&[Mat4]>,
) -> DeformedVertices {
    let n = geometry.positions.len();
    let mut out = DeformedVertices {
        positions: Vec::with_capacity(n),
        normals: Vec::with_capacity(geometry.normals.len()),
        tangents: Vec::with_capacity(geometry.tangents.len()),
    };
    for v in 0..n {
        let (mut p, mut nrm, mut tan) = morphed(geometry, inputs, weights, v);
        if let Some(joints) = joint_matrices.filter(|_| inputs.influence_sets > 0) {
            let skin = skin_matrix(inputs, joints, v);
            p = skin.transform_point3(p);
            nrm = skin.transform_vector3(nrm);
            tan = skin.transform_vector3(tan.truncate()).extend(tan.w);
        }
        out.positions.push(p.to_array());
        if v < geometry.normals.len() {
            out.normals.push(nrm.normalize_or_zero().to_array());
        }
        if v < geometry.tangents.len() {
            let t = tan.truncate().normalize_or_zero();
            out.tangents.push(t.extend(tan.w).to_array());
        }
    }
    if inputs.flat_normals {
        out.normals = crate::geometry::flat_normals(&out.positions);
    }
    out
}

/// Base attributes of vertex `v` plus the weighted morph deltas.
fn morphed(
    g: &PrimitiveGeometry,
    inputs: &DeformInputs,
    weights: &[f32],
    v: usize,
) -> (Vec3, Vec3, Vec4) {
    let mut p = Vec3::from(g.positions[v]);
    let mut n = g.normals.get(v).map_or(Vec3::ZERO, |n| Vec3::from(*n));
    let mut t = g.tangents.get(v).map_or(Vec4::ZERO, |t| Vec4::from(*t));
    for (target, &w) in inputs.targets.iter().zip(weights) {
        if w == 0.0 {
            continue;
        }
        if let Some(d) = target.positions.get(v) {
            p += w * Vec3::from(*d);
        }
        if let Some(d) = target.normals.get(v) {
            n += w * Vec3::from(*d);
        }
        if let Some(d) = target.tangents.get(v) {
            t += (w * Vec3::from(*d)).extend(0.0);
        }
    }
    (p, n, t)
}

/// Σ over every influence set of weight × joint matrix, for vertex `v`.
fn skin_matrix(inputs: &DeformInputs, joints: &[Mat4], v: usize) -> Mat4 {
    let mut m = Mat4::ZERO;
    let count = inputs.vertex_count as usize;
    for set in 0..inputs.influence_sets as usize {
        let j = inputs.joints[set * count + v];
        let w = inputs.weights[set * count + v];
        for k in 0..4 {
            if w[k] != 0.0 {
                if let Some(jm) = joints.get(j[k] as usize) {
                    m += *jm * w[k];
                }
            }
        }
    }
    m
}
