//! What both renderers share: the camera, the environment, and the frame they produce.
//! Conventions: right-handed world, a camera looks down its local −Z with +Y up (glTF's
//! convention); Vulkan clip space (y down, depth 0..1).

use glam::{Mat4, Vec3};
use lucent_scene::{doc, Scene};

/// How a camera projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians; `zfar: None` is an infinite far plane.
    Perspective {
        /// Vertical field of view, radians.
        yfov: f32,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance (`None`: infinite).
        zfar: Option<f32>,
    },
    /// Half extents of the view volume.
    Orthographic {
        /// Horizontal half extent.
        xmag: f32,
        /// Vertical half extent.
        ymag: f32,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance.
        zfar: f32,
    },
}

/// A camera placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Camera-to-world transform (no scale expected).
    pub world_from_camera: Mat4,
    /// How it projects.
    pub projection: Projection,
}

impl Camera {
    /// World-to-camera (view) matrix.
    pub fn view(&self) -> Mat4 {
        self.world_from_camera.inverse()
    }

    /// The camera's position in the world.
    pub fn position(&self) -> Vec3 {
        self.world_from_camera.w_axis.truncate()
    }

    /// Camera-to-clip matrix for Vulkan (y down, depth 0..1) at an image aspect (w / h).
    pub fn projection_matrix(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { yfov, znear, zfar } => {
                let f = 1.0 / (yfov * 0.5).tan();
                // Depth maps −znear → 0 and −zfar → 1 (an infinite far plane in the limit).
                let (a, b) = match zfar {
                    Some(zfar) => (zfar / (znear - zfar), znear * zfar / (znear - zfar)),
                    None => (-1.0, -znear),
                };
                Mat4::from_cols_array(&[
                    f / aspect,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -f,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    a,
                    -1.0,
                    0.0,
                    0.0,
                    b,
                    0.0,
                ])
            }
            Projection::Orthographic {
                xmag,
                ymag,
                znear,
                zfar,
            } => {
                // Keep the image undistorted: widen whichever extent the aspect asks for.
                let (x, y) = if xmag / ymag > aspect {
                    (xmag, xmag / aspect)
                } else {
                    (ymag * aspect, ymag)
                };
                let d = zfar - znear;
                Mat4::from_cols_array(&[
                    1.0 / x,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -1.0 / y,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    -1.0 / d,
                    0.0,
                    0.0,
                    0.0,
                    -znear / d,
                    1.0,
                ])
            }
        }
    }

    /// A perspective camera at `eye` looking at `target`.
    pub fn look_at(eye: Vec3, target: Vec3, yfov: f32, znear: f32, zfar: Option<f32>) -> Camera {
        let forward = (target - eye).normalize_or(Vec3::NEG_Z);
        let up = if forward.cross(Vec3::Y).length_squared() < 1e-8 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let world_from_camera = Mat4::from_cols(
            right.extend(0.0),
            up.extend(0.0),
            (-forward).extend(0.0),
            eye.extend(1.0),
        );
        Camera {
            world_from_camera,
            projection: Projection::Perspective { yfov, znear, zfar },
        }
    }

    /// The scene's camera number `index` (in node order of the flattened scene).
    pub fn from_scene(scene: &Scene, index: usize) -> Option<Camera> {
        let placed = scene.cameras().get(index)?;
        let def = scene.render_doc().cameras.get(placed.camera as usize)?;
        let world = placed.world.to_mat4();
        // Remove scale so the view is a rigid transform.
        let (_, rotation, translation) = world.to_scale_rotation_translation();
        let world_from_camera = Mat4::from_rotation_translation(rotation, translation);
        let projection = match (&def.type_, &def.perspective, &def.orthographic) {
            (doc::CameraType::Orthographic, _, Some(o)) => Projection::Orthographic {
                xmag: (o.xmag.abs() as f32).max(1e-6),
                ymag: (o.ymag.abs() as f32).max(1e-6),
                znear: o.znear as f32,
                zfar: o.zfar as f32,
            },
            (_, Some(p), _) => Projection::Perspective {
                yfov: p.yfov as f32,
                znear: (p.znear as f32).max(1e-6),
                zfar: p.zfar.map(|z| z as f32),
            },
            _ => return None,
        };
        Some(Camera {
            world_from_camera,
            projection,
        })
    }

    /// A default camera that frames the scene's visible bounds from the front-right,
    /// slightly above, with a 45° vertical field of view.
    pub fn framing(scene: &Scene, aspect: f32) -> Camera {
        let (lo, hi) = scene
            .world_bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        let yfov = 45f32.to_radians();
        let fov = if aspect < 1.0 {
            2.0 * ((yfov * 0.5).tan() * aspect).atan()
        } else {
            yfov
        };
        let distance = radius / (fov * 0.5).sin() * 1.05;
        let direction = Vec3::new(0.55, 0.35, 1.0).normalize();
        let eye = centre + direction * distance;
        Camera::look_at(
            eye,
            centre,
            yfov,
            (distance - radius).max(distance * 1e-3) * 0.5,
            Some(distance + radius * 2.0),
        )
    }
}

