//! Editing: every edit changes the model only, leaves exactly the dirty flags the GPU sync
//! needs, and can be undone and redone.
//!
//! Small edits (transforms, visibility, names, material parameters) remember only the values
//! they replaced; structural edits remember what they removed or how much they appended, so
//! the undo history holds no whole-model snapshots except for `compact`.

mod address;
mod cameras;
mod compact;
mod delete;
mod duplicate;
mod hierarchy;
mod indices;
mod lights;
mod materials;
mod merge;
mod ops;
pub(crate) mod pointer;
pub mod script;

use serde::{Deserialize, Serialize};

pub use address::NodeRef;
pub use ops::EditOp;

use crate::error::Result;
use crate::scene::Scene;

/// An edit whose nodes are addressed by index.
pub type Edit = EditOp<usize>;
/// An edit whose nodes are addressed by index, name or `/`-separated name path.
pub type ScriptEdit = EditOp<NodeRef>;

/// What an edit did, for callers that want to report it.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EditReport {
    /// A node the edit created (duplicate's copy, an added node, a merged file's root).
    pub created_node: Option<usize>,
    /// Something worth telling the user (a matrix that could not be decomposed, say).
    pub notes: Vec<String>,
}

/// How to take an edit back.
#[derive(Debug, Clone)]
pub(crate) enum Undo {
    /// Restore a node's local transform fields.
    Transform {
        node: usize,
        old: Box<ops::NodeTransform>,
    },
    Visibility {
        node: usize,
        old: Option<serde_json::Value>,
        used_before: bool,
    },
    Rename {
        node: usize,
        old: Option<String>,
    },
    Material {
        material: usize,
        old: Box<crate::doc::Material>,
    },
    Light {
        light: usize,
        old: serde_json::Value,
    },
    Camera {
        camera: usize,
        old: Box<crate::doc::Camera>,
    },
    /// Remove the node appended by `AddNode`.
    AddNode {
        node: usize,
        parent: Option<usize>,
        scenes: Vec<usize>,
    },
    Reparent(Box<hierarchy::ReparentUndo>),
    /// Truncate what duplicate or merge appended, and restore the lists they extended.
    Appended(Box<duplicate::AppendUndo>),
    Delete(Box<delete::DeleteUndo>),
    /// Put back a node's mesh (and meshes removed as orphans).
    Mesh(Box<materials::MeshUndo>),
    /// Whole-model snapshot (compact only).
    Snapshot(Box<crate::model::Model>),
}

/// One entry of the history: the edit (for redo) and its inverse.
#[derive(Debug, Clone)]
struct Entry {
    edit: Edit,
    undo: Undo,
}

/// How many edits [`History`] keeps undoable by default: far more than an interactive
/// session steps back through (Blender keeps 32), and a bound on what a long session holds.
pub const DEFAULT_UNDO_STEPS: usize = 1000;

/// Undo and redo stacks. The oldest undo steps are forgotten beyond [`History::limit`].
#[derive(Debug, Clone)]
pub struct History {
    done: std::collections::VecDeque<Entry>,
    undone: Vec<Edit>,
    limit: usize,
}

impl Default for History {
    fn default() -> Self {
        History {
            done: Default::default(),
            undone: Vec::new(),
            limit: DEFAULT_UNDO_STEPS,
        }
    }
}

impl History {
    /// The most undo steps kept.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// Changes how many undo steps are kept (at least one), forgetting the oldest beyond it.
    pub fn set_limit(&mut self, limit: usize) {
        self.limit = limit.max(1);
        self.trim();
    }

    fn push(&mut self, entry: Entry) {
        self.done.push_back(entry);
        self.trim();
    }

    fn trim(&mut self) {
        while self.done.len() > self.limit {
            self.done.pop_front();
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.done.is_empty()
    }
    pub fn can_redo(&self) -> bool {
        !self.undone.is_empty()
    }
    pub fn len(&self) -> usize {
        self.done.len()
    }
    pub fn is_empty(&self) -> bool {
        self.done.is_empty()
    }
    /// Approximate heap and inline bytes the undo stack holds.
    pub fn approx_bytes(&self) -> usize {
        self.done
            .iter()
            .map(|e| {
                std::mem::size_of::<Entry>() + ops::undo_heap_bytes(&e.undo) + e.edit.heap_bytes()
            })
            .sum()
    }
}

impl Scene {
    /// Applies an edit, records how to undo it, and clears the redo stack.
    pub fn apply(&mut self, edit: Edit) -> Result<EditReport> {
        let (report, undo) = self.apply_inner(&edit)?;
        // A posed copy of the document follows the authored values it does not animate.
        self.refresh_posed_doc();
        self.history.push(Entry { edit, undo });
        self.history.undone.clear();
        Ok(report)
    }

