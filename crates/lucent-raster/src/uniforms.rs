//! The per-frame uniform block (`FrameBlock` in `shaders/common.glsl`, std140).

use std::mem::{offset_of, size_of};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use lucent_render::view::Camera;
use lucent_render::GltfSceneTable;

/// `FrameBlock.envKind` values.
pub(crate) mod env_kind {
    pub const SKY: u32 = 0;
    pub const UNIFORM: u32 = 1;
    pub const EQUIRECT: u32 = 2;
}

/// Mirror of `FrameBlock`. Padding is explicit so every byte is initialised.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniforms {
    pub scene: GltfSceneTable,
    pub view_proj: [f32; 16],
    pub inv_view_proj: [f32; 16],
    /// xyz: eye; w: 1 for orthographic cameras.
    pub camera_pos: [f32; 4],
    pub camera_forward: [f32; 4],
    pub env_constant: [f32; 4],
    pub sh: [[f32; 4]; 9],
    pub env_kind: u32,
    pub specular_max_lod: f32,
    /// Last mip of the opaque scene copy (transmission blur).
    pub scene_copy_max_lod: f32,
    pub _pad: u32,
}

const _: () = assert!(size_of::<FrameUniforms>() == 400);
const _: () = assert!(offset_of!(FrameUniforms, view_proj) == 64);
const _: () = assert!(offset_of!(FrameUniforms, camera_pos) == 192);
const _: () = assert!(offset_of!(FrameUniforms, sh) == 240);
const _: () = assert!(offset_of!(FrameUniforms, env_kind) == 384);

/// Camera matrices for an image of `width` x `height`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraMatrices {
    pub view_proj: Mat4,
    pub position: Vec3,
    pub forward: Vec3,
    pub orthographic: bool,
}

impl CameraMatrices {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let aspect = width as f32 / height.max(1) as f32;
        let view_proj = camera.projection_matrix(aspect) * camera.view();
        let forward = (-camera.world_from_camera.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
        Self {
            view_proj,
            position: camera.position(),
            forward,
            orthographic: matches!(
                camera.projection,
                lucent_render::view::Projection::Orthographic { .. }
            ),
        }
    }

    /// View depth of a world point (distance along the view axis).
    pub fn depth(&self, p: Vec3) -> f32 {
        (p - self.position).dot(self.forward)
    }
}
