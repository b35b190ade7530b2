//! The transform gizmo: three axis handles at the selected node's origin (world or local
//! axes). Dragging a handle translates along it, scales along it, or rotates about it; each
//! frame of the drag is one `SetTrs` edit that replaces the drag's previous one
//! (`Document::pending_live`), so the drag is a single undo step.

use egui::{Color32, Pos2, Stroke};
use glam::{Affine3A, Quat, Vec3};
use lucent_scene::editor::Edit;
use lucent_scene::flatten::Trs;

use crate::editor::Document;
use crate::viewproj::ViewProj;

/// A handle's length as a fraction of the distance from the eye to the node's origin, so the
/// gizmo keeps its size on screen whatever the zoom.
pub const GIZMO_SIZE: f32 = 0.2;
/// The part of a handle near the origin that does not grab (the axes meet there).
pub const GIZMO_DEAD: f32 = 0.2;
/// How close (logical pixels) the pointer must be to a handle to grab it.
const GRAB_RADIUS: f32 = 8.0;
/// Snapping steps: world units, degrees, scale factor.
const SNAP_MOVE: f32 = 0.1;
const SNAP_DEGREES: f32 = 15.0;
const SNAP_SCALE: f32 = 0.1;
/// Rotation per logical pixel of pointer motion across a handle.
const DEGREES_PER_PIXEL: f32 = 0.5;

/// What a drag does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GizmoMode {
    Translate,
    Rotate,
    Scale,
}

/// Which axes the handles follow (scaling always works along the node's own axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GizmoSpace {
    World,
    Local,
}

/// The gizmo's settings and the drag in progress.
pub(crate) struct Gizmo {
    pub mode: GizmoMode,
    pub space: GizmoSpace,
    pub snap: bool,
    /// The handle under the pointer (highlighted).
    hovered: Option<usize>,
    drag: Option<Drag>,
    drags: u64,
}

/// A drag from its start.
struct Drag {
    node: usize,
    axis: usize,
    dir: Vec3,
    origin: Vec3,
    /// Where on the axis line the handle was grabbed.
    grab: f32,
    press: Pos2,
    start: Trs,
    parent_inv: Affine3A,
    key: u64,
}

/// The handles of one frame: origin, unit axes, length.
struct Handles {
    origin: Vec3,
    axes: [Vec3; 3],
    length: f32,
}

const COLOURS: [Color32; 3] = [
    Color32::from_rgb(230, 60, 60),
    Color32::from_rgb(60, 200, 60),
    Color32::from_rgb(70, 110, 240),
];

impl Gizmo {
    pub fn new() -> Gizmo {
        Gizmo {
            mode: GizmoMode::Translate,
            space: GizmoSpace::World,
            snap: false,
            hovered: None,
            drag: None,
            drags: 0,
        }
    }

    /// Whether a drag is in progress (the camera leaves the pointer alone).
    pub fn dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Whether the pointer is over a handle (a click there does not pick).
    pub fn hovered(&self) -> bool {
        self.hovered.is_some()
    }

    /// Handles the pointer over the viewport (`resp`) and draws the gizmo for the selection.
    pub fn ui(&mut self, ui: &egui::Ui, resp: &egui::Response, vp: &ViewProj, doc: &mut Document) {
        let Some(node) = doc.selection else {
            self.drag = None;
            self.hovered = None;
            return;
        };
        let Some(h) = self.handles(doc, node, vp) else {
            self.hovered = None;
            return;
        };
        let pointer = ui.input(|i| i.pointer.latest_pos());
        self.hovered = pointer.and_then(|p| h.hit(vp, p));
        if resp.drag_started_by(egui::PointerButton::Primary) && self.drag.is_none() {
            let press = ui.input(|i| i.pointer.press_origin());
            if let Some((p, axis)) = press.and_then(|p| h.hit(vp, p).map(|a| (p, a))) {
                self.drag = self.begin(doc, node, &h, axis, vp, p);
            }
        }
        if let (Some(d), Some(p)) = (&self.drag, pointer) {
            if d.node != node {
                self.drag = None;
            } else if let Some(edit) = self.drag_edit(d, vp, p) {
                doc.pending_live = Some((d.key, edit));
            }
        }
        if resp.drag_stopped() || !ui.input(|i| i.pointer.primary_down()) {
            self.drag = None;
        }
        self.draw(ui, vp, &h);
    }

