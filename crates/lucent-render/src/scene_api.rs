//! TEMPORARY stand-in for `lucent_scene::deform` until it lands on main (same names and
//! signatures; no deformations). Deleted by the merge.
#![allow(dead_code, missing_docs)]

use lucent_scene::{DirtyFlags, DirtySet, Scene};

pub struct Deformation {
    pub render_prim: u32,
    pub skin: u32,
    pub weights: Vec<f32>,
    pub render_nodes: Vec<u32>,
}
pub struct MorphTarget {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 3]>,
}
pub struct DeformInputs {
    pub vertex_count: u32,
    pub targets: Vec<MorphTarget>,
    pub influence_sets: u32,
    pub joints: Vec<[u32; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub flat_normals: bool,
}
pub struct DeformedVertices {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 4]>,
}
pub fn deform_reference(
    _geometry: &lucent_scene::geometry::PrimitiveGeometry,
    _inputs: &DeformInputs,
    _weights: &[f32],
    _joint_matrices: Option<&[glam::Mat4]>,
) -> DeformedVertices {
    DeformedVertices {
        positions: Vec::new(),
        normals: Vec::new(),
        tangents: Vec::new(),
    }
}
pub trait SceneDeform {
    fn deformations(&self) -> &[Deformation];
    fn deformation_of(&self, render_node: u32) -> Option<u32>;
    fn joint_matrices(&self, skin: u32) -> &[glam::Mat4];
    fn deform_inputs(&self, render_prim: u32) -> lucent_scene::Result<DeformInputs>;
}
impl SceneDeform for Scene {
    fn deformations(&self) -> &[Deformation] {
        &[]
    }
    fn deformation_of(&self, _render_node: u32) -> Option<u32> {
        None
    }
    fn joint_matrices(&self, _skin: u32) -> &[glam::Mat4] {
        &[]
    }
    fn deform_inputs(&self, _render_prim: u32) -> lucent_scene::Result<DeformInputs> {
        Ok(DeformInputs {
            vertex_count: 0,
            targets: Vec::new(),
            influence_sets: 0,
            joints: Vec::new(),
            weights: Vec::new(),
            flat_normals: false,
        })
    }
}
static EMPTY: std::sync::OnceLock<DirtySet> = std::sync::OnceLock::new();
pub fn dirty_deformed(_d: &DirtyFlags) -> &DirtySet {
    EMPTY.get_or_init(DirtySet::default)
}
pub fn dirty_deformations(_d: &DirtyFlags) -> bool {
    false
}
