//! Posing a [`Scene`]: evaluate, diff against the current pose, and mark only what changed —
//! node transforms through the transform fast path, weights through the deform hook,
//! materials and lights through their dirty flags. The model is never written.

use super::json::PosedDoc;
use super::program;
use super::selection::AnimationSelection;
use super::target::ObjectKind;
use super::Pose;
use crate::doc;
use crate::error::Result;
use crate::extensions;
use crate::scene::Scene;

/// What one [`Scene::set_pose`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseReport {
    /// The animations posed, in play order.
    pub animations: Vec<usize>,
    /// Nodes whose transform, visibility or weights the selection drives.
    pub posed_nodes: usize,
    /// Of those, nodes whose posed transform or visibility changed (marked dirty).
    pub changed_nodes: usize,
    /// Nodes whose posed weights changed.
    pub changed_weights: usize,
    pub changed_materials: usize,
    pub changed_lights: usize,
    pub changed_cameras: usize,
    /// Channels that animate nothing, and why: reported by the call that first posed the
    /// selection, not again on every frame (see [`Pose::warnings`]).
    pub skipped: Vec<String>,
}

/// What a pose drove, collected before it is replaced, so that it returns to authored.
#[derive(Default)]
struct Footprint {
    nodes: Vec<u32>,
    weights: Vec<u32>,
    objects: Vec<(ObjectKind, usize)>,
}

impl Footprint {
    fn of(pose: &Pose) -> Footprint {
        let Some(p) = pose.program.as_ref() else {
            return Footprint::default();
        };
        let mut f = Footprint::default();
        for e in &p.entries {
            f.nodes.push(e.node);
            if e.mask & program::WEIGHTS != 0 {
                f.weights.push(e.node);
            }
        }
        f.objects = p.objects.clone();
        f
    }
}

impl Scene {
    /// Poses the selected animations at `time` (seconds) over the authored model, and
    /// marks what changed since the last pose: the render nodes under animated subtrees
    /// whose world or visibility changed, changed weights, materials and lights. The
    /// model, saving and the undo history are untouched; edits keep changing the authored
    /// values.
    pub fn set_pose(&mut self, selection: &AnimationSelection, time: f32) -> Result<PoseReport> {
        if self.unvalidated {
            self.parse_scene()?;
        }
        let animations = selection.indices(&self.model.doc)?;
        let report = self.pose_at(animations, time, false);
        self.update_world_matrices();
        Ok(report)
    }

    /// Returns everything to its authored value (marking what the pose had changed).
    pub fn clear_pose(&mut self) {
        if self.pose.program.is_none() {
            return;
        }
        let old = Footprint::of(&self.pose);
        self.pose.clear();
        self.mark_footprint(&old);
        self.update_world_matrices();
    }

    /// The current pose (empty when nothing plays).
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The document as it is rendered: the authored one, or — while materials, lights or
    /// cameras are posed — a copy holding their posed values. The GPU side reads
    /// materials, lights and cameras from here; everything else reads the model.
    pub fn render_doc(&self) -> &doc::Root {
        self.pose.render_doc(&self.model.doc)
    }

    /// Evaluates `animations` at `time` (compiling them first when they are not the
    /// current program, or when `recompile`) and marks what changed. A recompiled program
    /// that poses the same things keeps the current values, so only changes are marked.
    fn pose_at(&mut self, animations: Vec<usize>, time: f32, recompile: bool) -> PoseReport {
        let compile = recompile
            || self
                .pose
                .program
                .as_ref()
                .is_none_or(|p| p.animations != animations);
        let mut report = PoseReport::default();
        let mut old = Footprint::default();
        let mut new_layout = false;
        if compile {
            let program = program::compile(&self.model, &animations);
            report.skipped.clone_from(&program.warnings);
            let same = (self.pose.program.as_ref()).is_some_and(|p| p.same_layout(&program));
            // The authored document may have changed: the posed copy starts from it again.
            let posed_doc =
                (!program.objects.is_empty()).then(|| PosedDoc::new(&self.model.doc, &program));
            if same {
                self.pose.replace(program);
            } else {
                old = Footprint::of(&self.pose);
                self.pose.clear();
                self.pose.install(program);
                new_layout = true;
            }
            self.pose.doc = posed_doc;
        }
        self.pose.evaluate(time);
        self.pose.commit(new_layout);
        report.animations = animations;
        report.posed_nodes = self.pose.program.as_ref().map_or(0, |p| p.entries.len());
        report.changed_nodes = self.pose.changed_nodes.len();
        report.changed_weights = self.pose.changed_weights.len();

        let nodes = std::mem::take(&mut self.pose.changed_nodes);
        for &n in &nodes {
            self.mark_node_dirty(n as usize);
        }
        self.pose.changed_nodes = nodes;
        let weights = std::mem::take(&mut self.pose.changed_weights);
        for &n in &weights {
            self.mark_weights_dirty(n as usize);
        }
        self.pose.changed_weights = weights;
        if compile {
            // A rebuilt copy needs every posed object written, changed or not.
            self.write_posed_objects(None, &mut report);
        }
        let objects = std::mem::take(&mut self.pose.changed_objects);
        if !compile {
            self.write_posed_objects(Some(&objects), &mut report);
        }
        for &o in &objects {
            let Some(p) = self.pose.program.as_ref() else {
                break;
            };
            let (kind, index) = p.objects[o as usize];
            match kind {
                ObjectKind::Material => report.changed_materials += 1,
                ObjectKind::Light => report.changed_lights += 1,
                ObjectKind::Camera => report.changed_cameras += 1,
            }
            self.mark_object_dirty(kind, index);
        }
        self.pose.changed_objects = objects;
        self.mark_footprint(&old);
        report
    }