    /// Resolves a script edit's node references against the current model and applies it.
    pub fn apply_script(&mut self, edit: &ScriptEdit) -> Result<EditReport> {
        let resolved = edit.clone().try_map_nodes(|r| self.resolve_node(&r))?;
        self.apply(resolved)
    }

    /// Takes the last edit back. Returns false when there is nothing to undo.
    pub fn undo(&mut self) -> Result<bool> {
        let Some(entry) = self.history.done.pop_back() else {
            return Ok(false);
        };
        self.revert(entry.undo)?;
        self.refresh_posed_doc();
        self.history.undone.push(entry.edit);
        Ok(true)
    }

    /// Applies the last undone edit again. Returns false when there is nothing to redo.
    pub fn redo(&mut self) -> Result<bool> {
        let Some(edit) = self.history.undone.pop() else {
            return Ok(false);
        };
        let (_, undo) = self.apply_inner(&edit)?;
        self.refresh_posed_doc();
        self.history.push(Entry { edit, undo });
        Ok(true)
    }

    pub fn history(&self) -> &History {
        &self.history
    }

    pub fn history_mut(&mut self) -> &mut History {
        &mut self.history
    }

    fn apply_inner(&mut self, edit: &Edit) -> Result<(EditReport, Undo)> {
        use EditOp::*;
        match edit {
            SetTrs {
                node,
                translation,
                rotation,
                scale,
            } => self.edit_trs(*node, *translation, *rotation, *scale),
            Translate { node, offset } => self.edit_translate(*node, *offset),
            SetMatrix { node, matrix } => self.edit_matrix(*node, *matrix),
            SetVisible { node, visible } => self.edit_visible(*node, *visible),
            Rename { node, name } => self.edit_rename(*node, name.clone()),
            Duplicate { node } => self.edit_duplicate(*node),
            Delete { node } => self.edit_delete(*node),
            AddNode { parent, name } => self.edit_add_node(*parent, name.clone()),
            Reparent {
                node,
                parent,
                keep_world,
            } => self.edit_reparent(*node, *parent, *keep_world),
            SetMaterial { material, patch } => self.edit_material(*material, patch),
            SetLight { light, patch } => self.edit_light(*light, patch),
            SetCamera { camera, patch } => self.edit_camera(*camera, patch),
            AssignMaterial {
                node,
                primitive,
                material,
            } => self.edit_assign_material(*node, *primitive, *material),
            MergeMesh { node } => self.edit_merge_mesh(*node),
            MergeScene { path } => self.edit_merge_scene(path),
            Compact => self.edit_compact(),
        }
    }

    fn revert(&mut self, undo: Undo) -> Result<()> {
        match undo {
            Undo::Transform { node, old } => self.revert_transform(node, *old),
            Undo::Visibility {
                node,
                old,
                used_before,
            } => self.revert_visibility(node, old, used_before),
            Undo::Rename { node, old } => {
                self.model.doc.nodes[node].name = old;
                Ok(())
            }
            Undo::Material { material, old } => self.revert_material(material, *old),
            Undo::Light { light, old } => self.revert_light(light, old),
            Undo::Camera { camera, old } => self.revert_camera(camera, *old),
            Undo::AddNode {
                node,
                parent,
                scenes,
            } => self.revert_add_node(node, parent, scenes),
            Undo::Reparent(u) => self.revert_reparent(*u),
            Undo::Appended(u) => self.revert_appended(*u),
            Undo::Delete(u) => self.revert_delete(*u),
            Undo::Mesh(u) => self.revert_mesh(*u),
            Undo::Snapshot(model) => {
                self.model = *model;
                self.parse_scene()
            }
        }
    }
}
