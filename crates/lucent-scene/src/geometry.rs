//! Decoded vertex data of one primitive, as the GPU wants it: float attributes, u32 indices,
//! strips and fans turned into lists whose triangles are in spatial order
//! (`triangle_order`), and generated flat normals and MikkTSpace tangents where the file has
//! none. All of it is derived; none of it is written back to the file.

use crate::doc;

use crate::accessor;
use crate::error::{Result, SceneError};
use crate::model::Model;

/// What the index list describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    Points,
    Lines,
    Triangles,
}

/// Vertex and index data of a primitive. Attribute vectors are empty when absent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrimitiveGeometry {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 4]>,
    pub uv0: Vec<[f32; 2]>,
    pub uv1: Vec<[f32; 2]>,
    pub colors: Vec<[f32; 4]>,
    /// Points, line-list or triangle-list indices; always present (0..n for non-indexed).
    /// Triangles are in spatial order, not the file's (`triangle_order`), each with its
    /// corners in the file's order.
    pub indices: Vec<u32>,
    pub topology: Option<Topology>,
    /// NORMAL was missing: flat normals were generated (and the vertices unwelded for it).
    pub generated_normals: bool,
    /// TANGENT was missing on a primitive with a normal texture: MikkTSpace generated them.
    pub generated_tangents: bool,
    /// For unwelded geometry, the file vertex of each decoded vertex (empty: the same order).
    pub source_vertices: Vec<u32>,
}

impl PrimitiveGeometry {
    pub fn topology(&self) -> Topology {
        self.topology.unwrap_or(Topology::Triangles)
    }
}

fn mode(prim: &doc::Primitive) -> doc::Mode {
    prim.mode()
}

pub fn is_triangles(prim: &doc::Primitive) -> bool {
    use doc::Mode::*;
    matches!(mode(prim), Triangles | TriangleStrip | TriangleFan)
}

/// Primitive `primitive` of mesh `mesh`, or an error naming both.
pub fn primitive_of(doc: &doc::Root, mesh: usize, primitive: usize) -> Result<&doc::Primitive> {
    doc.meshes
        .get(mesh)
        .and_then(|m| m.primitives.get(primitive))
        .ok_or(SceneError::Primitive {
            mesh,
            primitive,
            problem: "does not exist".into(),
        })
}

/// The attribute accessor of a semantic, if the primitive has it.
pub fn attribute(prim: &doc::Primitive, semantic: &str) -> Option<usize> {
    prim.attributes.get(semantic).map(|a| a.value())
}

/// Whether the material of `prim` samples a normal texture while the primitive has no
/// TANGENT attribute, so tangents must be generated.
pub fn needs_tangents(doc: &doc::Root, prim: &doc::Primitive, material: Option<usize>) -> bool {
    is_triangles(prim)
        && attribute(prim, "TANGENT").is_none()
        && material
            .and_then(|m| doc.materials.get(m))
            .is_some_and(|m| m.normal_texture.is_some())
}

/// The UV set a material's normal texture reads.
fn normal_uv_set(doc: &doc::Root, material: Option<usize>) -> u32 {
    material
        .and_then(|m| doc.materials.get(m))
        .and_then(crate::extensions::normal_uv_set)
        .unwrap_or(0)
}

/// Decodes a primitive. `tangent_material` names the material whose normal texture decides
/// whether tangents are generated (and from which UV set).
pub fn decode(
    model: &Model,
    mesh: usize,
    primitive: usize,
    tangent_material: Option<usize>,
) -> Result<PrimitiveGeometry> {
    let doc = &model.doc;
    let prim = primitive_of(doc, mesh, primitive)?;
    let read3 = |s| {
        attribute(prim, s)
            .map(|a| accessor::read_vecs::<3>(model, a))
            .transpose()
    };
    let read2 = |s| {
        attribute(prim, s)
            .map(|a| accessor::read_vecs::<2>(model, a))
            .transpose()
    };
    let mut g = PrimitiveGeometry {
        positions: read3("POSITION")?.unwrap_or_default(),
        normals: read3("NORMAL")?.unwrap_or_default(),
        tangents: attribute(prim, "TANGENT")
            .map(|a| accessor::read_vecs::<4>(model, a))
            .transpose()?
            .unwrap_or_default(),
        uv0: read2("TEXCOORD_0")?.unwrap_or_default(),
        uv1: read2("TEXCOORD_1")?.unwrap_or_default(),
        colors: match attribute(prim, "COLOR_0") {
            None => Vec::new(),
            Some(a) => {
                let (flat, comps) = accessor::read_f32(model, a)?;
                match comps {
                    3 => flat
                        .chunks_exact(3)
                        .map(|c| [c[0], c[1], c[2], 1.0])
                        .collect(),
                    4 => flat
                        .chunks_exact(4)
                        .map(|c| [c[0], c[1], c[2], c[3]])
                        .collect(),
                    _ => Vec::new(),
                }
            }
        },
        ..Default::default()
    };
    let raw_indices = match prim.indices {
        Some(i) => accessor::read_u32(model, i.value())?,
        None => (0..g.positions.len() as u32).collect(),
    };
    let (topology, indices) = to_list(mode(prim), &raw_indices);
    g.topology = Some(topology);
    g.indices = indices;

    if topology == Topology::Triangles && g.normals.is_empty() && !g.positions.is_empty() {
        unweld(&mut g);
        g.normals = flat_normals(&g.positions);
        g.generated_normals = true;
    }
    if needs_tangents(doc, prim, tangent_material) && !g.positions.is_empty() {
        let uv_set = normal_uv_set(doc, tangent_material);
        let uvs = if uv_set == 1 {
            g.uv1.clone()
        } else {
            g.uv0.clone()
        };
        g.tangents = generate_tangents(&g.positions, &g.normals, &uvs, &g.indices);
        g.generated_tangents = true;
    }
    if topology == Topology::Triangles {
        // After tangent generation, so that generated tangents follow the file's order. The
        // acceleration structures are built from this order: see `triangle_order`.
        g.indices = crate::triangle_order::spatially_ordered(&g.positions, &g.indices);
    }
    Ok(g)
}

