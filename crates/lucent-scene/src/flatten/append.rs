//! Flattening an appended subtree (a duplicate) without traversing the rest of the scene.
//!
//! Render nodes are ordered by node index, and appended nodes have the highest indices, so
//! their render nodes, lights and cameras go after every existing one: the existing render
//! nodes keep their indices and only the new ones are marked dirty. What only a full
//! flattening derives — a pose over the document, skins, morph targets — is declined, and the
//! caller flattens in full.

use glam::Affine3A;

use super::parse::instance_transforms;
use super::render::{Affine, NONE};
use super::traverse::{emit_node, visit_group, GroupOutput, NodeAt, Previous, Task, Visit};
use super::view::{Flattened, Source};
use crate::doc;
use crate::error::Result;

/// Where an appended subtree hangs: under a node, or as a root of scenes.
#[derive(Debug, Clone, Copy)]
pub(crate) enum AppendedUnder {
    Node(usize),
    /// A root of the listed scenes; the flag says whether the flattened scene is one.
    Root {
        in_flattened_scene: bool,
    },
}

impl Flattened {
    /// The document gained nodes `first..` as one subtree rooted at `first`, linked as
    /// `under` says, with no other change. Extends the derived data by the copy's render
    /// nodes, lights and cameras and marks exactly those dirty. Returns `false`, changing
    /// nothing, when the copy needs a full flattening (see the module documentation).
    pub(crate) fn subtree_appended(
        &mut self,
        src: &Source,
        first: usize,
        under: AppendedUnder,
    ) -> Result<bool> {
        let doc = &src.model.doc;
        let consistent = self.nodes.world.len() == first
            && self.registry.node_start.len() == first
            && self.dirty_nodes.is_empty();
        if !consistent || !src.pose.is_empty() || first >= doc.nodes.len() {
            return Ok(false);
        }
        if doc.nodes[first..].iter().any(|n| deforms(doc, n)) {
            return Ok(false);
        }
        let parent = match under {
            AppendedUnder::Node(p) if p < first => Some(p),
            AppendedUnder::Node(_) => return Ok(false),
            AppendedUnder::Root { .. } => None,
        };
        let in_scene = match under {
            AppendedUnder::Node(p) => self.nodes.in_scene(p),
            AppendedUnder::Root { in_flattened_scene } => in_flattened_scene,
        };
        let mut out = GroupOutput::default();
        if in_scene {
            let (parent_world, parent_visible) = match parent {
                Some(p) => (self.nodes.world[p].to_affine3a(), self.nodes.visible(p)),
                None => (Affine3A::IDENTITY, true),
            };
            let task = Task {
                node: first as u32,
                parent: parent.map_or(NONE, |p| p as u32),
                parent_world,
                parent_visible,
                descend: true,
            };
            visit_group(src.model, src.pose, &[task], &mut out)?;
            // A copy reaches only new nodes, each once; anything else is not a copy.
            out.visits.sort_unstable_by_key(|v| v.node);
            let fresh = out.visits.windows(2).all(|w| w[0].node != w[1].node);
            if !fresh
                || out
                    .visits
                    .first()
                    .is_some_and(|v| (v.node as usize) < first)
            {
                return Ok(false);
            }
        }
        self.extend_node_table(doc.nodes.len());
        self.append_visits(src, &out.visits)?;
        if !out.lights.is_empty() {
            self.lights.extend_from_slice(&out.lights);
            self.dirty.lights = true;
        }
        self.cameras.extend_from_slice(&out.cameras);
        let len = self.registry.nodes.len();
        self.deform.render_nodes_appended(len);
        self.dirty.ssbo.grow(len);
        self.dirty.tlas.grow(len);
        Ok(true)
    }

