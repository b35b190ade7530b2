//! The per-vertex data a deformation reads: morph-target deltas and joint influences,
//! decoded once per render primitive in the vertex order of its decoded geometry.

use crate::accessor;
use crate::error::{Result, SceneError};
use crate::geometry::{attribute, primitive_of, PrimitiveGeometry};
use crate::model::Model;

/// One morph target's deltas (each empty when the target does not move that attribute).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MorphTarget {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 3]>,
}

/// Deformation inputs of a render primitive, in the vertex order of its decoded geometry
/// ([`PrimitiveGeometry`]: vertices are unwelded where flat normals were generated).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeformInputs {
    pub vertex_count: u32,
    pub targets: Vec<MorphTarget>,
    /// Number of `JOINTS_n`/`WEIGHTS_n` pairs (0 when the primitive is not skinned).
    pub influence_sets: u32,
    /// `influence_sets × vertex_count` entries, set-major: set `s`, vertex `v` at
    /// `s * vertex_count + v`.
    pub joints: Vec<[u32; 4]>,
    /// Same layout as `joints`; weights as stored (normalized integers decoded).
    pub weights: Vec<[f32; 4]>,
    /// The normals were generated flat (triangle `k` is vertices `3k..3k+2`): a deformation
    /// recomputes them from the deformed triangle.
    pub flat_normals: bool,
}

impl DeformInputs {
    /// Decodes the inputs of primitive `primitive` of mesh `mesh` for `geometry`.
    pub fn decode(
        model: &Model,
        mesh: usize,
        primitive: usize,
        geometry: &PrimitiveGeometry,
    ) -> Result<DeformInputs> {
        let prim = primitive_of(&model.doc, mesh, primitive)?;
        let order = VertexOrder(&geometry.source_vertices);
        let vertex_count = geometry.positions.len();
        let bad = |problem: &str| SceneError::Primitive {
            mesh,
            primitive,
            problem: problem.into(),
        };
        let short = || bad("a morph target or JOINTS_n/WEIGHTS_n stream is shorter than POSITION");
        let read3 = |target: &std::collections::BTreeMap<
            String,
            crate::doc::Index<crate::doc::Accessor>,
        >,
                     semantic: &str|
         -> Result<Vec<[f32; 3]>> {
            match target.get(semantic) {
                None => Ok(Vec::new()),
                Some(a) => order
                    .gather(accessor::read_vecs::<3>(model, a.value())?, vertex_count)
                    .ok_or_else(short),
            }
        };
        let mut targets = Vec::with_capacity(prim.targets.len());
        for t in &prim.targets {
            targets.push(MorphTarget {
                positions: read3(t, "POSITION")?,
                // Flat normals are recomputed from the deformed positions instead.
                normals: if geometry.generated_normals {
                    Vec::new()
                } else {
                    read3(t, "NORMAL")?
                },
                tangents: read3(t, "TANGENT")?,
            });
        }
        let mut inputs = DeformInputs {
            vertex_count: vertex_count as u32,
            targets,
            flat_normals: geometry.generated_normals,
            ..Default::default()
        };
        for set in 0.. {
            let (Some(j), Some(w)) = (
                attribute(prim, &format!("JOINTS_{set}")),
                attribute(prim, &format!("WEIGHTS_{set}")),
            ) else {
                break;
            };
            let joints = accessor::read_u32(model, j)?;
            let joints: Vec<[u32; 4]> = joints
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            let weights = accessor::read_vecs::<4>(model, w)?;
            inputs
                .joints
                .extend(order.gather(joints, vertex_count).ok_or_else(short)?);
            inputs
                .weights
                .extend(order.gather(weights, vertex_count).ok_or_else(short)?);
            inputs.influence_sets += 1;
        }
        Ok(inputs)
    }
}

/// Maps file vertices to decoded vertices (identity unless the geometry was unwelded).
struct VertexOrder<'a>(&'a [u32]);

impl VertexOrder<'_> {
    /// The stream in decoded order, `None` when it has fewer entries than the file's
    /// vertices (the decoded count is `vertex_count`).
    fn gather<T: Copy>(&self, file: Vec<T>, vertex_count: usize) -> Option<Vec<T>> {
        if self.0.is_empty() {
            let mut file = file;
            return (file.len() >= vertex_count).then(|| {
                file.truncate(vertex_count);
                file
            });
        }
        self.0
            .iter()
            .map(|&v| file.get(v as usize).copied())
            .collect()
    }
}
