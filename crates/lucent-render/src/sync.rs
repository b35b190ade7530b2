//! The one sync path: [`GpuScene::update_scene_changes`] consumes the scene's dirty flags and
//! uploads exactly what they name.
//!
//! Order: geometry + BLAS (primitives changed) → deformed resources (re-created when the
//! primitives or the deformation list changed) → render-node SSBO (surgical or full) →
//! materials (surgical per changed material, full when the count changed) → lights → scene
//! table (when an address or count changed) → deformation pass (joint matrices and weights of
//! the dirty deformations, compute dispatch, BLAS refit/rebuild, one submission) → TLAS
//! (rewrite/build/refit, see [`crate::accel::TlasState`]).

use lucent_scene::{DirtyFlags, Scene};
use lucent_vk::Context;
use serde::Serialize;

use crate::accel::{BlasRefs, BlasSet, TlasOp};
use crate::deform::{BlasRule, DeformPipeline, Deformer};
use crate::error::Result;
use crate::gpu_scene::deformed_blas_addresses;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::{GltfRenderNode, GltfSceneTable};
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
    /// Deformations dispatched (the dirty ones; all when they were re-created).
    pub deformed: usize,
    /// Vertices those deformations wrote.
    pub deformed_vertices: u64,
    /// Deformed BLAS refit (mode UPDATE).
    pub deformed_blas_refit: usize,
    /// Deformed BLAS built or rebuilt (first build, or past the refit limit).
    pub deformed_blas_rebuilt: usize,
    /// Joint-matrix and morph-weight bytes uploaded.
    pub deform_upload_bytes: u64,
    /// Deformed resources were re-created (the deformation list or the geometry changed).
    pub deformations_recreated: bool,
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
        self.staged_bytes == 0
            && self.tlas_op == TlasOp::None
            && self.blas_built == 0
            && self.deformed == 0
    }
}

/// Fold node edits the scene has not applied yet into its render nodes, lights and cameras.
pub(crate) fn apply_pending_node_edits(scene: &mut Scene) {
    if !scene.dirty_nodes().is_empty() {
        scene.update_world_matrices();
    }
}

/// What a sync replaced but may not free yet: until the TLAS has been rebuilt against the new
/// BLAS (and the scene table points at the new primitive table), the old ones are still
/// referenced by the GPU's structures.
pub(crate) enum Retired {
    Geometry(GeometryBuffers),
    Blas(BlasSet),
    /// Deformed vertices and BLAS (the TLAS and the primitive table may reference them).
    Deform(Box<Deformer>),
}

impl Retired {
    pub(crate) fn destroy(self, ctx: &Context) {
        match self {
            Retired::Geometry(g) => g.destroy(ctx),
            Retired::Blas(b) => b.destroy(ctx),
            Retired::Deform(d) => (*d).destroy(ctx),
        }
    }
}

/// Everything marked changed: what a sync after a failed one must redo.
fn everything(scene: &Scene) -> DirtyFlags {
    let n = scene.render_nodes().len();
    let mut d = DirtyFlags::default();
    d.ssbo.set_all(n);
    d.tlas.set_all(n);
    d.materials = true;
    d.changed_materials = (0..scene.model().doc.materials.len() as u32).collect();
    d.lights = true;
    d.primitives = true;
    d.deformations = true;
    d.deformed.set_all(scene.deformations().len());
    d
}

#[cfg(test)]
thread_local! {
    /// Unit tests make the sync fail at a named step.
    pub(crate) static FAIL_AT: std::cell::Cell<Option<&'static str>> =
        const { std::cell::Cell::new(None) };
}

/// A point where a sync can fail in tests (`FAIL_AT`); nothing outside them.
fn checkpoint(step: &'static str) -> Result<()> {
    #[cfg(test)]
    if FAIL_AT.with(|f| f.get()) == Some(step) {
        FAIL_AT.with(|f| f.set(None));
        return Err(crate::RenderError::Limit(format!(
            "injected failure at {step}"
        )));
    }
    let _ = step;
    Ok(())
}

