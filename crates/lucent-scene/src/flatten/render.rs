//! The flat, derived arrays: render nodes (one per node × primitive × GPU instance) and
//! deduplicated render primitives (one per distinct geometry, i.e. per BLAS).

use bytemuck::{Pod, Zeroable};
use glam::{Affine3A, Mat4, Vec3};

/// Marks an absent material or skin in a [`RenderNode`].
pub const NONE: u32 = u32::MAX;

/// An affine world matrix stored as its three basis columns and translation
/// (column-major 4×3), the compact form of a glTF node transform.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Affine {
    pub cols: [[f32; 3]; 4],
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        cols: [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
        ],
    };

    #[inline]
    pub fn from_affine3a(a: &Affine3A) -> Self {
        Affine {
            cols: [
                a.matrix3.x_axis.to_array(),
                a.matrix3.y_axis.to_array(),
                a.matrix3.z_axis.to_array(),
                a.translation.to_array(),
            ],
        }
    }

    #[inline]
    pub fn to_affine3a(&self) -> Affine3A {
        Affine3A::from_cols(
            Vec3::from(self.cols[0]).into(),
            Vec3::from(self.cols[1]).into(),
            Vec3::from(self.cols[2]).into(),
            Vec3::from(self.cols[3]).into(),
        )
    }

    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from(self.to_affine3a())
    }

    /// The 16 floats of the 4×4 matrix, column-major (glTF's order).
    pub fn to_cols_array(&self) -> [f32; 16] {
        self.to_mat4().to_cols_array()
    }

    /// The 3×4 row-major form of `VkTransformMatrixKHR`.
    pub fn to_rows_3x4(&self) -> [f32; 12] {
        let c = &self.cols;
        [
            c[0][0], c[1][0], c[2][0], c[3][0], //
            c[0][1], c[1][1], c[2][1], c[3][1], //
            c[0][2], c[1][2], c[2][2], c[3][2],
        ]
    }

    /// Determinant of the linear part: negative for mirroring transforms (flip facing).
    pub fn determinant(&self) -> f32 {
        self.to_affine3a().matrix3.determinant()
    }
}

/// One drawable: a primitive of a node's mesh (and one GPU instance of it) placed in the
/// world. Render node *i* is SSBO entry *i* and TLAS instance *i*.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct RenderNode {
    pub world: Affine,
    /// Index into `materials`, or [`NONE`] for the default material.
    pub material: u32,
    /// Index into the render primitives (and the BLAS array).
    pub render_prim: u32,
    /// The glTF node this came from.
    pub node: u32,
    /// The primitive's index within the node's mesh.
    pub primitive: u32,
    /// The `EXT_mesh_gpu_instancing` instance (0 without instancing).
    pub instance: u32,
    /// The node's skin, or [`NONE`].
    pub skin: u32,
    /// 1 when visible (`KHR_node_visibility`, inherited), else 0.
    pub visible: u32,
}

impl RenderNode {
    pub fn material(&self) -> Option<u32> {
        (self.material != NONE).then_some(self.material)
    }
    pub fn skin(&self) -> Option<u32> {
        (self.skin != NONE).then_some(self.skin)
    }
    pub fn is_visible(&self) -> bool {
        self.visible != 0
    }
}

/// What makes two primitives the same geometry: the same accessors for every attribute and
/// for indices, the same mode, and the same morph-target accessors.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PrimitiveKey {
    /// (semantic name, accessor) in the attribute map's canonical order.
    pub attributes: Vec<(String, u32)>,
    pub indices: Option<u32>,
    pub mode: u32,
    /// (semantic name, accessor) of each morph target.
    pub targets: Vec<Vec<(String, u32)>>,
}

/// A distinct geometry; its position in the list is its `renderPrimID` (= BLAS index).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderPrimitive {
    pub key: PrimitiveKey,
    /// The UV set of the generated tangents its geometry carries (`u32::MAX`: none); part of
    /// its identity, as two primitives of the same accessors may need different tangents.
    pub tangent_tag: u32,
    /// The first (mesh, primitive) that uses this geometry.
    pub mesh: u32,
    pub primitive: u32,
    /// Vertex count of the file's attributes.
    pub vertex_count: u32,
    /// Index count of the file's index accessor (0 when the primitive is not indexed).
    pub index_count: u32,
    /// Flat normals or tangents were generated for this geometry.
    pub generated_attributes: bool,
}

/// A `KHR_lights_punctual` light placed by a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightInstance {
    pub light: u32,
    pub node: u32,
    pub world: Affine,
    pub visible: bool,
}

/// A camera placed by a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraInstance {
    pub camera: u32,
    pub node: u32,
    pub world: Affine,
}

const _: () = assert!(std::mem::size_of::<RenderNode>() == 76);