    fn handles(&self, doc: &Document, node: usize, vp: &ViewProj) -> Option<Handles> {
        let world = doc.scene.node_world(node)?;
        let origin = Vec3::from(world.translation);
        let axes = match self.space {
            GizmoSpace::World => [Vec3::X, Vec3::Y, Vec3::Z],
            GizmoSpace::Local => local_axes(&world),
        };
        let length = GIZMO_SIZE * (vp.eye - origin).length();
        (length > 0.0).then_some(Handles {
            origin,
            axes,
            length,
        })
    }

    fn begin(
        &mut self,
        doc: &Document,
        node: usize,
        h: &Handles,
        axis: usize,
        vp: &ViewProj,
        press: Pos2,
    ) -> Option<Drag> {
        let dir = h.axes[axis];
        let grab = axis_param(h.origin, dir, vp, press)?;
        let start = doc.trs(node)?;
        let parent_inv = doc
            .scene
            .node_parent(node)
            .and_then(|p| doc.scene.node_world(p))
            .unwrap_or(Affine3A::IDENTITY)
            .inverse();
        self.drags += 1;
        Some(Drag {
            node,
            axis,
            dir,
            origin: h.origin,
            grab,
            press,
            start,
            parent_inv,
            key: self.drags,
        })
    }

    /// The edit that puts the node where the pointer has dragged the handle.
    fn drag_edit(&self, d: &Drag, vp: &ViewProj, pointer: Pos2) -> Option<Edit> {
        let mut trs = d.start;
        match self.mode {
            GizmoMode::Translate => {
                let t = axis_param(d.origin, d.dir, vp, pointer)?;
                let moved = self.snapped(t - d.grab, SNAP_MOVE);
                let local = d.parent_inv.transform_vector3(d.dir * moved);
                trs.translation = (Vec3::from(d.start.translation) + local).to_array();
            }
            GizmoMode::Scale => {
                let t = axis_param(d.origin, d.dir, vp, pointer)?;
                let factor = self.snapped(t / d.grab, SNAP_SCALE);
                trs.scale[d.axis] = d.start.scale[d.axis] * factor;
            }
            GizmoMode::Rotate => {
                let degrees = self.snapped(self.across(d, vp, pointer), SNAP_DEGREES);
                let axis = d.parent_inv.transform_vector3(d.dir).normalize_or_zero();
                if axis == Vec3::ZERO {
                    return None;
                }
                let q = Quat::from_axis_angle(axis, degrees.to_radians());
                trs.rotation = (q * Quat::from_array(d.start.rotation))
                    .normalize()
                    .to_array();
            }
        }
        Some(Edit::SetTrs {
            node: d.node,
            translation: (self.mode == GizmoMode::Translate).then_some(trs.translation),
            rotation: (self.mode == GizmoMode::Rotate).then_some(trs.rotation),
            scale: (self.mode == GizmoMode::Scale).then_some(trs.scale),
        })
    }

    /// Degrees of rotation for the pointer's motion across the handle's screen direction.
    fn across(&self, d: &Drag, vp: &ViewProj, pointer: Pos2) -> f32 {
        let (Some(a), Some(b)) = (vp.project(d.origin), vp.project(d.origin + d.dir)) else {
            return 0.0;
        };
        let along = (b - a).normalized();
        let perp = egui::vec2(-along.y, along.x);
        (pointer - d.press).dot(perp) * DEGREES_PER_PIXEL
    }

    fn snapped(&self, v: f32, step: f32) -> f32 {
        if self.snap {
            (v / step).round() * step
        } else {
            v
        }
    }

