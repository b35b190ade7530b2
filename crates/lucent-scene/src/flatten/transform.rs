//! The cheap path for transform and visibility edits: the model changes, the node is marked
//! dirty, and `update_world_matrices` recomputes only the dirty subtrees — O(subtree), not
//! O(scene) — marking exactly the render nodes whose state changed.

use glam::Affine3A;

use super::local::Trs;
use super::prefetch::prefetch;
use super::render::{Affine, RenderNode, NONE};
use super::view::{Flattened, Source, INSTANCED, IN_SCENE, VISIBLE};
use crate::doc::number::f64s;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::scene::Scene;

impl Scene {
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
        let src = Source {
            model: &self.model,
            pose: &self.pose,
            options: self.options,
        };
        self.view.update_world_matrices(&src);
    }
}

impl Flattened {
    /// Recomputes world matrices and visibility of the dirty nodes' subtrees, updates their
    /// render nodes, lights and cameras, and marks exactly the changed render nodes dirty.
    /// Cost: O(subtree) per dirty node; a subtree whose root did not move is skipped.
    pub(crate) fn update_world_matrices(&mut self, src: &Source) {
        let dirty = std::mem::take(&mut self.dirty_nodes);
        let mut stack: Vec<(u32, Affine3A, bool)> = Vec::new();
        let mut lights_changed = false;
        for (k, &start) in dirty.iter().enumerate() {
            self.prefetch_ahead(src, &dirty, k);
            let start = start as usize;
            self.dirty_node_marks[start] = false;
            if !self.nodes.in_scene(start) {
                continue;
            }
            let parent = self.nodes.parent[start];
            let (parent_world, parent_visible) = if parent == NONE {
                (Affine3A::IDENTITY, true)
            } else {
                (
                    self.nodes.world[parent as usize].to_affine3a(),
                    self.nodes.visible(parent as usize),
                )
            };
            stack.clear();
            stack.push((start as u32, parent_world, parent_visible));
            while let Some((n, parent_world, parent_visible)) = stack.pop() {
                let n = n as usize;
                let node = &src.model.doc.nodes[n];
                // The pose overrides the animated components (see `crate::anim`).
                let local = src.pose.local_affine(n, node);
                let world3a = if self.nodes.parent[n] == NONE {
                    local
                } else {
                    parent_world * local
                };
                let world = Affine::from_affine3a(&world3a);
                let visible = parent_visible && src.pose.node_visible(n, node);
                if n != start && world == self.nodes.world[n] && visible == self.nodes.visible(n) {
                    continue; // nothing below can change either
                }
                self.nodes.world[n] = world;
                self.nodes.flags[n] = (self.nodes.flags[n] & INSTANCED)
                    | IN_SCENE
                    | if visible { VISIBLE } else { 0 };
                if self.deform.has_joints() {
                    self.deform.note_moved_joint(n);
                }
                self.refresh_render_nodes(n, &world3a, visible);
                lights_changed |= self.refresh_lights_and_cameras(src, n, &world3a, visible);
                if let children @ [_, ..] = src.model.doc.nodes[n].children.as_slice() {
                    stack.extend(
                        children
                            .iter()
                            .map(|c| (c.value() as u32, world3a, visible)),
                    );
                }
            }
        }
        if lights_changed {
            self.dirty.lights = true;
        }
        self.refresh_moved_skins(src);
    }

    /// Prefetches what the walk from `dirty[k + AHEAD]` reads first, in two stages: the
    /// per-node entries at twice the distance, then what those entries point to.
    #[inline]
    fn prefetch_ahead(&self, src: &Source, dirty: &[u32], k: usize) {
        const AHEAD: usize = 8;
        if let Some(&far) = dirty.get(k + 2 * AHEAD) {
            let far = far as usize;
            prefetch(&self.nodes.parent, far);
            prefetch(&self.nodes.world, far);
            prefetch(&self.registry.node_start, far);
            prefetch(&src.model.doc.nodes, far);
            src.pose.prefetch(far);
        }
        if let Some(&near) = dirty.get(k + AHEAD) {
            let near = near as usize;
            if let Some(&parent) = self.nodes.parent.get(near) {
                prefetch(&self.nodes.world, parent as usize);
            }
            if let Some(&first) = self.registry.node_start.get(near) {
                prefetch(&self.registry.nodes, first as usize);
            }
            src.pose.prefetch_values(near);
        }
    }

    fn refresh_render_nodes(&mut self, n: usize, world: &Affine3A, visible: bool) {
        let range = self.registry.render_nodes_for_node(n);
        if range.is_empty() {
            return;
        }
        let instances = if self.nodes.flags[n] & INSTANCED != 0 {
            self.instancing.get(&(n as u32)).cloned()
        } else {
            None
        };
        let world_affine = Affine::from_affine3a(world);
        for i in range {
            let rn: &mut RenderNode = &mut self.registry.nodes[i];
            let new_world = match &instances {
                _ if rn.skin != NONE => Affine::IDENTITY,
                Some(list) => Affine::from_affine3a(&(*world * list[rn.instance as usize])),
                None => world_affine,
            };
            if rn.world != new_world || rn.is_visible() != visible {
                rn.world = new_world;
                rn.visible = visible as u32;
                self.dirty.ssbo.insert(i as u32);
                self.dirty.tlas.insert(i as u32);
            }
        }
    }

    fn refresh_lights_and_cameras(
        &mut self,
        src: &Source,
        n: usize,
        world: &Affine3A,
        visible: bool,
    ) -> bool {
        let node = &src.model.doc.nodes[n];
        let mut changed = false;
        let w = Affine::from_affine3a(world);
        if extensions::node_light(node).is_some() {
            for l in self.lights.iter_mut().filter(|l| l.node == n as u32) {
                if l.world != w || l.visible != visible {
                    l.world = w;
                    l.visible = visible;
                    changed = true;
                }
            }
        }
        if node.camera.is_some() {
            for c in self.cameras.iter_mut().filter(|c| c.node == n as u32) {
                c.world = w;
            }
        }
        changed
    }
}
