//! Acceleration structures of the mirror: one BLAS per render primitive (`blas[renderPrimID]`)
//! and one TLAS whose instance `i` is render node `i`.

use lucent_scene::doc;
use lucent_scene::flatten::{material_class, CLASS_NO_CULL, CLASS_OPAQUE};
use lucent_scene::{DirtySet, RenderNode, Scene};
use lucent_vk::{
    build_blases, vk, AccelStruct, AsBuildFlags, BlasBuildOptions, BlasBuildStats, BlasDesc,
    Context, StagingUploader, Tlas, TlasInstance, TlasMode,
};
use rayon::prelude::*;
use serde::Serialize;

use crate::buffers::GpuArray;
use crate::error::{RenderError, Result};
use crate::gpu_types::primitive_entry;
use crate::vertex::GeometryBuffers;

/// TLAS visibility mask of every visible instance (hidden ones have 0).
pub const INSTANCE_MASK: u8 = 0xFF;

/// The instance mask of a render node: [`INSTANCE_MASK`] when visible, else 0.
pub(crate) fn instance_mask(rn: &lucent_scene::RenderNode) -> u8 {
    if rn.is_visible() {
        INSTANCE_MASK
    } else {
        0
    }
}

/// Largest custom index a TLAS instance can carry (24 bits).
const MAX_CUSTOM_INDEX: usize = 1 << 24;

/// What the TLAS sync did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum TlasOp {
    /// Nothing changed.
    #[default]
    None,
    /// Full build.
    Build,
    /// Refit (update in place).
    Update,
}

/// One BLAS per render primitive; points, lines and empty primitives have none.
pub struct BlasSet {
    blas: Vec<Option<AccelStruct>>,
    stats: BlasBuildStats,
    triangles: u64,
}

impl BlasSet {
    /// Build the BLAS of every traceable primitive in batches under `scratch_budget`, compacted
    /// when `compact` (this geometry is static; deformed geometry has its own, refittable BLAS:
    /// `crate::deform`).
    pub fn build(
        ctx: &Context,
        geometry: &GeometryBuffers,
        scratch_budget: u64,
        compact: bool,
    ) -> Result<Self> {
        let n = geometry.layouts().len();
        let mut descs = Vec::new();
        let mut slot_of = Vec::new();
        let mut triangles = 0u64;
        for p in 0..n {
            if let Some(g) = geometry.triangle_geometry(p) {
                triangles += g.index_count as u64 / 3;
                descs.push(BlasDesc {
                    name: format!("blas {p}"),
                    geometries: vec![g],
                    flags: AsBuildFlags {
                        prefer_fast_trace: true,
                        allow_update: false,
                        allow_compaction: compact,
                    },
                });
                slot_of.push(p);
            }
        }
        let (built, stats) = build_blases(
            ctx,
            &descs,
            &BlasBuildOptions {
                scratch_budget,
                compact,
                ..Default::default()
            },
        )?;
        let mut blas: Vec<Option<AccelStruct>> = (0..n).map(|_| None).collect();
        for (p, s) in slot_of.into_iter().zip(built) {
            blas[p] = Some(s);
        }
        Ok(Self {
            blas,
            stats,
            triangles,
        })
    }

    /// Device address of `blas[p]`, 0 when the primitive has none.
    pub fn address(&self, p: usize) -> u64 {
        self.blas
            .get(p)
            .and_then(|b| b.as_ref())
            .map_or(0, |b| b.address())
    }

    /// Every built structure with its slot (render primitive).
    pub(crate) fn structures(&self) -> impl Iterator<Item = (usize, &AccelStruct)> {
        self.blas
            .iter()
            .enumerate()
            .filter_map(|(p, b)| b.as_ref().map(|b| (p, b)))
    }

    /// Number of slots (render primitives).
    pub fn len(&self) -> usize {
        self.blas.len()
    }

