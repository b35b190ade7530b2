//! [`Flattened`]: everything derived from the document by flattening — render nodes, render
//! primitives, per-node world state, lights, cameras, deformations — and the dirty flags
//! that say what changed since the GPU last took them. It reads the document through a
//! [`Source`] and never changes it.

use std::collections::HashMap;
use std::sync::Arc;

use glam::Affine3A;

use super::render::{Affine, CameraInstance, LightInstance, PrimitiveKey, RenderNode, NONE};
use super::{DirtyFlags, GroupOutput, RenderNodeRegistry};
use crate::anim::Pose;
use crate::deform::{DeformState, Derived};
use crate::doc;
use crate::geometry::PrimitiveGeometry;
use crate::model::Model;
use crate::scene::FlattenOptions;

/// What a flattening reads: the document, the pose over it, and which scene and variant.
#[derive(Clone, Copy)]
pub(crate) struct Source<'a> {
    pub model: &'a Model,
    pub pose: &'a Pose,
    pub options: FlattenOptions,
}

impl Source<'_> {
    /// The document as rendered: posed materials, lights and cameras while a pose drives them.
    pub fn render_doc(&self) -> &doc::Root {
        self.pose.render_doc(&self.model.doc)
    }
}

/// Per (mesh, primitive) lookups resolved once per flattening, so traversal never hashes.
#[derive(Debug, Clone, Default)]
pub(crate) struct PrimTable {
    /// `mesh_first[m]..mesh_first[m + 1]` are mesh `m`'s entries.
    pub mesh_first: Vec<u32>,
    pub render_prim: Vec<u32>,
    pub material: Vec<u32>,
    /// The primitive has `JOINTS_0` and `WEIGHTS_0`: a node with a skin skins it.
    pub skinnable: Vec<bool>,
}

/// `NodeTable::flags` bit: the node is part of the flattened scene.
pub(crate) const IN_SCENE: u8 = 1;
/// `NodeTable::flags` bit: the node is visible (inherited from its ancestors).
pub(crate) const VISIBLE: u8 = 2;
/// `NodeTable::flags` bit: the node has a mesh and `EXT_mesh_gpu_instancing`.
pub(crate) const INSTANCED: u8 = 4;
/// `NodeTable::flags` bit: the node has a light or a camera (the transform fast path updates
/// those only for such nodes, without reading the document).
pub(crate) const HAS_VIEW: u8 = 8;

/// Per-node derived state of the last flattening. Entries of nodes outside the scene (flags
/// without `IN_SCENE`) are stale and never read.
#[derive(Debug, Clone, Default)]
pub(crate) struct NodeTable {
    pub world: Vec<Affine>,
    pub parent: Vec<u32>,
    /// Mesh and skin of each node (`NONE` when absent), as of the last flattening.
    pub mesh: Vec<u32>,
    pub skin: Vec<u32>,
    pub flags: Vec<u8>,
}

impl NodeTable {
    pub fn in_scene(&self, node: usize) -> bool {
        self.flags.get(node).is_some_and(|f| f & IN_SCENE != 0)
    }
    pub fn visible(&self, node: usize) -> bool {
        self.flags.get(node).is_some_and(|f| f & VISIBLE != 0)
    }
}

/// The flattened view of a document (see the module documentation).
#[derive(Debug, Clone, Default)]
pub(crate) struct Flattened {
    pub(super) registry: RenderNodeRegistry,
    /// The previous render nodes, kept as the diff snapshot (and its allocation reused).
    pub(super) previous: Vec<RenderNode>,
    pub(super) primitives: Vec<crate::flatten::RenderPrimitive>,
    pub(super) prim_table: PrimTable,
    pub(super) nodes: NodeTable,
    pub(super) instancing: HashMap<u32, Arc<[Affine3A]>>,
    pub(super) lights: Vec<LightInstance>,
    pub(super) cameras: Vec<CameraInstance>,
    /// Per material: TLAS instance-flag class (see `material_class`).
    pub(super) material_class: Vec<u8>,
    /// What is rendered of each material and of the lights, as of the last diff.
    pub(super) material_snapshot: Vec<Vec<u8>>,
    pub(super) light_snapshot: Vec<u8>,
    /// Generated normals/tangents, kept across flattenings while the geometry is unchanged.
    pub(super) generated: HashMap<(PrimitiveKey, u32), Arc<PrimitiveGeometry>>,
    pub(super) dirty: DirtyFlags,
    /// Nodes whose local transform or visibility changed since the last world update.
    pub(super) dirty_nodes: Vec<u32>,
    pub(super) dirty_node_marks: Vec<bool>,
    pub(super) flattened_scene: Option<usize>,
    /// Per-thread traversal buffers, reused between flattenings.
    pub(super) traversal_pool: Vec<GroupOutput>,
    /// Per-task buffers of the parallel world update, reused between updates.
    pub(super) walk_pool: Vec<super::transform::Walked>,
    /// Skins and morph targets: deformations, joint matrices, weights.
    pub(crate) deform: DeformState,
}

