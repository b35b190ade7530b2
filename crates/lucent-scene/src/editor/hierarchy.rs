//! Adding empty nodes and reparenting: both keep the node list's order, so render nodes keep
//! their indices and only moved subtrees are marked dirty.

use crate::doc::{self, number::f64s};
use crate::flatten::NONE;
use glam::Mat4;

use super::ops::{check_node, decompose, world_of, NodeTransform};
use super::{EditReport, Undo};
use crate::builder::empty_node;
use crate::error::{Result, SceneError};
use crate::scene::Scene;

#[derive(Debug, Clone)]
pub(crate) struct ReparentUndo {
    node: usize,
    /// Old parent and the node's position in its children.
    old_parent: Option<(usize, usize)>,
    /// Scenes (and positions) that listed the node as a root.
    old_roots: Vec<(usize, usize)>,
    new_parent: Option<usize>,
    /// Scene the node was appended to as a root.
    new_root_scene: Option<usize>,
    old_transform: NodeTransform,
    pub old_children: Vec<u32>,
}

impl Scene {
    /// The scene edits apply to: the flattened one, else the default, creating one if the
    /// model has none.
    pub(crate) fn edit_scene_index(&mut self) -> usize {
        if let Some(s) = self
            .view
            .scene_index()
            .or_else(|| self.model.default_scene())
        {
            return s;
        }
        self.model
            .doc
            .scenes
            .push(serde_json::from_value(serde_json::json!({ "nodes": [] })).expect("valid scene"));
        self.model.doc.scene = Some(doc::Index::new(0));
        0
    }

    /// The parent of any node (in the scene or not): from the node table when the node is
    /// flattened, else by a scan of the children lists.
    pub(crate) fn parent_of(&self, node: usize) -> Option<usize> {
        if self.view.nodes().in_scene(node) {
            let p = self.view.nodes().parent[node];
            return (p != NONE).then_some(p as usize);
        }
        self.model
            .doc
            .nodes
            .iter()
            .position(|n| n.children.iter().any(|c| c.value() == node))
    }

    pub(super) fn edit_add_node(
        &mut self,
        parent: Option<usize>,
        name: Option<String>,
    ) -> Result<(EditReport, Undo)> {
        if let Some(p) = parent {
            check_node(self, p)?;
        }
        let node = self.model.doc.nodes.len();
        self.model.doc.nodes.push(empty_node(name));
        let mut scenes = Vec::new();
        match parent {
            Some(p) => self.model.doc.nodes[p]
                .children
                .push(doc::Index::new(node as u32)),
            None => {
                let s = self.edit_scene_index();
                self.model.doc.scenes[s]
                    .nodes
                    .push(doc::Index::new(node as u32));
                scenes.push(s);
            }
        }
        // Fast path: a node without a mesh adds no render nodes; only the tables grow.
        let in_scene = match parent {
            Some(p) => self.view.nodes().in_scene(p),
            None => Some(scenes[0]) == self.view.scene_index(),
        };
        let world = world_of(self, parent);
        self.view.node_appended(&world, parent, in_scene);
        Ok((
            EditReport {
                created_node: Some(node),
                notes: Vec::new(),
            },
            Undo::AddNode {
                node,
                parent,
                scenes,
            },
        ))
    }

    pub(super) fn revert_add_node(
        &mut self,
        node: usize,
        parent: Option<usize>,
        scenes: Vec<usize>,
    ) -> Result<()> {
        let doc = &mut self.model.doc;
        if let Some(p) = parent {
            doc.nodes[p].children.retain(|c| c.value() != node);
        }
        for s in scenes {
            doc.scenes[s].nodes.retain(|r| r.value() != node);
        }
        doc.nodes.truncate(node);
        self.view.nodes_truncated(node);
        Ok(())
    }

    fn is_in_subtree(&self, candidate: usize, root: usize) -> bool {
        let mut at = Some(candidate);
        let mut steps = 0;
        while let Some(n) = at {
            if n == root {
                return true;
            }
            steps += 1;
            if steps > self.model.doc.nodes.len() {
                return true; // a cycle: treat as inside, which refuses the edit
            }
            at = self.parent_of(n);
        }
        false
    }