/// The environment both renderers light with and show behind the scene.
#[derive(Debug, Clone, PartialEq)]
pub enum Environment {
    /// The procedural sky of `shaders/sky.glsl`.
    Sky,
    /// The same radiance from every direction (the furnace test uses white).
    Uniform([f32; 3]),
    /// An equirectangular radiance image (+Y up; u = 0.5 looks down −Z), linear RGB.
    Equirect {
        /// Image width in texels.
        width: u32,
        /// Image height in texels.
        height: u32,
        /// Row-major linear RGBA texels from the top (+Y) row.
        texels: Vec<[f32; 4]>,
    },
}

/// Render-node id of a pixel that hit nothing: the scene's one "no index" sentinel.
pub const NO_HIT: u32 = lucent_scene::NONE;

/// What a renderer produces: linear radiance plus the AOVs, row-major from the top-left.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear scene-referred radiance (before exposure and tone mapping); alpha = coverage.
    pub color: Vec<[f32; 4]>,
    /// Render-node index of the surface seen (`NO_HIT` where the ray missed).
    pub id: Vec<u32>,
    /// Material index (`NO_HIT` on a miss; the default material is `u32::MAX - 1`).
    pub material: Vec<u32>,
    /// Render-primitive index (`NO_HIT` on a miss).
    pub primitive: Vec<u32>,
    /// World-space shading normal (zero on a miss).
    pub normal: Vec<[f32; 3]>,
    /// Base colour × vertex colour × texture (zero on a miss).
    pub albedo: Vec<[f32; 3]>,
    /// Distance from the camera along its view axis (+∞ on a miss).
    pub depth: Vec<f32>,
}

/// The default material's id in `Frame::material` (a hit, so not [`NO_HIT`]: the value just
/// below it).
pub const DEFAULT_MATERIAL_ID: u32 = NO_HIT - 1;

/// GLSL of the procedural sky, shared by both renderers (`vec3 lucent_sky(vec3 dir)`).
pub const SKY_GLSL: &str = include_str!("../shaders/sky.glsl");

#[cfg(test)]
mod tests {
    use super::*;

    fn ndc(m: Mat4, p: Vec3) -> Vec3 {
        let c = m * p.extend(1.0);
        c.truncate() / c.w
    }

    #[test]
    fn projections_map_near_to_0_far_to_1_and_up_to_negative_y() {
        let cam = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, 1.0, 0.5, Some(10.0));
        let p = cam.projection_matrix(2.0) * cam.view();
        assert!((ndc(p, Vec3::new(0.0, 0.0, -0.5)).z).abs() < 1e-6);
        assert!((ndc(p, Vec3::new(0.0, 0.0, -10.0)).z - 1.0).abs() < 1e-5);
        assert!(
            ndc(p, Vec3::new(0.0, 1.0, -3.0)).y < 0.0,
            "Vulkan clip space has y down"
        );
        assert!(ndc(p, Vec3::new(1.0, 0.0, -3.0)).x > 0.0);
        let ortho = Camera {
            projection: Projection::Orthographic {
                xmag: 2.0,
                ymag: 1.0,
                znear: 0.0,
                zfar: 4.0,
            },
            ..cam
        };
        let o = ortho.projection_matrix(2.0) * ortho.view();
        assert_eq!(ndc(o, Vec3::new(2.0, 1.0, -4.0)), Vec3::new(1.0, -1.0, 1.0));
    }
}
