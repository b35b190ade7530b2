//! The one sync path: [`GpuScene::update_scene_changes`] consumes the scene's dirty flags and
//! uploads exactly what they name.
//!
//! Order: geometry + BLAS (primitives changed) → render-node SSBO (surgical or full) →
//! materials (surgical per changed material, full when the count changed) → lights → scene
//! table (when an address or count changed) → TLAS (rewrite/build/refit, see
//! [`crate::accel::TlasState`]).

use lucent_scene::Scene;
use lucent_vk::Context;
use serde::Serialize;

use crate::accel::{BlasSet, TlasOp};
use crate::error::Result;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::GltfRenderNode;
use crate::lights;
use crate::validate::Mismatch;
use crate::vertex::GeometryBuffers;

/// What one sync uploaded and built, per category.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SyncReport {
    /// Render-node SSBO entries written.
    pub render_node_entries: usize,
    /// Bytes of those entries (`entries × size_of::<GltfRenderNode>()`).
    pub render_node_bytes: u64,
    /// The render-node SSBO was uploaded whole (count changed or all dirty).
    pub render_nodes_full: bool,
    /// TLAS instances written.
    pub tlas_instances: usize,
    /// Bytes of those instances.
    pub tlas_instance_bytes: u64,
    /// What happened to the TLAS.
    pub tlas_op: TlasOp,
    /// BLAS built (only when primitives changed).
    pub blas_built: usize,
    /// Vertex/index bytes uploaded (only when primitives changed).
    pub geometry_bytes: u64,
    /// Material entries written.
    pub material_entries: usize,
    /// Bytes of those entries.
    pub material_bytes: u64,
    /// Textures were rebuilt (descriptor arrays must be rewritten).
    pub textures_rebuilt: bool,
    /// Light entries written.
    pub light_entries: usize,
    /// Bytes of those entries.
    pub light_bytes: u64,
    /// The scene table was rewritten (an address or count changed).
    pub scene_table_written: bool,
    /// Every byte that went through the staging buffer in this sync.
    pub staged_bytes: u64,
    /// Mismatches found by the validator when it ran after the sync (empty otherwise).
    pub mismatches: Vec<Mismatch>,
}

impl SyncReport {
    /// True when nothing was uploaded or built.
    pub fn is_noop(&self) -> bool {
        self.staged_bytes == 0 && self.tlas_op == TlasOp::None && self.blas_built == 0
    }
}

/// Fold node edits the scene has not applied yet into its render nodes, lights and cameras.
pub(crate) fn apply_pending_node_edits(scene: &mut Scene) {
    if !scene.dirty_nodes().is_empty() {
        scene.update_world_matrices();
    }
}

impl GpuScene {
    /// Consume `scene.take_dirty()` and bring the GPU mirror up to date. Node edits not yet
    /// folded into the render nodes (`set_node_trs` & co. without
    /// [`Scene::update_world_matrices`]) are applied first: the mirror always follows the
    /// model.
    pub fn update_scene_changes(&mut self, ctx: &Context, scene: &mut Scene) -> Result<SyncReport> {
        apply_pending_node_edits(scene);
        let dirty = scene.take_dirty();
        let staged_before = self.uploader.stats().bytes;
        let mut report = SyncReport::default();

        if dirty.primitives {
            self.rebuild_geometry(ctx, scene, &mut report)?;
        }
        self.sync_render_nodes(ctx, scene, &dirty.ssbo, &mut report)?;
        if dirty.materials {
            let r = self.materials.sync(
                ctx,
                &mut self.uploader,
                scene.model(),
                &dirty.changed_materials,
            )?;
            report.material_entries = r.entries;
            report.material_bytes = r.bytes;
            report.textures_rebuilt = r.textures_rebuilt;
        }
        if dirty.lights || self.lights.len() != scene.lights().len() {
            let data = lights::gpu_lights(scene);
            self.lights.resize(ctx, data.len())?;
            report.light_bytes = self.lights.write(ctx, &mut self.uploader, 0, &data)?;
            report.light_entries = data.len();
        }
        report.scene_table_written = self.write_scene_table(ctx, scene)?;
        self.uploader.flush(ctx)?;

        if let Some(rt) = &mut self.rt {
            let changed: &[u32] = if dirty.materials {
                &dirty.changed_materials
            } else {
                &[]
            };
            let r = rt.tlas.sync(
                ctx,
                &mut self.uploader,
                scene,
                &rt.blas,
                &[&dirty.tlas, &dirty.ssbo],
                changed,
                dirty.primitives,
                self.options.max_refits_before_rebuild,
            )?;
            report.tlas_instances = r.written;
            report.tlas_instance_bytes = r.bytes;
            report.tlas_op = r.op;
        }
        report.staged_bytes = self.uploader.stats().bytes - staged_before;
        if self.options.validate_after_sync {
            report.mismatches = self.check(ctx, scene, "update_scene_changes");
        }
        Ok(report)
    }