    /// The nodes `first..` appended by [`subtree_appended`](Self::subtree_appended) were
    /// removed from the document again, with no other change: their render nodes, lights and
    /// cameras (the last ones) go, and the remaining render nodes stay clean. Returns `false`,
    /// changing nothing, when the view does not hold them as the last entries.
    pub(crate) fn subtree_removed(&mut self, src: &Source, first: usize) -> bool {
        let len = self.nodes.world.len();
        let consistent = first <= len
            && self.registry.node_start.len() == len
            && self.dirty_nodes.is_empty()
            && src.pose.is_empty()
            && src.model.doc.nodes.len() == first;
        if !consistent || self.deform.count() > 0 {
            return false;
        }
        let cut = self
            .registry
            .node_start
            .get(first)
            .map_or(self.registry.nodes.len(), |&s| s as usize);
        self.registry.nodes.truncate(cut);
        self.nodes_truncated(first);
        let first = first as u32;
        let lights = self.lights.len();
        self.lights.retain(|l| l.node < first);
        if self.lights.len() != lights {
            self.dirty.lights = true;
        }
        self.cameras.retain(|c| c.node < first);
        self.instancing.retain(|&n, _| n < first);
        self.deform.render_nodes_appended(cut);
        self.dirty.ssbo.truncate(cut);
        self.dirty.tlas.truncate(cut);
        true
    }

    /// New nodes start outside the scene, with no render nodes.
    fn extend_node_table(&mut self, node_count: usize) {
        let nodes = &mut self.nodes;
        nodes.world.resize(node_count, Affine::IDENTITY);
        nodes.parent.resize(node_count, NONE);
        nodes.mesh.resize(node_count, NONE);
        nodes.skin.resize(node_count, NONE);
        nodes.flags.resize(node_count, 0);
        let end = self.registry.nodes.len() as u32;
        self.registry.node_start.resize(node_count, end);
        self.registry.node_count.resize(node_count, 0);
    }

    /// Records the visits (ascending node order) in the node table and emits their render
    /// nodes after the existing ones.
    fn append_visits(&mut self, src: &Source, visits: &[Visit]) -> Result<()> {
        let base = self.registry.nodes.len();
        let mut total = base;
        for v in visits {
            let n = v.node as usize;
            let nodes = &mut self.nodes;
            nodes.world[n] = v.world;
            nodes.parent[n] = v.parent;
            nodes.mesh[n] = v.mesh;
            nodes.skin[n] = v.skin;
            nodes.flags[n] = v.flags();
            let mut count = 0;
            if v.mesh != NONE {
                let m = v.mesh as usize;
                let prims = self.prim_table.mesh_first[m + 1] - self.prim_table.mesh_first[m];
                let instances = match v.instanced {
                    false => 1,
                    true => match instance_transforms(src.model, n)? {
                        Some(list) => {
                            let c = list.len() as u32;
                            self.instancing.insert(n as u32, list);
                            c
                        }
                        None => 1,
                    },
                };
                count = prims * instances;
            }
            self.registry.node_start[n] = total as u32;
            self.registry.node_count[n] = count;
            total += count as usize;
        }
        self.registry
            .nodes
            .resize(total, bytemuck::Zeroable::zeroed());
        let no_diff = Previous {
            nodes: None,
            class: &[],
            current_class: &[],
        };
        let mut unused = Vec::new();
        let dst = &mut self.registry.nodes[base..];
        for v in visits.iter().filter(|v| v.mesh != NONE) {
            let n = v.node as usize;
            let at = NodeAt {
                n: v.node,
                mesh: v.mesh as usize,
                skin: v.skin,
                world: &v.world,
                visible: v.visible,
            };
            let instances = self.instancing.get(&v.node).map(|l| &l[..]);
            let cursor = self.registry.node_start[n] as usize - base;
            let table = &self.prim_table;
            emit_node(
                dst,
                base,
                cursor,
                table,
                &at,
                instances,
                &no_diff,
                &mut unused,
            );
        }
        Ok(())
    }
}

/// The node needs deformation state, which only a full flattening builds.
fn deforms(doc: &doc::Root, node: &doc::Node) -> bool {
    node.skin.is_some()
        || node.mesh.is_some_and(|m| {
            doc.meshes
                .get(m.value())
                .is_none_or(|mesh| mesh.primitives.iter().any(|p| !p.targets.is_empty()))
        })
}