impl Flattened {
    pub fn registry(&self) -> &RenderNodeRegistry {
        &self.registry
    }
    pub fn render_nodes(&self) -> &[RenderNode] {
        self.registry.render_nodes()
    }
    pub fn primitives(&self) -> &[crate::flatten::RenderPrimitive] {
        &self.primitives
    }
    pub fn lights(&self) -> &[LightInstance] {
        &self.lights
    }
    pub fn cameras(&self) -> &[CameraInstance] {
        &self.cameras
    }
    pub fn nodes(&self) -> &NodeTable {
        &self.nodes
    }
    pub fn prim_table(&self) -> &PrimTable {
        &self.prim_table
    }
    pub fn scene_index(&self) -> Option<usize> {
        self.flattened_scene
    }
    pub fn dirty(&self) -> &DirtyFlags {
        &self.dirty
    }
    pub fn dirty_mut(&mut self) -> &mut DirtyFlags {
        &mut self.dirty
    }
    pub fn dirty_nodes(&self) -> &[u32] {
        &self.dirty_nodes
    }
    pub fn generated(&self, key: &(PrimitiveKey, u32)) -> Option<&Arc<PrimitiveGeometry>> {
        self.generated.get(key)
    }

    /// Records that a node's local transform or visibility changed in the document
    /// (`node_count` nodes now).
    pub fn mark_node_dirty(&mut self, node: usize, node_count: usize) {
        if self.dirty_node_marks.len() < node_count {
            self.dirty_node_marks.resize(node_count, false);
        }
        if !self.dirty_node_marks[node] {
            self.dirty_node_marks[node] = true;
            self.dirty_nodes.push(node as u32);
        }
    }

    /// Hands the accumulated dirty flags out and starts clean.
    pub fn take_dirty(&mut self) -> DirtyFlags {
        let len = self.registry.len();
        let mut fresh = DirtyFlags::default();
        fresh.ssbo.resize(len);
        fresh.tlas.resize(len);
        fresh.ssbo.clear();
        fresh.tlas.clear();
        fresh.deformed.resize(self.deform.count());
        fresh.deformed.clear();
        std::mem::replace(&mut self.dirty, fresh)
    }

    /// A node appended to the document (no mesh, so no render node): its derived entries,
    /// so that the fast path can walk it without a full flattening.
    pub fn node_appended(&mut self, world: &Affine3A, parent: Option<usize>, in_scene: bool) {
        let visible = parent.is_none_or(|p| self.nodes.visible(p));
        self.nodes.world.push(Affine::from_affine3a(world));
        self.nodes.parent.push(parent.map_or(NONE, |p| p as u32));
        self.nodes.mesh.push(NONE);
        self.nodes.skin.push(NONE);
        self.nodes.flags.push(if in_scene {
            IN_SCENE | if visible { VISIBLE } else { 0 }
        } else {
            0
        });
        self.registry
            .node_start
            .push(self.registry.nodes.len() as u32);
        self.registry.node_count.push(0);
    }

    /// The last appended nodes were removed again: only the first `node_count` remain.
    pub fn nodes_truncated(&mut self, node_count: usize) {
        self.nodes.world.truncate(node_count);
        self.nodes.parent.truncate(node_count);
        self.nodes.mesh.truncate(node_count);
        self.nodes.skin.truncate(node_count);
        self.nodes.flags.truncate(node_count);
        self.registry.node_start.truncate(node_count);
        self.registry.node_count.truncate(node_count);
        self.dirty_node_marks.truncate(node_count);
    }

    /// A node's parent changed without a re-flattening (both in the flattened scene).
    pub fn set_parent(&mut self, node: usize, parent: Option<usize>) {
        self.nodes.parent[node] = parent.map_or(NONE, |p| p as u32);
    }

    /// A material's rendered values changed outside a flattening (pose): marks it, and
    /// keeps the snapshot equal to what is rendered so the next diff does not mark it again.
    pub fn material_changed(&mut self, index: usize, material: &doc::Material) {
        if let Some(snapshot) = self.material_snapshot.get_mut(index) {
            *snapshot = serde_json::to_vec(material).unwrap_or_default();
        }
        self.dirty.mark_material(index as u32);
    }

    /// A material of `doc` was edited: refreshes its snapshot and instance-flag class,
    /// marks it for upload, and marks the TLAS instances of its render nodes when the class
    /// (opaque / no-cull) changed. No traversal.
    pub fn material_edited(&mut self, doc: &doc::Root, material: usize) {
        self.material_changed(material, &doc.materials[material]);
        let class = super::parse::material_class(doc, material as u32);
        if self.material_class.get(material) != Some(&class) {
            if let Some(slot) = self.material_class.get_mut(material) {
                *slot = class;
            }
            for (i, rn) in self.registry.nodes.iter().enumerate() {
                if rn.material == material as u32 {
                    self.dirty.tlas.insert(i as u32);
                }
            }
        }
    }

    /// The rendered lights changed outside a flattening (pose), as for materials.
    pub fn lights_changed(&mut self, render_doc: &doc::Root) {
        self.light_snapshot = crate::anim::light_defs(render_doc);
        self.dirty.lights = true;
    }

    /// Records that a node's morph weights may have changed (pose or edit).
    pub fn mark_weights_dirty(&mut self, src: &Source, node: usize) {
        (self.deform).mark_weights_dirty(src, &self.primitives, node, &mut self.dirty);
    }

    /// After a full flattening: rebuilds the deformations and diffs them.
    pub(super) fn rebuild_deformations(&mut self, src: &Source) -> crate::error::Result<()> {
        let view = Derived {
            render_nodes: &self.registry.nodes,
            primitives: &self.primitives,
            nodes: &self.nodes,
        };
        self.deform.rebuild(src, &view, &mut self.dirty)
    }

    /// After the fast path: recomputes the skins whose joints moved.
    pub(super) fn refresh_moved_skins(&mut self, src: &Source) {
        (self.deform).refresh_moved_skins(src, &self.nodes, &mut self.dirty);
    }
}
