//! [`GpuScene`]: the GPU mirror of a [`Scene`] — what it owns, how it is built and destroyed.
//! Keeping it in sync is `sync.rs`; checking it is `validate.rs`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use lucent_scene::Scene;
use lucent_vk::{vk, Buffer, Context, StagingUploader};

use crate::accel::{BlasRefs, BlasSet, TlasState};
use crate::buffers::{self, GpuArray};
use crate::deform::{BlasRule, DeformPipeline, Deformer, PhaseTimes};
use crate::error::{RenderError, Result};
use crate::gpu_types::{
    GltfLight, GltfMaterial, GltfRenderNode, GltfSceneTable, SCENE_TABLE_CONSTANTS_OFFSET,
};
use crate::lights;
use crate::materials::Materials;
use crate::probe::TlasProbe;
use crate::sync::Retired;
use crate::textures::TextureBinding;
use crate::vertex::GeometryBuffers;

/// Tunables of the mirror.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuSceneOptions {
    /// Refits in a row before the TLAS is rebuilt (refits degrade trace performance).
    pub max_refits_before_rebuild: u32,
    /// Run [`GpuScene::validate`] after building and after every sync, log mismatches and
    /// `debug_assert!` that there are none. On by default in debug builds.
    pub validate_after_sync: bool,
    /// Upper bound of the shared BLAS scratch buffer.
    pub blas_scratch_budget: u64,
    /// Compact the BLAS (geometry is static).
    pub compact_blas: bool,
    /// Size of the staging buffer.
    pub staging_capacity: u64,
    /// Refits in a row after which a deformed BLAS is rebuilt on its next change (see the
    /// crate README for the measurement behind the default).
    pub max_blas_refits_before_rebuild: u32,
    /// Build deformed BLAS with `PREFER_FAST_TRACE` (otherwise `PREFER_FAST_BUILD`, which
    /// makes their per-frame refits and rebuilds cheaper and tracing them slower).
    pub deformed_blas_fast_trace: bool,
}

impl Default for GpuSceneOptions {
    fn default() -> Self {
        Self {
            max_refits_before_rebuild: 16,
            validate_after_sync: cfg!(debug_assertions),
            blas_scratch_budget: 32 << 20,
            compact_blas: true,
            staging_capacity: 16 << 20,
            max_blas_refits_before_rebuild: DEFAULT_BLAS_REFITS,
            deformed_blas_fast_trace: true,
        }
    }
}

/// Default of [`GpuSceneOptions::max_blas_refits_before_rebuild`].
pub const DEFAULT_BLAS_REFITS: u32 = 8;

/// Acceleration structures (only on contexts with ray tracing).
pub(crate) struct RtState {
    pub blas: BlasSet,
    pub tlas: TlasState,
}

/// The GPU mirror of a scene: vertex/index data and the primitive table, the render-node
/// SSBO, materials and textures, lights, the scene table of device addresses and, with ray
/// tracing, one BLAS per render primitive and the TLAS.
pub struct GpuScene {
    pub(crate) options: GpuSceneOptions,
    pub(crate) uploader: StagingUploader,
    pub(crate) geometry: GeometryBuffers,
    pub(crate) rt: Option<RtState>,
    pub(crate) render_nodes: GpuArray,
    pub(crate) materials: Materials,
    pub(crate) lights: GpuArray,
    /// What `lights` holds (the rasterizer plans its shadow maps from it).
    pub(crate) light_mirror: Vec<GltfLight>,
    pub(crate) scene_table: Buffer,
    pub(crate) table: GltfSceneTable,
    /// Deformed geometry (`None` while the scene has no deformations).
    pub(crate) deform: Option<Deformer>,
    /// The deformation pipeline, made with the first deformations.
    pub(crate) deform_pipeline: Option<DeformPipeline>,
    /// Phase times of the last sync, recorded only while `Some` (the benchmark).
    pub(crate) phase_times: Option<PhaseTimes>,
    /// The validator's ray-query probe, made on first use (`None` inside: no ray queries).
    pub(crate) probe: OnceLock<Option<TlasProbe>>,
    /// Replaced geometry and BLAS the GPU may still reference (freed by the next sync that
    /// completes).
    pub(crate) retired: Vec<Retired>,
    /// Why the last sync failed; the next one redoes everything.
    pub(crate) failed_sync: Option<String>,
    /// Identity of the texture array (see [`GpuScene::texture_generation`]).
    pub(crate) texture_generation: u64,
}

