//! A node's local transform.

use glam::{Affine3A, DMat4, Mat4, Quat, Vec3};

use crate::doc::{self, number::f32s};

/// Translation, rotation (unit quaternion x, y, z, w) and scale of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trs {
    pub translation: [f32; 3],
    pub rotation: [f32; 4],
    pub scale: [f32; 3],
}

impl Default for Trs {
    fn default() -> Self {
        Trs {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 0.0, 1.0],
            scale: [1.0; 3],
        }
    }
}

impl Trs {
    pub fn to_affine(&self) -> Affine3A {
        let q = Quat::from_array(self.rotation);
        let q = if q.length_squared() > 0.0 {
            q.normalize()
        } else {
            Quat::IDENTITY
        };
        Affine3A::from_scale_rotation_translation(
            Vec3::from(self.scale),
            q,
            Vec3::from(self.translation),
        )
    }

    /// The node's TRS properties (defaults where absent; ignores `matrix`).
    pub fn of_node(node: &doc::Node) -> Trs {
        let d = Trs::default();
        Trs {
            translation: node.translation.map_or(d.translation, f32s),
            rotation: node.rotation.map_or(d.rotation, f32s),
            scale: node.scale.map_or(d.scale, f32s),
        }
    }
}

/// The node's local transform: `matrix` when given (its affine part), else T·R·S.
#[inline]
pub fn local_affine(node: &doc::Node) -> Affine3A {
    match &node.matrix {
        Some(m) => Affine3A::from_mat4(node_matrix(m)),
        None if node.translation.is_none() && node.rotation.is_none() && node.scale.is_none() => {
            Affine3A::IDENTITY
        }
        None => Trs::of_node(node).to_affine(),
    }
}

/// A node's `matrix` in single precision, as the renderers use it.
#[inline]
pub fn node_matrix(m: &[f64; 16]) -> Mat4 {
    DMat4::from_cols_array(m).as_mat4()
}