    /// True without slots.
    pub fn is_empty(&self) -> bool {
        self.blas.is_empty()
    }

    /// Structures actually built.
    pub fn built(&self) -> usize {
        self.stats.built
    }

    /// What `build_blases` reported.
    pub fn stats(&self) -> &BlasBuildStats {
        &self.stats
    }

    /// Triangles over all BLAS.
    pub fn triangles(&self) -> u64 {
        self.triangles
    }

    /// Destroy every structure.
    pub fn destroy(self, ctx: &Context) {
        self.blas.into_iter().flatten().for_each(|b| b.destroy(ctx));
    }
}

/// Instance flags a material gives its instances, from the scene's one definition of a material's
/// instance class (`lucent_scene::flatten::material_class`): opaque alpha mode → FORCE_OPAQUE (no any-hit);
/// double-sided, transmission or volume → no facing culling. `None` is glTF's default material
/// (opaque, single-sided).
pub fn material_instance_flags(
    doc: &doc::Root,
    material: Option<u32>,
) -> vk::GeometryInstanceFlagsKHR {
    let class = material.map_or(CLASS_OPAQUE, |m| material_class(doc, m));
    let mut flags = vk::GeometryInstanceFlagsKHR::empty();
    if class & CLASS_OPAQUE != 0 {
        flags |= vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE;
    }
    if class & CLASS_NO_CULL != 0 {
        flags |= vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE;
    }
    flags
}

/// Per-material instance flags, with the default material's at index `materials.len()`.
pub(crate) fn material_flag_table(doc: &doc::Root) -> Vec<vk::GeometryInstanceFlagsKHR> {
    (0..doc.materials.len() as u32)
        .map(Some)
        .chain(std::iter::once(None))
        .map(|m| material_instance_flags(doc, m))
        .collect()
}

/// The TLAS instance of a render node.
///
/// Facing is decided in object space, so an instance transform never changes it; glTF however
/// says a negative-determinant world matrix reverses the winding of front faces. Setting
/// TRIANGLE_FLIP_FACING on mirrored instances keeps the faces that are front in the world
/// front for the ray tracer too.
pub(crate) fn instance_of(
    rn: &RenderNode,
    custom_index: u32,
    blas_address: u64,
    material_flags: &[vk::GeometryInstanceFlagsKHR],
) -> TlasInstance {
    let mut flags = rn
        .material()
        .and_then(|m| material_flags.get(m as usize))
        .or(material_flags.last())
        .copied()
        .unwrap_or(vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE);
    if rn.world.determinant() < 0.0 {
        flags |= vk::GeometryInstanceFlagsKHR::TRIANGLE_FLIP_FACING;
    }
    // A hidden instance keeps its BLAS and gets mask 0: it stays active, so hiding and
    // showing refit the TLAS instead of rebuilding it, and no ray (cull mask 0xFF) hits it.
    TlasInstance::new(
        rn.world.to_rows_3x4(),
        custom_index,
        instance_mask(rn),
        0,
        flags,
        blas_address,
    )
}

/// The BLAS TLAS instances may reference, by primitive-table entry: the render primitives'
/// (`shared`), then the deformations' (`deformed[d]` = address of deformation `d`'s BLAS, 0 when
/// it has none).
pub(crate) struct BlasRefs<'a> {
    pub shared: &'a BlasSet,
    pub deformed: &'a [u64],
    /// Deformed BLAS were refit or rebuilt since the last TLAS sync.
    pub contents_changed: bool,
}

impl BlasRefs<'_> {
    /// Device address of the BLAS of primitive-table entry `entry`, 0 when it has none.
    pub(crate) fn address(&self, entry: usize) -> u64 {
        match entry.checked_sub(self.shared.len()) {
            None => self.shared.address(entry),
            Some(d) => self.deformed.get(d).copied().unwrap_or(0),
        }
    }
}

/// Result of one TLAS sync.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct TlasSyncResult {
    pub written: usize,
    pub bytes: u64,
    pub op: TlasOp,
}