    /// Writes the posed values of `objects` (all when `None`) into the posed document.
    fn write_posed_objects(&mut self, objects: Option<&[u32]>, report: &mut PoseReport) {
        let (Some(p), Some(d)) = (self.pose.program.as_ref(), self.pose.doc.as_mut()) else {
            return;
        };
        let all: Vec<u32>;
        let list = match objects {
            Some(list) => list,
            None => {
                all = (0..p.objects.len() as u32).collect();
                &all
            }
        };
        for &o in list {
            if let Err(why) = d.write(p, o, &self.pose.fields) {
                report.skipped.push(format!("{why}; left authored"));
            }
        }
    }

    /// Marks what a replaced pose drove (indices that no longer exist are skipped).
    fn mark_footprint(&mut self, f: &Footprint) {
        let node_count = self.model.doc.nodes.len();
        for &n in f.nodes.iter().filter(|&&n| (n as usize) < node_count) {
            self.mark_node_dirty(n as usize);
        }
        for &n in f.weights.iter().filter(|&&n| (n as usize) < node_count) {
            self.mark_weights_dirty(n as usize);
        }
        for &(kind, index) in &f.objects {
            self.mark_object_dirty(kind, index);
        }
    }

    /// Marks a material or the lights dirty, and keeps the flattening's snapshots of them
    /// equal to what is rendered, so that the next full flattening does not mark them again.
    fn mark_object_dirty(&mut self, kind: ObjectKind, index: usize) {
        match kind {
            ObjectKind::Material => {
                let doc = self.pose.render_doc(&self.model.doc);
                if let Some(m) = doc.materials.get(index) {
                    self.view.material_changed(index, m);
                }
            }
            ObjectKind::Light => {
                let doc = self.pose.render_doc(&self.model.doc);
                self.view.lights_changed(doc);
            }
            // Cameras are read when a view is made; nothing on the GPU caches them.
            ObjectKind::Camera => {}
        }
    }

    /// Before a full flattening: poses the current selection again against the model as
    /// it is now (node and object indices may have changed), or drops the pose when its
    /// animations are gone. The flattening diffs render nodes and materials itself.
    pub(crate) fn repose_for_flattening(&mut self) {
        let Some(p) = self.pose.program.as_ref() else {
            return;
        };
        let animations = p.animations.clone();
        let time = self.pose.time().unwrap_or(0.0);
        if animations
            .iter()
            .any(|&a| a >= self.model.doc.animations.len())
        {
            let old = Footprint::of(&self.pose);
            self.pose.clear();
            self.mark_footprint(&old);
            return;
        }
        self.pose_at(animations, time, true);
    }

    /// After an edit: the posed copy of the document takes the authored document's new
    /// values, with the posed numbers written over them again.
    pub(crate) fn refresh_posed_doc(&mut self) {
        let (Some(p), Some(_)) = (self.pose.program.as_ref(), self.pose.doc.as_ref()) else {
            return;
        };
        self.pose.doc = Some(PosedDoc::new(&self.model.doc, p));
        // A failure leaves the object authored, as it was reported when posed.
        self.write_posed_objects(None, &mut PoseReport::default());
    }
}

/// The serialized light definitions, as the flattening snapshots them.
pub(crate) fn light_defs(doc: &doc::Root) -> Vec<u8> {
    doc::extension(&doc.extensions, extensions::KHR_LIGHTS_PUNCTUAL)
        .and_then(|l| l.get("lights"))
        .map(|l| serde_json::to_vec(l).unwrap_or_default())
        .unwrap_or_default()
}