/// Converts strips, fans and loops into plain lists.
fn to_list(mode: doc::Mode, idx: &[u32]) -> (Topology, Vec<u32>) {
    use doc::Mode::*;
    match mode {
        Points => (Topology::Points, idx.to_vec()),
        Lines => (Topology::Lines, idx[..idx.len() / 2 * 2].to_vec()),
        LineStrip => (
            Topology::Lines,
            idx.windows(2).flat_map(|w| [w[0], w[1]]).collect(),
        ),
        LineLoop => {
            let mut out: Vec<u32> = idx.windows(2).flat_map(|w| [w[0], w[1]]).collect();
            if idx.len() > 2 {
                out.extend([idx[idx.len() - 1], idx[0]]);
            }
            (Topology::Lines, out)
        }
        Triangles => (Topology::Triangles, idx[..idx.len() / 3 * 3].to_vec()),
        TriangleStrip => {
            let mut out = Vec::with_capacity(idx.len().saturating_sub(2) * 3);
            for i in 0..idx.len().saturating_sub(2) {
                // Alternate the winding so every triangle keeps the strip's orientation.
                if i % 2 == 0 {
                    out.extend([idx[i], idx[i + 1], idx[i + 2]]);
                } else {
                    out.extend([idx[i + 1], idx[i], idx[i + 2]]);
                }
            }
            (Topology::Triangles, out)
        }
        TriangleFan => {
            let mut out = Vec::with_capacity(idx.len().saturating_sub(2) * 3);
            for i in 1..idx.len().saturating_sub(1) {
                out.extend([idx[i], idx[i + 1], idx[0]]);
            }
            (Topology::Triangles, out)
        }
    }
}

/// Gives every triangle corner its own vertex, so each face can carry its own normal.
fn unweld(g: &mut PrimitiveGeometry) {
    fn gather<T: Copy>(v: &[T], idx: &[u32]) -> Vec<T> {
        if v.is_empty() {
            Vec::new()
        } else {
            idx.iter().map(|&i| v[i as usize]).collect()
        }
    }
    g.positions = gather(&g.positions, &g.indices);
    g.tangents = gather(&g.tangents, &g.indices);
    g.uv0 = gather(&g.uv0, &g.indices);
    g.uv1 = gather(&g.uv1, &g.indices);
    g.colors = gather(&g.colors, &g.indices);
    g.source_vertices = std::mem::take(&mut g.indices);
    g.indices = (0..g.positions.len() as u32).collect();
}

/// One normal per triangle corner, from the (unwelded) triangles' positions.
pub(crate) fn flat_normals(positions: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let mut out = Vec::with_capacity(positions.len());
    for tri in positions.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(glam::Vec3::from);
        let n = (b - a).cross(c - a).normalize_or(glam::Vec3::Z);
        out.extend([n.to_array(); 3]);
    }
    out
}

struct MikkInput<'a> {
    positions: &'a [[f32; 3]],
    normals: &'a [[f32; 3]],
    uvs: &'a [[f32; 2]],
    indices: &'a [u32],
    tangents: Vec<[f32; 4]>,
}

impl MikkInput<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.indices[face * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for MikkInput<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals
            .get(self.vertex(face, vert))
            .copied()
            .unwrap_or([0.0, 0.0, 1.0])
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // glTF puts the UV origin at the image's top-left corner, MikkTSpace (like OpenGL)
        // at the bottom-left: flipping v makes MikkTSpace's bitangent point up the image,
        // which is glTF's +Y of tangent space (bitangent = cross(normal, tangent) * w).
        let [u, v] = self
            .uvs
            .get(self.vertex(face, vert))
            .copied()
            .unwrap_or([0.0, 0.0]);
        [u, 1.0 - v]
    }
    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        if let Some(ts) = tangent_space {
            let v = self.vertex(face, vert);
            self.tangents[v] = ts.tangent_encoded();
        }
    }
}