/// The BLAS address of every deformation (0 for those without), by deformation index.
pub(crate) fn deformed_blas_addresses(deform: Option<&Deformer>) -> Vec<u64> {
    deform.map_or_else(Vec::new, |d| {
        (0..d.len()).map(|i| d.blas_address(i)).collect()
    })
}

/// Source of texture generations: unique in the process, never reused.
static TEXTURE_GENERATIONS: AtomicU64 = AtomicU64::new(1);

pub(crate) fn next_texture_generation() -> u64 {
    TEXTURE_GENERATIONS.fetch_add(1, Ordering::Relaxed)
}

/// What [`GpuScene::new`] has created so far, so a failure half-way frees it all.
#[derive(Default)]
struct Partial {
    uploader: Option<StagingUploader>,
    geometry: Option<GeometryBuffers>,
    blas: Option<BlasSet>,
    tlas: Option<TlasState>,
    render_nodes: Option<GpuArray>,
    materials: Option<Materials>,
    lights: Option<GpuArray>,
    light_mirror: Vec<GltfLight>,
    scene_table: Option<Buffer>,
    deform: Option<Deformer>,
    deform_pipeline: Option<DeformPipeline>,
}

impl Partial {
    fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        if let Some(u) = self.uploader {
            u.destroy(ctx);
        }
        if let Some(x) = self.tlas {
            x.destroy(ctx);
        }
        if let Some(x) = self.blas {
            x.destroy(ctx);
        }
        if let Some(x) = self.geometry {
            x.destroy(ctx);
        }
        if let Some(x) = self.render_nodes {
            x.destroy(ctx);
        }
        if let Some(x) = self.materials {
            x.destroy(ctx);
        }
        if let Some(x) = self.lights {
            x.destroy(ctx);
        }
        if let Some(x) = self.scene_table {
            x.destroy(ctx);
        }
        if let Some(x) = self.deform {
            x.destroy(ctx);
        }
        if let Some(x) = self.deform_pipeline {
            x.destroy(ctx);
        }
    }
}

impl GpuScene {
    /// Build the whole mirror of `scene` with default options. Pending node edits are applied
    /// ([`Scene::update_world_matrices`]) and the dirty flags taken (everything is uploaded
    /// anyway).
    pub fn new(ctx: &Context, scene: &mut Scene) -> Result<Self> {
        Self::with_options(ctx, scene, GpuSceneOptions::default())
    }

    /// Build the whole mirror of `scene`.
    pub fn with_options(
        ctx: &Context,
        scene: &mut Scene,
        options: GpuSceneOptions,
    ) -> Result<Self> {
        let mut parts = Partial::default();
        match Self::build(ctx, scene, options, &mut parts) {
            Ok(()) => {}
            Err(e) => {
                parts.destroy(ctx);
                return Err(e);
            }
        }
        let rt = match (parts.blas, parts.tlas) {
            (Some(blas), Some(tlas)) => Some(RtState { blas, tlas }),
            _ => None,
        };
        let mut me = Self {
            options,
            uploader: parts.uploader.expect("built"),
            geometry: parts.geometry.expect("built"),
            rt,
            render_nodes: parts.render_nodes.expect("built"),
            materials: parts.materials.expect("built"),
            lights: parts.lights.expect("built"),
            light_mirror: std::mem::take(&mut parts.light_mirror),
            scene_table: parts.scene_table.expect("built"),
            table: GltfSceneTable::default(),
            deform: parts.deform,
            deform_pipeline: parts.deform_pipeline,
            phase_times: None,
            probe: OnceLock::new(),
            retired: Vec::new(),
            failed_sync: None,
            texture_generation: next_texture_generation(),
        };
        if let Err(e) = me
            .write_scene_table(ctx, scene)
            .and_then(|_| Ok(me.uploader.flush(ctx)?))
        {
            me.destroy(ctx);
            return Err(e);
        }
        if options.validate_after_sync {
            me.check(ctx, scene, "GpuScene::new");
        }
        Ok(me)
    }

