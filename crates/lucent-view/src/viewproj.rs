//! The viewport's projection in window coordinates: world points to logical pixels and
//! pixels back to view rays, for the gizmo (the renderers use the same camera matrices).

use egui::Pos2;
use glam::{Mat4, Vec3, Vec4};

use crate::camera::OrbitCamera;

/// World ↔ window (logical pixels) for one frame's camera and viewport rectangle.
pub(crate) struct ViewProj {
    pub rect: egui::Rect,
    pub eye: Vec3,
    clip_from_world: Mat4,
    world_from_clip: Mat4,
}

impl ViewProj {
    pub fn new(camera: &OrbitCamera, rect: egui::Rect) -> ViewProj {
        let cam = camera.camera();
        let aspect = rect.width().max(1.0) / rect.height().max(1.0);
        let clip_from_world = cam.projection_matrix(aspect) * cam.view();
        ViewProj {
            rect,
            eye: cam.position(),
            clip_from_world,
            world_from_clip: clip_from_world.inverse(),
        }
    }

    /// Where `p` appears; None behind the eye.
    pub fn project(&self, p: Vec3) -> Option<Pos2> {
        let clip = self.clip_from_world * p.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(egui::pos2(
            self.rect.min.x + (ndc.x * 0.5 + 0.5) * self.rect.width(),
            self.rect.min.y + (ndc.y * 0.5 + 0.5) * self.rect.height(),
        ))
    }

    /// The view ray through window point `p`: origin and unit direction.
    pub fn ray(&self, p: Pos2) -> Option<(Vec3, Vec3)> {
        let x = (p.x - self.rect.min.x) / self.rect.width().max(1.0) * 2.0 - 1.0;
        let y = (p.y - self.rect.min.y) / self.rect.height().max(1.0) * 2.0 - 1.0;
        let unproject = |z: f32| {
            let w = self.world_from_clip * Vec4::new(x, y, z, 1.0);
            (w.w.abs() > 1e-12).then(|| w.truncate() / w.w)
        };
        let (near, far) = (unproject(0.0)?, unproject(0.5)?);
        let dir = (far - near).try_normalize()?;
        Some((near, dir))
    }
}