/// The TLAS, its device-local instance buffer and a CPU copy of what that buffer holds.
pub struct TlasState {
    tlas: Tlas,
    instances: GpuArray,
    mirror: Vec<TlasInstance>,
    refits_since_build: u32,
    built: bool,
}

impl TlasState {
    /// Empty state; the first [`TlasState::sync`] with `full` builds it.
    pub(crate) fn new(ctx: &Context) -> Result<Self> {
        Ok(Self {
            tlas: Tlas::new(
                "scene tlas",
                AsBuildFlags {
                    prefer_fast_trace: true,
                    allow_update: true,
                    allow_compaction: false,
                },
            ),
            instances: GpuArray::new(ctx, "tlas instances", 64, 0)?,
            mirror: Vec::new(),
            refits_since_build: 0,
            built: false,
        })
    }

    /// Bring the instance buffer and the TLAS in line with the scene.
    ///
    /// `full`: every instance is rewritten (count changed, BLAS rebuilt or all-dirty). Otherwise
    /// the indices of every set in `dirty` and the instances of `changed_materials` are
    /// recomputed and only those that differ from the mirror are written. The caller passes the
    /// SSBO set too: a render node whose material changed may need other instance flags even
    /// when the scene's coarser instance-flag class did not change (OPAQUE and BLEND
    /// transmission are both "see-through, no cull", yet only the first is FORCE_OPAQUE).
    ///
    /// A build happens when the count changed, when any instance's BLAS reference changed
    /// (refits may not switch instances between active and inactive, nor is it worth refitting
    /// across new BLAS), or after `max_refits` refits in a row; otherwise a refit — also when no
    /// instance changed but `blas.contents_changed` (deformed BLAS were refit or rebuilt: the
    /// TLAS bounds must follow them).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn sync(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        scene: &Scene,
        blas: &BlasRefs<'_>,
        dirty: &[&DirtySet],
        changed_materials: &[u32],
        full: bool,
        max_refits: u32,
    ) -> Result<TlasSyncResult> {
        let nodes = scene.render_nodes();
        let entries = blas.shared.len() + blas.deformed.len();
        if nodes.len() > MAX_CUSTOM_INDEX || entries > MAX_CUSTOM_INDEX {
            return Err(RenderError::Limit(format!(
                "{} render nodes / {} primitives exceed the 24-bit instance fields",
                nodes.len(),
                entries
            )));
        }
        let flags = material_flag_table(scene.render_doc());
        let count_changed = nodes.len() != self.mirror.len();
        let recreated = self.instances.resize(ctx, nodes.len())?;
        let mut references_changed = false;
        let mut to_write: Vec<u32> = Vec::new();
        let must_build = full || count_changed || !self.built;
        // An append or a cut of the last entries marks exactly the new indices, so the
        // instances kept in the buffer need no rewrite; the build still follows the count.
        let rewrite_all = full || !self.built || recreated || dirty.iter().any(|d| d.is_all());
        // Entries past the old count hold whatever the buffer had there: always written.
        let kept = self.mirror.len().min(nodes.len());
        if !rewrite_all {
            self.mirror
                .resize(nodes.len(), bytemuck::Zeroable::zeroed());
        }
        let compute = |i: usize| {
            let entry = primitive_entry(scene, i);
            instance_of(&nodes[i], entry, blas.address(entry as usize), &flags)
        };
        if rewrite_all {
            // In parallel: a full rewrite of a million instances is mostly this conversion.
            let fresh: Vec<TlasInstance> = (0..nodes.len()).into_par_iter().map(compute).collect();
            references_changed = count_changed
                || fresh
                    .iter()
                    .zip(&self.mirror)
                    .any(|(a, b)| a.blas_address != b.blas_address);
            self.mirror = fresh;
            to_write.extend(0..nodes.len() as u32);
        } else {
            let mut candidates: Vec<u32> = dirty
                .iter()
                .flat_map(|d| d.indices().iter().copied())
                .collect();
            if !changed_materials.is_empty() {
                candidates.extend(
                    nodes
                        .iter()
                        .enumerate()
                        .filter(|(_, rn)| {
                            rn.material()
                                .is_some_and(|m| changed_materials.contains(&m))
                        })
                        .map(|(i, _)| i as u32),
                );
            }
            candidates.sort_unstable();
            candidates.dedup();
            candidates.retain(|&i| (i as usize) < nodes.len());
            for i in candidates {
                let fresh = compute(i as usize);
                let old = &mut self.mirror[i as usize];
                if fresh != *old || i as usize >= kept {
                    references_changed |= fresh.blas_address != old.blas_address;
                    *old = fresh;
                    to_write.push(i);
                }
            }
        }
        let mut bytes = 0;
        // Write contiguous runs so the uploader records few regions.
        let mut k = 0;
        while k < to_write.len() {
            let start = to_write[k] as usize;
            let mut end = start + 1;
            while k + 1 < to_write.len() && to_write[k + 1] as usize == end {
                k += 1;
                end += 1;
            }
            bytes += self
                .instances
                .write(ctx, up, start, &self.mirror[start..end])?;
            k += 1;
        }
        let changed = !to_write.is_empty() || blas.contents_changed;
        let op = if must_build
            || references_changed
            || (self.refits_since_build >= max_refits && changed)
        {
            TlasOp::Build
        } else if !changed {
            TlasOp::None
        } else {
            TlasOp::Update
        };
        // The instance data (and whatever else is pending) is copied in the same submission
        // as the build, before it.
        let count = nodes.len() as u32;
        let buffer = self.instances.buffer();
        match op {
            TlasOp::Build => {
                self.tlas
                    .build_after_uploads(ctx, up, buffer, count, TlasMode::Build)?;
                self.refits_since_build = 0;
                self.built = true;
            }
            TlasOp::Update => {
                self.tlas
                    .build_after_uploads(ctx, up, buffer, count, TlasMode::Update)?;
                self.refits_since_build += 1;
            }
            TlasOp::None => up.flush(ctx)?,
        }
        Ok(TlasSyncResult {
            written: to_write.len(),
            bytes,
            op,
        })
    }

    /// The TLAS (after the first sync).
    pub fn accel(&self) -> Option<&AccelStruct> {
        self.tlas.accel()
    }

    /// The `lucent_vk` TLAS object.
    pub fn tlas(&self) -> &Tlas {
        &self.tlas
    }

    /// What the instance buffer holds, as the CPU last wrote it.
    pub fn instances(&self) -> &[TlasInstance] {
        &self.mirror
    }

    /// Read the instance buffer back from the GPU.
    pub(crate) fn read_instances(&self, ctx: &Context) -> Result<Vec<TlasInstance>> {
        self.instances.read(ctx)
    }

    /// The instance buffer the TLAS is built from.
    pub(crate) fn instance_buffer(&self) -> &lucent_vk::Buffer {
        self.instances.buffer()
    }

    /// Refits since the last full build.
    pub fn refits_since_build(&self) -> u32 {
        self.refits_since_build
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        self.tlas.destroy(ctx);
        self.instances.destroy(ctx);
    }
}

impl TlasState {
    /// Build or refit from the instance buffer as it is (benchmarks time these).
    pub(crate) fn force(&mut self, ctx: &Context, op: TlasOp) -> Result<()> {
        let count = self.mirror.len() as u32;
        match op {
            TlasOp::Build => {
                self.tlas.build(ctx, self.instances.buffer(), count)?;
                self.refits_since_build = 0;
            }
            TlasOp::Update => {
                self.tlas.update(ctx, self.instances.buffer(), count)?;
                self.refits_since_build += 1;
            }
            TlasOp::None => {}
        }
        Ok(())
    }
}
