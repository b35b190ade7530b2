//! `Scene`'s flattening interface: what it asks of its [`Flattened`] view, with the document
//! the view reads lent as a [`Source`]. The view never sees `Scene` itself.

use crate::doc::number::f64s;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::flatten::view::{Flattened, Source};
use crate::flatten::{AppendedUnder, Trs};
use crate::scene::Scene;

impl Scene {
    /// Flattens the chosen scene into render nodes and render primitives and sets the dirty
    /// flags from a diff against the previous flattening. On error the derived arrays are
    /// left empty (and everything marked dirty); the model is untouched.
    pub fn parse_scene(&mut self) -> Result<()> {
        if self.unvalidated {
            crate::validate::validate_model(&self.model)?;
            self.unvalidated = false;
        }
        // Indices may have moved since the pose was evaluated: pose the model as it is now.
        self.repose_for_flattening();
        let (view, src) = self.view_and_source();
        view.parse(&src)
    }

    /// The document gained nodes `first..`, one copied subtree linked under `parent` or as
    /// a root of `root_of` (scene indices), and nothing else. Flattens only the copy when the
    /// view can (see `flatten::append`), else the whole scene. Dirty nodes are folded in
    /// first, so the copy sees its parent's current world matrix.
    pub(crate) fn flatten_appended_subtree(
        &mut self,
        first: usize,
        parent: Option<usize>,
        root_of: &[usize],
    ) -> Result<()> {
        if self.unvalidated {
            return self.parse_scene();
        }
        let under = match parent {
            Some(p) => AppendedUnder::Node(p),
            None => AppendedUnder::Root {
                in_flattened_scene: self
                    .view
                    .scene_index()
                    .is_some_and(|s| root_of.contains(&s)),
            },
        };
        let (view, src) = self.view_and_source();
        if view.subtree_appended(&src, first, under)? {
            Ok(())
        } else {
            self.parse_scene()
        }
    }

    /// The nodes appended last (`first..`) were removed again with nothing else changed:
    /// drops their derived data without a flattening. `false` when a full one is needed.
    pub(crate) fn flatten_removed_subtree(&mut self, first: usize) -> bool {
        if self.unvalidated {
            return false;
        }
        let (view, src) = self.view_and_source();
        view.subtree_removed(&src, first)
    }

    /// The view, mutably, beside the document it reads (a split borrow of `self`).
    pub(crate) fn view_and_source(&mut self) -> (&mut Flattened, Source<'_>) {
        let src = Source {
            model: &self.model,
            pose: &self.pose,
            options: self.options,
        };
        (&mut self.view, src)
    }

    fn check_node(&self, node: usize) -> Result<()> {
        if node >= self.model.doc.nodes.len() {
            return Err(SceneError::Node {
                index: node,
                problem: "does not exist".into(),
            });
        }
        Ok(())
    }

    /// Sets a node's translation, rotation and scale (dropping any `matrix`) and marks it dirty.
    pub fn set_node_trs(&mut self, node: usize, trs: Trs) -> Result<()> {
        self.check_node(node)?;
        let n = &mut self.model.doc.nodes[node];
        n.matrix = None;
        n.translation = Some(f64s(trs.translation));
        n.rotation = Some(f64s(trs.rotation));
        n.scale = Some(f64s(trs.scale));
        self.mark_node_dirty(node);
        Ok(())
    }

    /// Sets a node's local `matrix` (column-major) and marks it dirty.
    pub fn set_node_matrix(&mut self, node: usize, matrix: [f32; 16]) -> Result<()> {
        self.check_node(node)?;
        let n = &mut self.model.doc.nodes[node];
        n.matrix = Some(Box::new(f64s(matrix)));
        n.translation = None;
        n.rotation = None;
        n.scale = None;
        self.mark_node_dirty(node);
        Ok(())
    }

    /// Sets `KHR_node_visibility` on a node (declaring the extension) and marks it dirty.
    pub fn set_node_visible(&mut self, node: usize, visible: bool) -> Result<()> {
        self.check_node(node)?;
        extensions::set_node_visible(&mut self.model.doc.nodes[node], visible);
        let used = &mut self.model.doc.extensions_used;
        if !used.iter().any(|e| e == extensions::KHR_NODE_VISIBILITY) {
            used.push(extensions::KHR_NODE_VISIBILITY.to_owned());
        }
        self.mark_node_dirty(node);
        Ok(())
    }

    /// Records that a node's local transform or visibility changed in the model.
    pub fn mark_node_dirty(&mut self, node: usize) {
        let count = self.model.doc.nodes.len();
        self.view.mark_node_dirty(node, count);
    }

    /// Nodes marked dirty and not yet folded into the render nodes.
    pub fn dirty_nodes(&self) -> &[u32] {
        self.view.dirty_nodes()
    }

    /// Recomputes world matrices and visibility of the dirty nodes' subtrees, updates their
    /// render nodes, lights and cameras, and marks exactly the changed render nodes dirty.
    /// Cost: O(subtree) per dirty node; a subtree whose root did not move is skipped.
    pub fn update_world_matrices(&mut self) {
        let (view, src) = self.view_and_source();
        view.update_world_matrices(&src);
    }
}