impl GpuScene {
    /// Consume `scene.take_dirty()` and bring the GPU mirror up to date. Node edits not yet
    /// folded into the render nodes (`set_node_trs` & co. without
    /// [`Scene::update_world_matrices`]) are applied first: the mirror always follows the
    /// model.
    ///
    /// Nothing the GPU may still reference is freed before its replacement is in place: new
    /// geometry and BLAS are built while the old ones live, and the old ones are destroyed only
    /// once this sync has rebuilt the TLAS against the new ones. If a sync fails, the old ones
    /// stay alive, pending uploads are dropped, renderers refuse the mirror
    /// ([`GpuScene::check_usable`]) and the next sync redoes everything.
    pub fn update_scene_changes(&mut self, ctx: &Context, scene: &mut Scene) -> Result<SyncReport> {
        apply_pending_node_edits(scene);
        let mut dirty = scene.take_dirty();
        if self.failed_sync.is_some() {
            dirty = everything(scene);
            // The table copy may name what never reached the GPU.
            self.table = GltfSceneTable::default();
        }
        let staged_before = self.uploader.stats().bytes;
        let mut report = SyncReport::default();
        if let Err(e) = self.sync(ctx, scene, &dirty, &mut report) {
            self.uploader.discard_pending();
            self.failed_sync = Some(e.to_string());
            return Err(e);
        }
        self.failed_sync = None;
        // The TLAS no longer references the old BLAS, nor the scene table the old geometry.
        for r in self.retired.drain(..) {
            r.destroy(ctx);
        }
        report.staged_bytes = self.uploader.stats().bytes - staged_before;
        if self.options.validate_after_sync {
            report.mismatches = self.check(ctx, scene, "update_scene_changes");
        }
        Ok(report)
    }

    fn sync(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        dirty: &DirtyFlags,
        report: &mut SyncReport,
    ) -> Result<()> {
        if dirty.primitives {
            self.rebuild_geometry(ctx, scene, report)?;
        }
        checkpoint("after geometry")?;
        let recreate = dirty.primitives
            || dirty.deformations
            || self.deform.as_ref().map_or(0, |d| d.len()) != scene.deformations().len();
        if recreate {
            self.rebuild_deformations(ctx, scene)?;
            report.deformations_recreated = true;
        }
        // New deformations change which primitive entry render nodes read.
        let mut all_nodes = lucent_scene::DirtySet::default();
        let ssbo = if recreate {
            all_nodes.set_all(scene.render_nodes().len());
            &all_nodes
        } else {
            &dirty.ssbo
        };
        self.sync_render_nodes(ctx, scene, ssbo, report)?;
        if dirty.materials {
            let r =
                self.materials
                    .sync(ctx, &mut self.uploader, scene, &dirty.changed_materials)?;
            report.material_entries = r.entries;
            report.material_bytes = r.bytes;
            report.textures_rebuilt = r.textures_rebuilt;
            if r.textures_rebuilt {
                self.texture_generation = crate::gpu_scene::next_texture_generation();
            }
        }
        if dirty.lights || self.lights.len() != scene.lights().len() {
            let data = lights::gpu_lights(scene);
            self.lights.resize(ctx, data.len())?;
            report.light_bytes = self.lights.write(ctx, &mut self.uploader, 0, &data)?;
            report.light_entries = data.len();
            self.light_mirror = data;
        }
        report.scene_table_written = self.write_scene_table(ctx, scene)?;
        // The deformation pass reads what was just staged. Without one, the TLAS's submission
        // (or, without ray tracing, the flush at the end) carries these copies: one wait per
        // sync instead of two.
        if self.deform.is_some() {
            self.uploader.flush(ctx)?;
        }
        let deformed = &dirty.deformed;
        let list: Option<Vec<u32>> = (!recreate && !deformed.is_all()).then(|| {
            let n = scene.deformations().len() as u32;
            deformed
                .sorted_indices()
                .into_iter()
                .filter(|&d| d < n)
                .collect()
        });
        if let (Some(d), Some(pipe)) = (&mut self.deform, &self.deform_pipeline) {
            let rule = BlasRule {
                max_refits: self.options.max_blas_refits_before_rebuild,
            };
            let r = d.run(
                ctx,
                &mut self.uploader,
                scene,
                pipe,
                list.as_deref(),
                rule,
                self.phase_times.as_mut(),
            )?;
            report.deformed = r.deformed;
            report.deformed_vertices = r.vertices;
            report.deformed_blas_refit = r.blas_refit;
            report.deformed_blas_rebuilt = r.blas_rebuilt;
            report.deform_upload_bytes = r.upload_bytes;
        }
        checkpoint("before tlas")?;

        if let Some(rt) = &mut self.rt {
            let changed: &[u32] = if dirty.materials {
                &dirty.changed_materials
            } else {
                &[]
            };
            let deformed = deformed_blas_addresses(self.deform.as_ref());
            let started = std::time::Instant::now();
            let r = rt.tlas.sync(
                ctx,
                &mut self.uploader,
                scene,
                &BlasRefs {
                    shared: &rt.blas,
                    deformed: &deformed,
                    contents_changed: report.deformed_blas_refit + report.deformed_blas_rebuilt > 0,
                },
                &[&dirty.tlas, &dirty.ssbo],
                changed,
                dirty.primitives || recreate,
                self.options.max_refits_before_rebuild,
            )?;
            if let Some(t) = &mut self.phase_times {
                t.tlas_ms = started.elapsed().as_secs_f64() * 1e3;
            }
            report.tlas_instances = r.written;
            report.tlas_instance_bytes = r.bytes;
            report.tlas_op = r.op;
        }
        self.uploader.flush(ctx)?;
        Ok(())
    }