    fn build(
        ctx: &Context,
        scene: &mut Scene,
        options: GpuSceneOptions,
        parts: &mut Partial,
    ) -> Result<()> {
        // Everything is uploaded below: what changed before does not matter, but node edits
        // not yet folded into the render nodes do.
        crate::sync::apply_pending_node_edits(scene);
        scene.take_dirty();
        let up = parts
            .uploader
            .insert(StagingUploader::new(ctx, options.staging_capacity)?);
        let geometry = parts
            .geometry
            .insert(GeometryBuffers::build(ctx, up, scene)?);
        let nodes = scene.render_nodes();
        let rn = parts.render_nodes.insert(GpuArray::new(
            ctx,
            "render nodes",
            std::mem::size_of::<GltfRenderNode>() as u64,
            nodes.len(),
        )?);
        let entries: Vec<GltfRenderNode> = (0..nodes.len())
            .filter_map(|i| GltfRenderNode::for_scene(scene, i))
            .collect();
        rn.write(ctx, up, 0, &entries)?;
        parts.materials = Some(Materials::new(ctx, up, scene)?);
        let light_data = lights::gpu_lights(scene);
        let la = parts.lights.insert(GpuArray::new(
            ctx,
            "lights",
            std::mem::size_of::<GltfLight>() as u64,
            light_data.len(),
        )?);
        la.write(ctx, up, 0, &light_data)?;
        parts.light_mirror = light_data;
        let sheen = crate::sheen::sheen_albedo_table();
        let table = parts.scene_table.insert(buffers::create(
            ctx,
            "scene table",
            SCENE_TABLE_CONSTANTS_OFFSET + std::mem::size_of_val(sheen) as u64,
            buffers::array_usage(ctx) | vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?);
        up.write_pod(ctx, table, SCENE_TABLE_CONSTANTS_OFFSET, sheen)?;
        parts.deform = Deformer::build(ctx, up, scene, geometry, options.deformed_blas_fast_trace)?;
        if let Some(d) = &parts.deform {
            geometry.set_deformed_records(ctx, up, d.records())?;
        }
        // Vertex data must be on the GPU before the BLAS builds and the deformation read it.
        up.flush(ctx)?;
        if let Some(d) = &mut parts.deform {
            let pipe = parts.deform_pipeline.insert(DeformPipeline::new(ctx)?);
            let rule = BlasRule {
                max_refits: options.max_blas_refits_before_rebuild,
            };
            d.run(ctx, up, scene, pipe, None, rule, None)?;
        }
        if ctx.ray_tracing() {
            let blas = parts.blas.insert(BlasSet::build(
                ctx,
                geometry,
                options.blas_scratch_budget,
                options.compact_blas,
            )?);
            let tlas = parts.tlas.insert(TlasState::new(ctx)?);
            let none = lucent_scene::DirtySet::default();
            let deformed = deformed_blas_addresses(parts.deform.as_ref());
            tlas.sync(
                ctx,
                up,
                scene,
                &BlasRefs {
                    shared: blas,
                    deformed: &deformed,
                    contents_changed: true,
                },
                &[&none],
                &[],
                true,
                options.max_refits_before_rebuild,
            )?;
        }
        Ok(())
    }

    /// The scene table the model calls for now.
    pub(crate) fn expected_table(&self, scene: &Scene) -> GltfSceneTable {
        GltfSceneTable {
            render_nodes: self.render_nodes.address(),
            materials: self.materials.address(),
            lights: self.lights.address(),
            primitives: self.geometry.table_address(),
            render_node_count: scene.render_nodes().len() as u32,
            material_count: scene.model().doc.materials.len() as u32,
            light_count: scene.lights().len() as u32,
            // Render primitives, then one entry per deformation.
            primitive_count: (scene.render_primitives().len() + scene.deformations().len()) as u32,
            sheen_albedo: self.scene_table.device_address().unwrap_or(0)
                + SCENE_TABLE_CONSTANTS_OFFSET,
            _pad: [0; 2],
        }
    }

    /// Queue the scene table if it changed; returns whether it was written.
    pub(crate) fn write_scene_table(&mut self, ctx: &Context, scene: &Scene) -> Result<bool> {
        let t = self.expected_table(scene);
        if t == self.table {
            return Ok(false);
        }
        self.uploader.write_pod(ctx, &self.scene_table, 0, &[t])?;
        self.table = t;
        Ok(true)
    }

    /// Validate and report (see [`GpuSceneOptions::validate_after_sync`]).
    pub(crate) fn check(&self, ctx: &Context, scene: &Scene, when: &str) -> Vec<crate::Mismatch> {
        let found = match self.validate(ctx, scene) {
            Ok(m) => m,
            Err(e) => vec![crate::Mismatch::readback(e.to_string())],
        };
        for m in &found {
            tracing::error!("GPU sync mismatch after {when}: {m}");
        }
        debug_assert!(
            found.is_empty(),
            "GPU sync mismatches after {when}:\n{}",
            found
                .iter()
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        );
        found
    }

    /// `Ok` when the mirror is consistent: after a failed [`GpuScene::update_scene_changes`]
    /// its tables, BLAS and TLAS may disagree with each other (nothing freed is referenced,
    /// but a shader could index past a table) until a sync succeeds. Renderers call this first.
    pub fn check_usable(&self) -> Result<()> {
        match &self.failed_sync {
            None => Ok(()),
            Some(why) => Err(RenderError::OutOfSync(why.clone())),
        }
    }

    /// [`Self::check_usable`], and that this mirror is of `scene` as it is now: the counts of
    /// render nodes and materials agree (a renderer handed another scene, or one edited and
    /// not synced, would read past the mirror's arrays or draw the wrong materials).
    pub fn check_mirrors(&self, scene: &Scene) -> Result<()> {
        self.check_usable()?;
        let t = &self.table;
        let nodes = scene.render_nodes().len();
        let materials = scene.model().doc.materials.len();
        if t.render_node_count as usize != nodes || t.material_count as usize != materials {
            return Err(RenderError::OutOfSync(format!(
                "the GPU scene mirrors {} render nodes and {} materials, the scene has {nodes} and \
                 {materials}: sync it first",
                t.render_node_count, t.material_count
            )));
        }
        Ok(())
    }

    /// The options in use.
    pub fn options(&self) -> &GpuSceneOptions {
        &self.options
    }

    /// Change options (e.g. turn validation off for benchmarks).
    pub fn set_options(&mut self, options: GpuSceneOptions) {
        self.options = options;
    }

    /// The scene table buffer (`GltfSceneTable`): the one stable buffer shaders need; its
    /// contents follow every buffer re-creation.
    pub fn scene_table(&self) -> &Buffer {
        &self.scene_table
    }

    /// The scene table as last written.
    pub fn scene_table_contents(&self) -> &GltfSceneTable {
        &self.table
    }

    /// The render-node SSBO (`GltfRenderNode[renderNodeCount]`).
    pub fn render_node_buffer(&self) -> &Buffer {
        self.render_nodes.buffer()
    }

    /// The material SSBO (`GltfMaterial[materialCount + 1]`).
    pub fn material_buffer(&self) -> &Buffer {
        self.materials.buffer()
    }

    /// The lights SSBO (`GltfLight[lightCount]`; one unused entry when there are none).
    pub fn light_buffer(&self) -> &Buffer {
        self.lights.buffer()
    }

    /// Vertex/index chunks and the primitive table.
    pub fn geometry(&self) -> &GeometryBuffers {
        &self.geometry
    }

    /// The lights as uploaded.
    pub fn lights(&self) -> &[GltfLight] {
        &self.light_mirror
    }

    /// The materials as uploaded: the file's, then glTF's default material (the last).
    pub fn materials(&self) -> &[GltfMaterial] {
        self.materials.mirror()
    }

    /// The texture descriptor array materials index into.
    pub fn textures(&self) -> &[TextureBinding] {
        self.materials.textures().bindings()
    }

    /// Identity of [`GpuScene::textures`]: a number no other mirror, and no other texture set of
    /// this one, ever has in this process. It changes when a mirror is made and whenever a sync
    /// rebuilds the textures. Descriptor sets written from the array are current while it is
    /// unchanged; Vulkan handles are no such identity (the driver reuses them once freed).
    pub fn texture_generation(&self) -> u64 {
        self.texture_generation
    }

    /// Warnings met while building (undecodable images...).
    pub fn warnings(&self) -> &[String] {
        self.materials.textures().warnings()
    }

    /// The TLAS (`None` without ray tracing).
    pub fn tlas(&self) -> Option<&lucent_vk::AccelStruct> {
        self.rt.as_ref().and_then(|r| r.tlas.accel())
    }

    /// Device address of `blas[render_prim]`, 0 when it has none (or without ray tracing).
    pub fn blas_address(&self, render_prim: usize) -> u64 {
        self.rt.as_ref().map_or(0, |r| r.blas.address(render_prim))
    }

    /// TLAS instances as last written (empty without ray tracing).
    pub fn tlas_instances(&self) -> &[lucent_vk::TlasInstance] {
        self.rt.as_ref().map_or(&[], |r| r.tlas.instances())
    }

    /// The instance buffer the TLAS is built from (`None` without ray tracing).
    pub fn tlas_instance_buffer(&self) -> Option<&Buffer> {
        self.rt.as_ref().map(|r| r.tlas.instance_buffer())
    }

    /// Read the TLAS instance buffer back from the GPU (empty without ray tracing).
    pub fn read_tlas_instances(&self, ctx: &Context) -> Result<Vec<lucent_vk::TlasInstance>> {
        match &self.rt {
            Some(r) => r.tlas.read_instances(ctx),
            None => Ok(Vec::new()),
        }
    }

    /// Deformations mirrored (the scene's `deformations()` as of the last sync).
    pub fn deformation_count(&self) -> usize {
        self.deform.as_ref().map_or(0, |d| d.len())
    }

    /// Device address of deformation `d`'s own BLAS, 0 when it has none (or without ray
    /// tracing).
    pub fn deformation_blas_address(&self, d: usize) -> u64 {
        self.deform.as_ref().map_or(0, |x| x.blas_address(d))
    }

    /// The buffer holding every deformation's deformed streams (`None` without deformations).
    pub fn deformed_vertex_buffer(&self) -> Option<&Buffer> {
        self.deform.as_ref().map(|d| d.outputs())
    }

    /// Read deformation `d`'s deformed positions, normals and tangents back from the GPU
    /// (`None` for an index past the deformations).
    pub fn read_deformed_vertices(
        &self,
        ctx: &Context,
        d: usize,
    ) -> Result<Option<lucent_scene::DeformedVertices>> {
        match &self.deform {
            Some(x) => x.read(ctx, d),
            None => Ok(None),
        }
    }

    /// World bounds of the visible render nodes as the GPU holds them: deformed nodes from
    /// their deformed positions (read back), static ones from their primitive's bounds.
    pub fn deformed_bounds(
        &self,
        ctx: &Context,
        scene: &Scene,
    ) -> Result<(glam::Vec3, glam::Vec3)> {
        use glam::Vec3;
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut read: std::collections::HashMap<u32, Vec<[f32; 3]>> = Default::default();
        for (i, rn) in scene.render_nodes().iter().enumerate() {
            if !rn.is_visible() {
                continue;
            }
            let world = rn.world.to_affine3a();
            let points: Vec<Vec3> = match scene.deformation_of(i as u32) {
                Some(d) => {
                    if let std::collections::hash_map::Entry::Vacant(slot) = read.entry(d) {
                        let v = self.read_deformed_vertices(ctx, d as usize)?;
                        slot.insert(v.map_or_else(Vec::new, |v| v.positions));
                    }
                    read[&d].iter().map(|p| Vec3::from(*p)).collect()
                }
                None => match scene.primitive_bounds(rn.render_prim as usize) {
                    Some((a, b)) => (0..8)
                        .map(|k| {
                            Vec3::new(
                                if k & 1 == 0 { a.x } else { b.x },
                                if k & 2 == 0 { a.y } else { b.y },
                                if k & 4 == 0 { a.z } else { b.z },
                            )
                        })
                        .collect(),
                    None => Vec::new(),
                },
            };
            for p in points {
                let w = world.transform_point3(p);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        if lo.x > hi.x {
            return Ok((Vec3::ZERO, Vec3::ZERO));
        }
        Ok((lo, hi))
    }

    /// Read the render-node SSBO back from the GPU.
    pub fn read_render_nodes(&self, ctx: &Context) -> Result<Vec<GltfRenderNode>> {
        self.render_nodes.read(ctx)
    }

    /// Destroy everything. Waits for the GPU first.
    pub fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        self.uploader.destroy(ctx);
        if let Some(rt) = self.rt {
            rt.tlas.destroy(ctx);
            rt.blas.destroy(ctx);
        }
        for r in self.retired {
            r.destroy(ctx);
        }
        if let Some(d) = self.deform {
            d.destroy(ctx);
        }
        if let Some(p) = self.deform_pipeline {
            p.destroy(ctx);
        }
        self.geometry.destroy(ctx);
        self.render_nodes.destroy(ctx);
        self.materials.destroy(ctx);
        self.lights.destroy(ctx);
        self.scene_table.destroy(ctx);
        if let Some(probe) = self.probe.into_inner().flatten() {
            probe.destroy(ctx);
        }
    }
}