    pub(super) fn edit_reparent(
        &mut self,
        node: usize,
        parent: Option<usize>,
        keep_world: bool,
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        if let Some(p) = parent {
            check_node(self, p)?;
            if self.is_in_subtree(p, node) {
                return Err(SceneError::Edit(format!(
                    "node {node} cannot move under node {p}: that would make a cycle"
                )));
            }
        }
        let old_world = self.node_world(node);
        if keep_world && old_world.is_some() {
            // Keeping the world transform divides by the new parent's: a zero scale on the
            // way would write NaN into the file.
            let det = world_of(self, parent).matrix3.determinant();
            if det.is_nan() || det.abs() <= 1e-12 {
                return Err(SceneError::Edit(format!(
                    "node {node} cannot keep its world transform under {}: its world matrix is singular (a zero scale)",
                    parent.map_or("the scene root".to_owned(), |p| format!("node {p}"))
                )));
            }
        }
        let was_in_scene = self.view.nodes().in_scene(node);
        let old_parent_index = self.parent_of(node);
        let doc = &mut self.model.doc;
        let old_transform = NodeTransform::of(&doc.nodes[node]);
        let mut old_parent = None;
        let mut old_children = Vec::new();
        if let Some(op) = old_parent_index {
            let children = &mut doc.nodes[op].children;
            old_children = children.iter().map(|c| c.get()).collect();
            let pos = children
                .iter()
                .position(|c| c.value() == node)
                .expect("child is listed");
            children.remove(pos);
            old_parent = Some((op, pos));
        }
        let mut old_roots = Vec::new();
        for (s, scene) in doc.scenes.iter_mut().enumerate() {
            if let Some(pos) = scene.nodes.iter().position(|r| r.value() == node) {
                scene.nodes.remove(pos);
                old_roots.push((s, pos));
            }
        }
        let mut new_root_scene = None;
        match parent {
            Some(p) => doc.nodes[p].children.push(doc::Index::new(node as u32)),
            None => {
                let s = self.edit_scene_index();
                self.model.doc.scenes[s]
                    .nodes
                    .push(doc::Index::new(node as u32));
                new_root_scene = Some(s);
            }
        }
        let mut report = EditReport::default();
        if keep_world {
            if let Some(world) = old_world {
                let parent_world = world_of(self, parent);
                let local = Mat4::from(parent_world.inverse() * world);
                let n = &mut self.model.doc.nodes[node];
                match decompose(&local) {
                    Some(trs) => {
                        n.matrix = None;
                        n.translation = Some(f64s(trs.translation));
                        n.rotation = Some(f64s(trs.rotation));
                        n.scale = Some(f64s(trs.scale));
                    }
                    None => {
                        n.matrix = Some(Box::new(f64s(local.to_cols_array())));
                        n.translation = None;
                        n.rotation = None;
                        n.scale = None;
                        report.notes.push(format!(
                            "node {node}: the kept world transform needs a matrix (shear)"
                        ));
                    }
                }
            }
        }
        let undo = ReparentUndo {
            node,
            old_parent,
            old_roots,
            new_parent: parent,
            new_root_scene,
            old_transform,
            old_children,
        };
        self.refresh_after_move(node, parent, was_in_scene)?;
        Ok((report, Undo::Reparent(Box::new(undo))))
    }

    /// After a node moved: the transform fast path when it stays in the flattened scene,
    /// else a full flattening (its render nodes appear or disappear).
    fn refresh_after_move(
        &mut self,
        node: usize,
        parent: Option<usize>,
        was_in_scene: bool,
    ) -> Result<()> {
        let now_in_scene = match parent {
            Some(p) => self.view.nodes().in_scene(p),
            None => self
                .model
                .doc
                .scenes
                .get(self.view.scene_index().unwrap_or(usize::MAX))
                .is_some_and(|s| s.nodes.iter().any(|r| r.value() == node)),
        };
        if was_in_scene && now_in_scene {
            self.view.set_parent(node, parent);
            self.mark_node_dirty(node);
            self.update_world_matrices();
            Ok(())
        } else {
            self.parse_scene()
        }
    }

    pub(super) fn revert_reparent(&mut self, u: ReparentUndo) -> Result<()> {
        let was_in_scene = self.view.nodes().in_scene(u.node);
        let doc = &mut self.model.doc;
        match u.new_parent {
            Some(p) => {
                doc.nodes[p].children.retain(|c| c.value() != u.node);
            }
            None => {
                if let Some(s) = u.new_root_scene {
                    doc.scenes[s].nodes.retain(|r| r.value() != u.node);
                }
            }
        }
        if let Some((op, _)) = u.old_parent {
            doc.nodes[op].children = u.old_children.iter().map(|&c| doc::Index::new(c)).collect();
        }
        for &(s, pos) in &u.old_roots {
            doc.scenes[s]
                .nodes
                .insert(pos, doc::Index::new(u.node as u32));
        }
        u.old_transform.write(&mut doc.nodes[u.node]);
        self.refresh_after_move(u.node, u.old_parent.map(|(p, _)| p), was_in_scene)
    }
}