    /// New vertex buffers, primitive table and BLAS, built while the old ones live; the old
    /// ones are retired, not freed: the TLAS and the scene table still reference them.
    fn rebuild_geometry(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        report: &mut SyncReport,
    ) -> Result<()> {
        self.uploader.flush(ctx)?;
        let geometry = GeometryBuffers::build(ctx, &mut self.uploader, scene)?;
        let old = std::mem::replace(&mut self.geometry, geometry);
        self.retired.push(Retired::Geometry(old));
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
            let old = std::mem::replace(&mut rt.blas, blas);
            self.retired.push(Retired::Blas(old));
        }
        Ok(())
    }

    /// New deformed buffers, jobs and BLAS for the scene's deformations (none when it has
    /// none), their primitive-table entries written; the old ones are retired (the TLAS may
    /// reference their BLAS until it is rebuilt). The deformation pass runs later in the sync.
    fn rebuild_deformations(&mut self, ctx: &Context, scene: &Scene) -> Result<()> {
        if !scene.deformations().is_empty() && self.deform_pipeline.is_none() {
            self.deform_pipeline = Some(DeformPipeline::new(ctx)?);
        }
        let fresh = Deformer::build(
            ctx,
            &mut self.uploader,
            scene,
            &self.geometry,
            self.options.deformed_blas_fast_trace,
        )?;
        let records = fresh.as_ref().map_or(&[][..], |d| d.records()).to_vec();
        if let Some(old) = std::mem::replace(&mut self.deform, fresh) {
            self.retired.push(Retired::Deform(Box::new(old)));
        }
        self.geometry
            .set_deformed_records(ctx, &mut self.uploader, &records)?;
        Ok(())
    }

    /// Surgical upload of the dirty render nodes, or a full one when the buffer was re-created
    /// or the set is all-dirty. A count that changed by appending or cutting the last entries
    /// (duplicate and its undo) comes with exactly the new indices marked; any other count
    /// change marks the set all-dirty (`DirtySet::resize`).
    fn sync_render_nodes(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        dirty: &lucent_scene::DirtySet,
        report: &mut SyncReport,
    ) -> Result<()> {
        let nodes = scene.render_nodes();
        let recreated = self.render_nodes.resize(ctx, nodes.len())?;
        if recreated || dirty.is_all() {
            let all = GltfRenderNode::all_for_scene(scene);
            report.render_node_bytes = self.render_nodes.write(ctx, &mut self.uploader, 0, &all)?;
            report.render_node_entries = all.len();
            report.render_nodes_full = true;
            return Ok(());
        }
        for i in dirty.sorted_indices() {
            let i = i as usize;
            let Some(entry) = GltfRenderNode::for_scene(scene, i) else {
                continue;
            };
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
        let bytes = match indices {
            None => {
                let all = GltfRenderNode::all_for_scene(scene);
                self.render_nodes.write(ctx, &mut self.uploader, 0, &all)?
            }
            Some(list) => {
                let mut b = 0;
                for &i in list {
                    let Some(e) = GltfRenderNode::for_scene(scene, i as usize) else {
                        continue;
                    };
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

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use lucent_scene::Scene;

    use super::FAIL_AT;
    use crate::gpu_scene::{GpuScene, GpuSceneOptions};
    use crate::sync::Retired;

    /// Switch the first primitive of the first mesh between triangles and points (new
    /// render-primitive content: geometry and BLAS are rebuilt).
    fn flip_first_primitive(scene: &mut Scene) {
        let mut doc = serde_json::to_value(&scene.model().doc).unwrap();
        let mode = &mut doc["meshes"][0]["primitives"][0]["mode"];
        *mode = serde_json::json!(if *mode == serde_json::json!(0) { 4 } else { 0 });
        scene.model_mut().doc = serde_json::from_value(doc).unwrap();
        scene.parse_scene().unwrap();
    }

    /// Addresses of every acceleration structure the mirror keeps alive, asked of the driver.
    fn live_blas(ctx: &lucent_vk::Context, gpu: &GpuScene) -> HashSet<u64> {
        let rt = gpu.rt.as_ref().unwrap();
        let mut sets = vec![&rt.blas];
        sets.extend(gpu.retired.iter().filter_map(|r| match r {
            Retired::Blas(b) => Some(b),
            Retired::Geometry(_) | Retired::Deform(_) => None,
        }));
        sets.iter()
            .flat_map(|s| s.structures())
            .map(|(_, s)| s.query_address(ctx).unwrap())
            .collect()
    }

    #[test]
    fn a_failed_sync_never_leaves_the_tlas_on_freed_blas_and_the_next_one_recovers() {
        let ctx = lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
            "lucent-render-unit",
        ));
        assert!(ctx.ray_tracing(), "lavapipe has ray tracing");
        let mut scene = Scene::new(lucent_scene::demo::demo_model()).unwrap();
        let options = GpuSceneOptions {
            validate_after_sync: false,
            ..Default::default()
        };
        let mut gpu = GpuScene::with_options(&ctx, &mut scene, options).unwrap();
        for step in ["after geometry", "before tlas"] {
            flip_first_primitive(&mut scene);
            FAIL_AT.with(|f| f.set(Some(step)));
            let err = gpu.update_scene_changes(&ctx, &mut scene);
            assert!(err.is_err(), "{step}: the injected failure surfaces");
            // Every BLAS the instance buffer on the GPU references is still alive.
            let live = live_blas(&ctx, &gpu);
            for (i, inst) in gpu.read_tlas_instances(&ctx).unwrap().iter().enumerate() {
                assert!(
                    inst.blas_address == 0 || live.contains(&inst.blas_address),
                    "{step}: instance {i} references freed BLAS {:#x}",
                    inst.blas_address
                );
            }
            assert!(gpu.check_usable().is_err(), "{step}: renderers refuse");
            // The next sync (nothing new to do as far as the scene knows) redoes everything.
            let report = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
            assert!(report.blas_built > 0, "{step}: BLAS rebuilt: {report:?}");
            gpu.check_usable().unwrap();
            assert!(gpu.retired.is_empty(), "{step}: replaced BLAS freed");
            let m = gpu.validate(&ctx, &scene).unwrap();
            assert!(m.is_empty(), "{step}: {m:?}");
        }
        gpu.destroy(&ctx);
        lucent_vk::testing::finish_clean(ctx);
    }
}
