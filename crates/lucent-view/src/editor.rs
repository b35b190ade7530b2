//! The editor state the window works on: the scene, the selection, the edits waiting for the
//! next frame, what was recorded, and whether the document has unsaved changes.

use std::path::PathBuf;

use lucent_scene::editor::Edit;
use lucent_scene::flatten::Trs;
use lucent_scene::Scene;

/// The document being edited.
pub(crate) struct Document {
    pub scene: Scene,
    /// Where Ctrl+S saves (none for the demo).
    pub path: Option<PathBuf>,
    pub selection: Option<usize>,
    /// Edits queued by the UI or a script, applied at the start of the next frame.
    pub pending: Vec<Edit>,
    /// Undo / redo requests queued the same way (true: redo).
    pub pending_history: Vec<bool>,
    /// This frame's edit of an ongoing drag, with the drag's key (see `apply_live`).
    pub pending_live: Option<(u64, Edit)>,
    /// The drag whose edit is the last one applied.
    live: Option<u64>,
    /// Applied edits in order (for `--record`); undo moves the last to `unrecorded`.
    pub recorded: Vec<Edit>,
    unrecorded: Vec<Edit>,
    /// Version ids of the applied edits (undo pops, redo pushes back), for the dirty marker.
    versions: Vec<u64>,
    undone_versions: Vec<u64>,
    next_version: u64,
    saved_version: u64,
    /// The last error an edit gave (shown in the status bar).
    pub last_error: Option<String>,
}

impl Document {
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Document {
        Document {
            scene,
            path,
            selection: None,
            pending: Vec::new(),
            pending_history: Vec::new(),
            pending_live: None,
            live: None,
            recorded: Vec::new(),
            unrecorded: Vec::new(),
            versions: Vec::new(),
            undone_versions: Vec::new(),
            next_version: 1,
            saved_version: 0,
            last_error: None,
        }
    }

    fn version(&self) -> u64 {
        self.versions.last().copied().unwrap_or(0)
    }

    /// The edits undo took back, the next one to redo last.
    pub fn undone(&self) -> &[Edit] {
        &self.unrecorded
    }

    /// Unsaved changes.
    pub fn dirty(&self) -> bool {
        self.version() != self.saved_version
    }

    pub fn mark_saved(&mut self) {
        self.saved_version = self.version();
    }

    /// Shows `variant` of `KHR_materials_variants` (`None`: each primitive's own material).
    /// A view, not an edit: the history and the dirty marker are untouched.
    pub fn set_variant(&mut self, variant: Option<usize>) {
        let options = lucent_scene::FlattenOptions {
            active_variant: variant,
            ..self.scene.options()
        };
        if let Err(e) = self.scene.set_options(options) {
            self.last_error = Some(e.to_string());
        }
    }

    /// Applies the queued edits and undo/redo requests through the editor; returns whether
    /// anything changed.
    pub fn apply_pending(&mut self) -> bool {
        let mut changed = false;
        for edit in std::mem::take(&mut self.pending) {
            self.live = None;
            changed |= self.apply_edit(edit);
        }
        if let Some((key, edit)) = self.pending_live.take() {
            changed |= self.apply_live(key, edit);
        }
        for redo in std::mem::take(&mut self.pending_history) {
            self.live = None;
            changed |= self.step_history(redo);
        }
        if let Some(s) = self.selection {
            if s >= self.scene.model().doc.nodes.len() {
                self.selection = None;
            }
        }
        changed
    }

    /// A drag's edit (gizmo, inspector field): it replaces the same drag's previous edit, so
    /// a whole drag is one undo step (and one recorded edit), each frame still a real edit
    /// through `Scene::apply`.
    fn apply_live(&mut self, key: u64, edit: Edit) -> bool {
        let ours = self.live == Some(key) && !self.versions.is_empty();
        if ours {
            match self.scene.undo() {
                Ok(true) => {
                    self.versions.pop();
                    self.recorded.pop();
                }
                Ok(false) => {}
                Err(e) => {
                    self.last_error = Some(e.to_string());
                    return false;
                }
            }
        }
        let applied = self.apply_edit(edit);
        self.live = applied.then_some(key);
        applied || ours
    }

    fn apply_edit(&mut self, edit: Edit) -> bool {
        let report = match self.scene.apply(edit.clone()) {
            Ok(r) => r,
            Err(e) => {
                self.last_error = Some(e.to_string());
                return false;
            }
        };
        self.versions.push(self.next_version);
        self.next_version += 1;
        self.undone_versions.clear();
        self.recorded.push(edit.clone());
        self.unrecorded.clear();
        match edit {
            Edit::Duplicate { .. } | Edit::AddNode { .. } => {
                if let Some(n) = report.created_node {
                    self.selection = Some(n);
                }
            }
            Edit::Delete { .. } => self.selection = None,
            _ => {}
        }
        self.last_error = None;
        true
    }

    /// One undo (`redo` false) or redo step.
    fn step_history(&mut self, redo: bool) -> bool {
        let r = if redo {
            self.scene.redo()
        } else {
            self.scene.undo()
        };
        match r {
            Ok(true) => {
                let (from, to) = if redo {
                    (&mut self.undone_versions, &mut self.versions)
                } else {
                    (&mut self.versions, &mut self.undone_versions)
                };
                if let Some(v) = from.pop() {
                    to.push(v);
                }
                let (from, to) = if redo {
                    (&mut self.unrecorded, &mut self.recorded)
                } else {
                    (&mut self.recorded, &mut self.unrecorded)
                };
                if let Some(e) = from.pop() {
                    to.push(e);
                }
                true
            }
            Ok(false) => false,
            Err(e) => {
                self.last_error = Some(e.to_string());
                false
            }
        }
    }

    /// A node's local TRS as the model holds it (a matrix node is decomposed; None when it
    /// cannot be).
    pub fn trs(&self, node: usize) -> Option<Trs> {
        let n = self.scene.model().doc.nodes.get(node)?;
        if let Some(m) = &n.matrix {
            let cols: Vec<f32> = m.iter().map(|v| *v as f32).collect();
            let m = glam::Mat4::from_cols_slice(&cols);
            let (s, r, t) = m.to_scale_rotation_translation();
            return Some(Trs {
                translation: t.to_array(),
                rotation: r.to_array(),
                scale: s.to_array(),
            });
        }
        let d = Trs::default();
        let f3 = |v: Option<[f64; 3]>, d: [f32; 3]| v.map_or(d, |v| v.map(|x| x as f32));
        Some(Trs {
            translation: f3(n.translation, d.translation),
            rotation: n.rotation.map_or(d.rotation, |v| v.map(|x| x as f32)),
            scale: f3(n.scale, d.scale),
        })
    }

    /// The node's display name.
    pub fn node_name(&self, node: usize) -> String {
        match self
            .scene
            .model()
            .doc
            .nodes
            .get(node)
            .and_then(|n| n.name.clone())
        {
            Some(name) => name,
            None => format!("node {node}"),
        }
    }
}