    /// New vertex buffers, primitive table and BLAS. The old ones are destroyed first: every
    /// submission of the mirror has completed (each waits for its fence).
    fn rebuild_geometry(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        report: &mut SyncReport,
    ) -> Result<()> {
        self.uploader.flush(ctx)?;
        let geometry = GeometryBuffers::build(ctx, &mut self.uploader, scene)?;
        std::mem::replace(&mut self.geometry, geometry).destroy(ctx);
        report.geometry_bytes = self.geometry.bytes();
        self.uploader.flush(ctx)?;
        if let Some(rt) = &mut self.rt {
            let blas = BlasSet::build(
                ctx,
                &self.geometry,
                self.options.blas_scratch_budget,
                self.options.compact_blas,
            )?;
            report.blas_built = blas.built();
            std::mem::replace(&mut rt.blas, blas).destroy(ctx);
        }
        Ok(())
    }

    /// Surgical upload of the dirty render nodes, or a full one when the buffer was re-created,
    /// the count changed or the set is all-dirty.
    fn sync_render_nodes(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        dirty: &lucent_scene::DirtySet,
        report: &mut SyncReport,
    ) -> Result<()> {
        let nodes = scene.render_nodes();
        let count_changed = nodes.len() != self.render_nodes.len();
        let recreated = self.render_nodes.resize(ctx, nodes.len())?;
        if count_changed || recreated || dirty.is_all() {
            let all: Vec<GltfRenderNode> =
                nodes.iter().map(GltfRenderNode::from_render_node).collect();
            report.render_node_bytes = self.render_nodes.write(ctx, &mut self.uploader, 0, &all)?;
            report.render_node_entries = all.len();
            report.render_nodes_full = true;
            return Ok(());
        }
        for i in dirty.sorted_indices() {
            let i = i as usize;
            let Some(rn) = nodes.get(i) else { continue };
            let entry = GltfRenderNode::from_render_node(rn);
            report.render_node_bytes +=
                self.render_nodes
                    .write(ctx, &mut self.uploader, i, &[entry])?;
            report.render_node_entries += 1;
        }
        Ok(())
    }

    /// Upload every render node (used by the benchmark to time a full upload).
    pub(crate) fn upload_render_nodes(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        indices: Option<&[u32]>,
    ) -> Result<u64> {
        let nodes = scene.render_nodes();
        let bytes = match indices {
            None => {
                let all: Vec<GltfRenderNode> =
                    nodes.iter().map(GltfRenderNode::from_render_node).collect();
                self.render_nodes.write(ctx, &mut self.uploader, 0, &all)?
            }
            Some(list) => {
                let mut b = 0;
                for &i in list {
                    let e = GltfRenderNode::from_render_node(&nodes[i as usize]);
                    b += self
                        .render_nodes
                        .write(ctx, &mut self.uploader, i as usize, &[e])?;
                }
                b
            }
        };
        self.uploader.flush(ctx)?;
        Ok(bytes)
    }
}
