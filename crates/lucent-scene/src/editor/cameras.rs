//! Camera edits: a JSON merge patch into one camera definition.

use serde_json::Value;

use super::materials::merge_patch;
use super::{EditReport, Undo};
use crate::doc::{Camera, CameraType};
use crate::error::{Result, SceneError};
use crate::scene::Scene;

impl Scene {
    pub(super) fn edit_camera(
        &mut self,
        camera: usize,
        patch: &Value,
    ) -> Result<(EditReport, Undo)> {
        let cameras = &mut self.model.doc.cameras;
        let Some(old) = cameras.get(camera).cloned() else {
            return Err(SceneError::Edit(format!("camera {camera} does not exist")));
        };
        let invalid =
            |e: String| SceneError::Edit(format!("camera {camera}: invalid after the patch: {e}"));
        let mut value = serde_json::to_value(&old).map_err(|e| invalid(e.to_string()))?;
        merge_patch(&mut value, patch);
        let new: Camera = serde_json::from_value(value).map_err(|e| invalid(e.to_string()))?;
        if let Some(problem) = projection_problem(&new) {
            return Err(invalid(problem));
        }
        cameras[camera] = new;
        Ok((
            EditReport::default(),
            Undo::Camera {
                camera,
                old: Box::new(old),
            },
        ))
    }

    pub(super) fn revert_camera(&mut self, camera: usize, old: Camera) -> Result<()> {
        self.model.doc.cameras[camera] = old;
        Ok(())
    }
}

/// What makes a camera unusable for a view (glTF's rules for the projection it names).
fn projection_problem(c: &Camera) -> Option<String> {
    match (&c.type_, &c.perspective, &c.orthographic) {
        (CameraType::Perspective, Some(p), _) => {
            if !(p.yfov > 0.0 && p.yfov < std::f64::consts::PI) {
                return Some(format!("yfov {} is not in (0, π)", p.yfov));
            }
            if p.aspect_ratio.is_some_and(|a| a <= 0.0) {
                return Some(format!("aspectRatio {:?} is not > 0", p.aspect_ratio));
            }
            if p.znear <= 0.0 || p.zfar.is_some_and(|far| far <= p.znear) {
                return Some(format!(
                    "znear {} and zfar {:?} are not 0 < znear < zfar",
                    p.znear, p.zfar
                ));
            }
            None
        }
        (CameraType::Orthographic, _, Some(o)) => {
            if o.xmag == 0.0 || o.ymag == 0.0 || o.znear < 0.0 || o.zfar <= o.znear {
                return Some("xmag and ymag must not be 0, and 0 <= znear < zfar".into());
            }
            None
        }
        (t, _, _) => Some(format!("a {t:?} camera without its projection")),
    }
}