    fn draw(&self, ui: &egui::Ui, vp: &ViewProj, h: &Handles) {
        let painter = ui.painter_at(vp.rect);
        let active = self.drag.as_ref().map(|d| d.axis).or(self.hovered);
        for (axis, dir) in h.axes.iter().enumerate() {
            let (Some(a), Some(b)) = (vp.project(h.origin), vp.project(h.origin + *dir * h.length))
            else {
                continue;
            };
            let colour = if active == Some(axis) {
                Color32::from_rgb(255, 220, 60)
            } else {
                COLOURS[axis]
            };
            painter.line_segment([a, b], Stroke::new(3.0, colour));
            match self.mode {
                GizmoMode::Translate => {
                    painter.circle_filled(b, 5.0, colour);
                }
                GizmoMode::Scale => {
                    let r = egui::Rect::from_center_size(b, egui::vec2(9.0, 9.0));
                    painter.rect_filled(r, 0.0, colour);
                }
                GizmoMode::Rotate => {
                    painter.circle_stroke(b, 6.0, Stroke::new(2.0, colour));
                }
            }
        }
    }
}

impl Handles {
    /// The handle whose grabbing part passes within reach of `p`.
    fn hit(&self, vp: &ViewProj, p: Pos2) -> Option<usize> {
        let mut best = None;
        for (axis, dir) in self.axes.iter().enumerate() {
            let from = self.origin + *dir * (self.length * GIZMO_DEAD);
            let to = self.origin + *dir * self.length;
            let (Some(a), Some(b)) = (vp.project(from), vp.project(to)) else {
                continue;
            };
            let d = segment_distance(p, a, b);
            if d <= GRAB_RADIUS && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((axis, d));
            }
        }
        best.map(|(a, _)| a)
    }
}

/// The parameter on the line `origin + dir·t` closest to the view ray through `p`. None when
/// the line runs along the ray (no point is closest).
fn axis_param(origin: Vec3, dir: Vec3, vp: &ViewProj, p: Pos2) -> Option<f32> {
    let (r0, rd) = vp.ray(p)?;
    let w = origin - r0;
    let (a, b, c) = (dir.dot(dir), dir.dot(rd), rd.dot(rd));
    let (d, e) = (dir.dot(w), rd.dot(w));
    let denom = a * c - b * b;
    (denom.abs() > 1e-6 * a * c).then(|| (b * e - c * d) / denom)
}

fn segment_distance(p: Pos2, a: Pos2, b: Pos2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_sq().max(1e-6)).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// The node's own axes in world space (world axes where its matrix has collapsed one).
fn local_axes(world: &Affine3A) -> [Vec3; 3] {
    let m = world.matrix3;
    let cols = [
        Vec3::from(m.x_axis),
        Vec3::from(m.y_axis),
        Vec3::from(m.z_axis),
    ];
    let fallback = [Vec3::X, Vec3::Y, Vec3::Z];
    std::array::from_fn(|i| cols[i].try_normalize().unwrap_or(fallback[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axis_point_under_a_projected_point_is_that_point() {
        let cam = crate::camera::OrbitCamera::framing(Vec3::splat(-1.0), Vec3::splat(1.0));
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(300.0, 200.0));
        let vp = ViewProj::new(&cam, rect);
        let origin = Vec3::new(0.2, -0.1, 0.3);
        for t in [-0.7f32, 0.0, 0.4, 1.3] {
            let p = vp.project(origin + Vec3::X * t).expect("in front");
            let back = axis_param(origin, Vec3::X, &vp, p).expect("not along the ray");
            assert!((back - t).abs() < 1e-3, "{t} came back as {back}");
        }
    }

    #[test]
    fn a_handle_is_grabbed_beyond_its_dead_zone_only() {
        let cam = crate::camera::OrbitCamera::framing(Vec3::splat(-1.0), Vec3::splat(1.0));
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(400.0, 300.0));
        let vp = ViewProj::new(&cam, rect);
        let h = Handles {
            origin: Vec3::ZERO,
            axes: [Vec3::X, Vec3::Y, Vec3::Z],
            length: 1.0,
        };
        let tip = vp.project(Vec3::X * 0.9).expect("in front");
        assert_eq!(h.hit(&vp, tip), Some(0));
        let up = vp.project(Vec3::Y * 0.9).expect("in front");
        assert_eq!(h.hit(&vp, up), Some(1));
        let far = tip + egui::vec2(0.0, 40.0);
        assert_eq!(h.hit(&vp, far), None);
    }
}