/// MikkTSpace tangents per vertex, in glTF's convention (bitangent = cross(normal,
/// tangent.xyz) * tangent.w points towards the top of the texture). Every tangent is a unit
/// vector orthogonal to its vertex normal: where MikkTSpace has none (no UVs, degenerate UVs
/// or faces), any such vector is used, so a written TANGENT attribute is always valid.
pub fn generate_tangents(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    uvs: &[[f32; 2]],
    indices: &[u32],
) -> Vec<[f32; 4]> {
    const UNSET: [f32; 4] = [0.0, 0.0, 0.0, 0.0];
    let mut input = MikkInput {
        positions,
        normals,
        uvs,
        indices,
        tangents: vec![UNSET; positions.len()],
    };
    if !uvs.is_empty() {
        // The error type has no variants: generation cannot fail.
        let _ = bevy_mikktspace::generate_tangents(&mut input);
    }
    let mut tangents = input.tangents;
    for (i, t) in tangents.iter_mut().enumerate() {
        *t = unit_tangent(*t, normals.get(i).copied());
    }
    tangents
}

/// `t` made orthogonal to the normal and of unit length, with w = ±1; a vector of no usable
/// direction (zero, along the normal, not finite) becomes any unit vector orthogonal to the
/// normal, with w = +1.
fn unit_tangent(t: [f32; 4], normal: Option<[f32; 3]>) -> [f32; 4] {
    let n = normal
        .map(glam::Vec3::from)
        .and_then(|n| n.try_normalize())
        .unwrap_or(glam::Vec3::Z);
    let w = if t[3] < 0.0 { -1.0 } else { 1.0 };
    let direction = glam::Vec3::new(t[0], t[1], t[2]).try_normalize();
    let orthogonal = direction.map(|d| d - n * n.dot(d));
    match orthogonal {
        // Shorter than this (of a unit vector), what is left is rounding noise.
        Some(o) if o.length() > 1e-3 => o.normalize().extend(w).to_array(),
        _ => n.any_orthonormal_vector().extend(1.0).to_array(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use doc::Mode;

    #[test]
    fn strips_and_fans_become_lists() {
        let (t, l) = to_list(Mode::TriangleStrip, &[0, 1, 2, 3, 4]);
        assert_eq!(t, Topology::Triangles);
        assert_eq!(l, vec![0, 1, 2, 2, 1, 3, 2, 3, 4]);
        let (_, l) = to_list(Mode::TriangleFan, &[0, 1, 2, 3]);
        assert_eq!(l, vec![1, 2, 0, 2, 3, 0]);
        let (t, l) = to_list(Mode::LineLoop, &[0, 1, 2]);
        assert_eq!(t, Topology::Lines);
        assert_eq!(l, vec![0, 1, 1, 2, 2, 0]);
        let (_, l) = to_list(Mode::LineStrip, &[5, 6, 7]);
        assert_eq!(l, vec![5, 6, 6, 7]);
    }

    #[test]
    fn tangents_follow_the_u_direction() {
        // A quad in the XY plane with U along +X and V down the image along -Y (glTF's UV
        // origin is the top-left corner): tangents must be +X, and the bitangent
        // cross(n, t) * w must be +Y, up the image, so w = +1.
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let normals = [[0.0, 0.0, 1.0]; 4];
        let uvs = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let t = generate_tangents(&positions, &normals, &uvs, &[0, 1, 2, 0, 2, 3]);
        for v in t {
            assert!(
                (v[0] - 1.0).abs() < 1e-5 && v[1].abs() < 1e-5 && v[2].abs() < 1e-5,
                "{v:?}"
            );
            assert_eq!(v[3], 1.0, "{v:?}: the bitangent points down the image");
        }
    }

    #[test]
    fn tangents_without_a_direction_become_unit_tangents_orthogonal_to_the_normal() {
        // MikkTSpace hands back (0, 0, 0, -1) on DamagedHelmet's vertex 2760 (degenerate
        // UVs); a tangent along the normal says as little. Both must become valid TANGENT
        // values, and a usable one keeps its direction and sign.
        let n = glam::Vec3::new(0.3, 0.2, 1.0).normalize();
        let along = n.extend(1.0).to_array();
        for t in [[0.0, 0.0, 0.0, -1.0], along, [f32::NAN, 0.0, 0.0, 1.0]] {
            let u = unit_tangent(t, Some(n.to_array()));
            let xyz = glam::Vec3::new(u[0], u[1], u[2]);
            assert!((xyz.length() - 1.0).abs() < 1e-5, "{t:?} -> {u:?}");
            assert!(xyz.dot(n).abs() < 1e-5, "{t:?} -> {u:?}");
            assert!(u[3] == 1.0 || u[3] == -1.0, "{t:?} -> {u:?}");
        }
        let kept = unit_tangent([2.0, 0.0, 0.0, -1.0], Some([0.0, 0.0, 1.0]));
        assert_eq!(kept, [1.0, 0.0, 0.0, -1.0]);
    }
}
