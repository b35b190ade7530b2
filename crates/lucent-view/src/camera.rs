//! The viewport's orbit camera: orbit around a target, pan, zoom, frame a box, and fly (look
//! around from the eye, move along the view's axes).

use glam::Vec3;
use lucent_render::view::Camera;

/// An orbit camera (yaw and pitch around `target` at `distance`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point orbited around.
    pub target: Vec3,
    /// Distance from the target.
    pub distance: f32,
    /// Rotation about +Y, radians (0: looking down −Z from +Z).
    pub yaw: f32,
    /// Elevation, radians (positive: above the target).
    pub pitch: f32,
    /// Vertical field of view, radians.
    pub yfov: f32,
}

impl OrbitCamera {
    /// Frames the box `lo..hi` from the front-right, slightly above (as headless framing does).
    pub fn framing(lo: Vec3, hi: Vec3) -> OrbitCamera {
        let mut c = OrbitCamera {
            target: Vec3::ZERO,
            distance: 1.0,
            yaw: 0.55f32.atan2(1.0),
            pitch: (0.35 / Vec3::new(0.55, 0.35, 1.0).length()).asin(),
            yfov: 45f32.to_radians(),
        };
        c.frame(lo, hi);
        c
    }

    /// Looks through a scene camera placed by `world` (glTF cameras look down their local
    /// −Z) with its vertical field of view, orbiting about the point `distance` ahead. The
    /// orbit camera keeps +Y up, so a rolled camera loses its roll.
    pub fn through(world: &glam::Affine3A, yfov: f32, distance: f32) -> OrbitCamera {
        let eye = Vec3::from(world.translation);
        let forward = world
            .transform_vector3(-Vec3::Z)
            .try_normalize()
            .unwrap_or(-Vec3::Z);
        let back = -forward;
        let distance = distance.max(1e-3);
        OrbitCamera {
            target: eye + forward * distance,
            distance,
            yaw: back.x.atan2(back.z),
            pitch: back.y.clamp(-1.0, 1.0).asin(),
            yfov,
        }
    }

    /// Keeps the direction, moves so the box fills the view.
    pub fn frame(&mut self, lo: Vec3, hi: Vec3) {
        let radius = ((hi - lo).length() * 0.5).max(1e-3);
        self.target = (lo + hi) * 0.5;
        self.distance = radius / (self.yfov * 0.5).sin() * 1.05;
    }

    /// Unit vector from the target to the eye.
    pub fn direction(&self) -> Vec3 {
        Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        )
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.target + self.direction() * self.distance
    }

    /// Orbits by a pointer drag of `dx`, `dy` pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.01;
        self.pitch = (self.pitch + dy * 0.01).clamp(-1.55, 1.55);
    }

    /// Looks around by a pointer drag of `dx`, `dy` pixels: turns the view about the eye,
    /// which stays where it is (the target moves).
    pub fn look(&mut self, dx: f32, dy: f32) {
        let eye = self.eye();
        self.orbit(dx * 0.5, dy * 0.5);
        self.target = eye - self.direction() * self.distance;
    }

    /// The view's right, up and forward axes (world space).
    pub fn axes(&self) -> [Vec3; 3] {
        let forward = -self.direction();
        let right = forward.cross(Vec3::Y).normalize_or_zero();
        [right, right.cross(forward), forward]
    }

    /// Flies by `steps` along the view's right, up and forward axes, a step being the
    /// distance to the target: eye and target move together.
    pub fn fly(&mut self, steps: Vec3) {
        let [right, up, forward] = self.axes();
        self.target += (right * steps.x + up * steps.y + forward * steps.z) * self.distance;
    }

    /// Pans by a pointer drag of `dx`, `dy` pixels in a view `height` pixels tall.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let [right, up, _] = self.axes();
        let scale = 2.0 * self.distance * (self.yfov * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * scale;
    }

    /// Zooms by scroll `steps` (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(1e-4, 1e7);
    }

    /// The renderers' camera.
    pub fn camera(&self) -> Camera {
        Camera::look_at(
            self.eye(),
            self.target,
            self.yfov,
            self.distance * 0.01,
            Some(self.distance * 100.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looking_through_a_scene_camera_puts_the_eye_at_its_node_facing_its_minus_z() {
        let world = glam::Affine3A::from_rotation_translation(
            glam::Quat::from_rotation_y(0.7) * glam::Quat::from_rotation_x(-0.3),
            Vec3::new(1.0, 2.0, 3.0),
        );
        let c = OrbitCamera::through(&world, 0.6, 5.0);
        assert!(
            c.eye().abs_diff_eq(Vec3::new(1.0, 2.0, 3.0), 1e-4),
            "{}",
            c.eye()
        );
        let forward = world.transform_vector3(-Vec3::Z);
        assert!((c.target - c.eye()).normalize().abs_diff_eq(forward, 1e-4));
        assert_eq!(c.yfov, 0.6);
    }

    #[test]
    fn looking_keeps_the_eye_and_flying_moves_eye_and_target_along_the_view() {
        let mut c = OrbitCamera::framing(Vec3::splat(-1.0), Vec3::splat(1.0));
        let (eye, [right, up, forward]) = (c.eye(), c.axes());
        c.look(40.0, -25.0);
        assert!(
            c.eye().abs_diff_eq(eye, 1e-4),
            "{} moved from {eye}",
            c.eye()
        );
        // Dragging right and up turns the view right and up.
        let turned = c.axes()[2] - forward;
        assert!(
            turned.dot(right) > 0.0 && turned.dot(up) > 0.0,
            "turned by {turned}"
        );
        let [right, up, forward] = c.axes();
        assert!((right.dot(up).abs() + right.dot(forward).abs() + up.dot(forward).abs()) < 1e-5);
        let (eye, target) = (c.eye(), c.target);
        c.fly(Vec3::new(0.0, 0.0, 0.25));
        let moved = c.eye() - eye;
        assert!(
            moved.abs_diff_eq(forward * 0.25 * c.distance, 1e-4),
            "{moved}"
        );
        assert!((c.target - target).abs_diff_eq(moved, 1e-5));
        c.fly(Vec3::new(0.5, 0.0, 0.0));
        assert!((c.eye() - eye - moved).abs_diff_eq(right * 0.5 * c.distance, 1e-4));
    }

    #[test]
    fn framing_centres_the_box_and_zoom_moves_closer() {
        let mut c = OrbitCamera::framing(Vec3::splat(-1.0), Vec3::splat(1.0));
        assert!(c.target.abs_diff_eq(Vec3::ZERO, 1e-6));
        let d = c.distance;
        assert!((c.eye().length() - d).abs() < 1e-4);
        c.zoom(1.0);
        assert!(c.distance < d);
        c.pan(10.0, 0.0, 100.0);
        assert!(c.target.length() > 0.0);
        let before = c.direction();
        c.orbit(20.0, 0.0);
        assert!(!c.direction().abs_diff_eq(before, 1e-3));
    }
}
