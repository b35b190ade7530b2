//! Acceleration-structure building blocks: BLAS from triangles (batched, optional compaction)
//! and TLAS from an instance buffer (build and refit).

use ash::vk;

use crate::context::Context;
use crate::error::{VkCall, VkError, VkResult};
use crate::memory::{Buffer, BufferDesc, MemLocation};
use crate::sync::{cmd_memory_barrier, Access};

/// Usage flags an input buffer (vertices, indices, instances) needs for AS builds.
pub const AS_INPUT_USAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::from_raw(
    vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR.as_raw()
        | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS.as_raw(),
);

const AS_STORAGE_USAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::from_raw(
    vk::BufferUsageFlags::ACCELERATION_STRUCTURE_STORAGE_KHR.as_raw()
        | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS.as_raw(),
);

const SCRATCH_USAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::from_raw(
    vk::BufferUsageFlags::STORAGE_BUFFER.as_raw()
        | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS.as_raw(),
);

/// Build preference flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AsBuildFlags {
    /// `PREFER_FAST_TRACE` (otherwise `PREFER_FAST_BUILD`).
    pub prefer_fast_trace: bool,
    /// `ALLOW_UPDATE`: the structure can be refitted.
    pub allow_update: bool,
    /// `ALLOW_COMPACTION`: the structure can be compacted.
    pub allow_compaction: bool,
}

impl Default for AsBuildFlags {
    fn default() -> Self {
        Self {
            prefer_fast_trace: true,
            allow_update: false,
            allow_compaction: false,
        }
    }
}

impl AsBuildFlags {
    /// The Vulkan flags.
    pub fn to_vk(self) -> vk::BuildAccelerationStructureFlagsKHR {
        let mut f = if self.prefer_fast_trace {
            vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE
        } else {
            vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_BUILD
        };
        if self.allow_update {
            f |= vk::BuildAccelerationStructureFlagsKHR::ALLOW_UPDATE;
        }
        if self.allow_compaction {
            f |= vk::BuildAccelerationStructureFlagsKHR::ALLOW_COMPACTION;
        }
        f
    }
}

/// Indexed triangles: `f32x3` positions at `vertex_address` with `vertex_stride`, `u32` indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TriangleGeometry {
    /// Device address of the first position.
    pub vertex_address: vk::DeviceAddress,
    /// Bytes between consecutive positions (>= 12).
    pub vertex_stride: u64,
    /// Number of vertices addressable by the indices.
    pub vertex_count: u32,
    /// Device address of the first `u32` index.
    pub index_address: vk::DeviceAddress,
    /// Number of indices (a multiple of 3).
    pub index_count: u32,
    /// Opaque geometry: any-hit shaders are skipped.
    pub opaque: bool,
}

/// One bottom-level structure to build.
#[derive(Debug, Clone)]
pub struct BlasDesc {
    /// Debug name.
    pub name: String,
    /// Its geometries (each becomes `gl_GeometryIndexEXT`).
    pub geometries: Vec<TriangleGeometry>,
    /// Build flags.
    pub flags: AsBuildFlags,
}

/// Options of [`build_blases`].
#[derive(Debug, Clone, Copy)]
pub struct BlasBuildOptions {
    /// Upper bound of the single scratch buffer; builds are packed into rounds that fit.
    /// A single build larger than this still gets the scratch it needs.
    pub scratch_budget: u64,
    /// Compact structures built with `allow_compaction`.
    pub compact: bool,
    /// Most builds recorded into one command buffer (one submission).
    pub max_builds_per_submit: usize,
}

impl Default for BlasBuildOptions {
    fn default() -> Self {
        Self {
            scratch_budget: 64 << 20,
            compact: false,
            max_builds_per_submit: 1024,
        }
    }
}

/// What [`build_blases`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BlasBuildStats {
    /// Structures built.
    pub built: usize,
    /// Rounds of builds sharing the scratch buffer (separated by barriers).
    pub rounds: usize,
    /// Queue submissions (including compaction).
    pub submissions: usize,
    /// Size of the scratch buffer used.
    pub scratch_size: u64,
    /// Sum of structure sizes as built.
    pub built_bytes: u64,
    /// Sum of structure sizes after compaction (equal to `built_bytes` without compaction).
    pub final_bytes: u64,
    /// Structures that were compacted.
    pub compacted: usize,
}

/// Bottom or top level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AsLevel {
    /// Bottom level (triangles).
    Bottom,
    /// Top level (instances).
    Top,
}

/// An acceleration structure with its backing buffer.
#[derive(Debug)]
pub struct AccelStruct {
    raw: vk::AccelerationStructureKHR,
    buffer: Buffer,
    address: vk::DeviceAddress,
    size: u64,
    level: AsLevel,
}

impl AccelStruct {
    fn create(ctx: &Context, name: &str, level: AsLevel, size: u64) -> VkResult<Self> {
        let loader = ctx.accel_loader()?;
        let buffer = Buffer::create(
            ctx,
            &BufferDesc::new(name, size, AS_STORAGE_USAGE, MemLocation::GpuOnly)
                .with_alignment(256),
        )?;
        let ty = match level {
            AsLevel::Bottom => vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL,
            AsLevel::Top => vk::AccelerationStructureTypeKHR::TOP_LEVEL,
        };
        let info = vk::AccelerationStructureCreateInfoKHR::default()
            .buffer(buffer.raw())
            .offset(0)
            .size(size)
            .ty(ty);
        // SAFETY: the buffer has ACCELERATION_STRUCTURE_STORAGE usage and at least `size` bytes;
        // offset 0 satisfies the 256-byte alignment rule.
        let raw = match unsafe { loader.create_acceleration_structure(&info, None) } {
            Ok(r) => r,
            Err(result) => {
                buffer.destroy(ctx);
                return Err(VkError::Vulkan {
                    call: "vkCreateAccelerationStructureKHR",
                    result,
                });
            }
        };
        // SAFETY: `raw` is a live acceleration structure of this device.
        let address = unsafe {
            loader.get_acceleration_structure_device_address(
                &vk::AccelerationStructureDeviceAddressInfoKHR::default()
                    .acceleration_structure(raw),
            )
        };
        ctx.set_object_name(raw, name);
        Ok(Self {
            raw,
            buffer,
            address,
            size,
            level,
        })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::AccelerationStructureKHR {
        self.raw
    }

    /// Device address (for TLAS instances or shaders), as queried when the structure was
    /// created.
    pub fn address(&self) -> vk::DeviceAddress {
        self.address
    }

    /// Ask the driver for the structure's device address now
    /// (`vkGetAccelerationStructureDeviceAddressKHR`), e.g. to check what a TLAS instance
    /// references against the structure itself rather than against a stored copy.
    pub fn query_address(&self, ctx: &Context) -> VkResult<vk::DeviceAddress> {
        let loader = ctx.accel_loader()?;
        // SAFETY: `self.raw` is a live acceleration structure of this device (it is destroyed
        // only by `destroy`, which consumes `self`).
        Ok(unsafe {
            loader.get_acceleration_structure_device_address(
                &vk::AccelerationStructureDeviceAddressInfoKHR::default()
                    .acceleration_structure(self.raw),
            )
        })
    }

    /// Size of the structure's storage.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Level.
    pub fn level(&self) -> AsLevel {
        self.level
    }

    /// The backing buffer.
    pub fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    /// Destroy the structure and its buffer. The GPU must no longer use it.
    pub fn destroy(self, ctx: &Context) {
        if let Ok(loader) = ctx.accel_loader() {
            // SAFETY: caller guarantees no pending use; destroyed before its buffer.
            unsafe { loader.destroy_acceleration_structure(self.raw, None) };
        }
        self.buffer.destroy(ctx);
    }
}

fn align_up(v: u64, a: u64) -> u64 {
    let a = a.max(1);
    v.div_ceil(a) * a
}

fn triangle_geometry(g: &TriangleGeometry) -> vk::AccelerationStructureGeometryKHR<'static> {
    let triangles = vk::AccelerationStructureGeometryTrianglesDataKHR::default()
        .vertex_format(vk::Format::R32G32B32_SFLOAT)
        .vertex_data(vk::DeviceOrHostAddressConstKHR {
            device_address: g.vertex_address,
        })
        .vertex_stride(g.vertex_stride)
        .max_vertex(g.vertex_count.saturating_sub(1))
        .index_type(vk::IndexType::UINT32)
        .index_data(vk::DeviceOrHostAddressConstKHR {
            device_address: g.index_address,
        });
    vk::AccelerationStructureGeometryKHR::default()
        .geometry_type(vk::GeometryTypeKHR::TRIANGLES)
        .geometry(vk::AccelerationStructureGeometryDataKHR { triangles })
        .flags(if g.opaque {
            vk::GeometryFlagsKHR::OPAQUE
        } else {
            vk::GeometryFlagsKHR::empty()
        })
}

fn validate_blas(d: &BlasDesc) -> VkResult<()> {
    if d.geometries.is_empty() {
        return Err(VkError::InvalidArgument(format!(
            "BLAS '{}' has no geometry",
            d.name
        )));
    }
    for g in &d.geometries {
        if g.index_count == 0 || g.index_count % 3 != 0 {
            return Err(VkError::InvalidArgument(format!(
                "BLAS '{}': index count {} is not a positive multiple of 3",
                d.name, g.index_count
            )));
        }
        if g.vertex_count == 0 || g.vertex_stride < 12 {
            return Err(VkError::InvalidArgument(format!(
                "BLAS '{}': needs vertices with stride >= 12",
                d.name
            )));
        }
        if g.vertex_address == 0 || g.index_address == 0 {
            return Err(VkError::InvalidArgument(format!(
                "BLAS '{}': null vertex or index address",
                d.name
            )));
        }
    }
    Ok(())
}

struct Prepared {
    geometries: Vec<vk::AccelerationStructureGeometryKHR<'static>>,
    ranges: Vec<vk::AccelerationStructureBuildRangeInfoKHR>,
    flags: vk::BuildAccelerationStructureFlagsKHR,
    sizes: vk::AccelerationStructureBuildSizesInfoKHR<'static>,
    scratch_aligned: u64,
}

/// Sizes of a bottom-level build of `geometries` (`counts`: triangles per geometry).
fn blas_build_sizes(
    loader: &ash::khr::acceleration_structure::Device,
    flags: vk::BuildAccelerationStructureFlagsKHR,
    geometries: &[vk::AccelerationStructureGeometryKHR<'static>],
    counts: &[u32],
) -> vk::AccelerationStructureBuildSizesInfoKHR<'static> {
    let info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
        .ty(vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL)
        .flags(flags)
        .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
        .geometries(geometries);
    let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
    // SAFETY: `geometries` were made by `triangle_geometry` from validated descriptions, and
    // `counts` has one entry per geometry.
    unsafe {
        loader.get_acceleration_structure_build_sizes(
            vk::AccelerationStructureBuildTypeKHR::DEVICE,
            &info,
            counts,
            &mut sizes,
        )
    };
    sizes
}

/// One build range per triangle geometry: all of its triangles, from the start.
fn build_ranges(
    geometries: &[TriangleGeometry],
) -> Vec<vk::AccelerationStructureBuildRangeInfoKHR> {
    geometries
        .iter()
        .map(|g| vk::AccelerationStructureBuildRangeInfoKHR {
            primitive_count: g.index_count / 3,
            primitive_offset: 0,
            first_vertex: 0,
            transform_offset: 0,
        })
        .collect()
}

/// Build many bottom-level structures with one shared scratch buffer.
///
/// Builds are packed into rounds whose scratch needs fit the buffer; several rounds go into one
/// command buffer with a barrier between them. With `opts.compact`, structures flagged
/// `allow_compaction` are copied into right-sized storage and the originals destroyed.
/// Returned structures are in the order of `descs`.
pub fn build_blases(
    ctx: &Context,
    descs: &[BlasDesc],
    opts: &BlasBuildOptions,
) -> VkResult<(Vec<AccelStruct>, BlasBuildStats)> {
    let loader = ctx.accel_loader()?;
    let props = ctx.require_rt_properties()?;
    let scratch_align = props
        .min_acceleration_structure_scratch_offset_alignment
        .max(1) as u64;
    let mut stats = BlasBuildStats::default();
    if descs.is_empty() {
        return Ok((Vec::new(), stats));
    }
    let mut prepared = Vec::with_capacity(descs.len());
    for d in descs {
        validate_blas(d)?;
        let geometries: Vec<_> = d.geometries.iter().map(triangle_geometry).collect();
        let ranges = build_ranges(&d.geometries);
        let counts: Vec<u32> = ranges.iter().map(|r| r.primitive_count).collect();
        let flags = d.flags.to_vk();
        let sizes = blas_build_sizes(loader, flags, &geometries, &counts);
        let scratch_aligned = align_up(sizes.build_scratch_size, scratch_align);
        prepared.push(Prepared {
            geometries,
            ranges,
            flags,
            sizes,
            scratch_aligned,
        });
    }

    // Scratch buffer: at least the largest single build, at most the budget (unless one build
    // alone needs more), never more than all builds together.
    let largest = prepared
        .iter()
        .map(|p| p.scratch_aligned)
        .max()
        .unwrap_or(0);
    let total: u64 = prepared.iter().map(|p| p.scratch_aligned).sum();
    let scratch_size = total
        .min(opts.scratch_budget)
        .max(largest)
        .max(scratch_align);
    if largest > opts.scratch_budget {
        tracing::warn!(
            largest,
            budget = opts.scratch_budget,
            "one BLAS build needs more scratch than the budget; using its size"
        );
    }

    // Rounds: consecutive builds whose aligned scratch fits (and no more than one submission
    // may hold).
    let max_per_submit = opts.max_builds_per_submit.max(1);
    let mut rounds: Vec<std::ops::Range<usize>> = Vec::new();
    let mut start = 0;
    let mut used = 0u64;
    for (i, p) in prepared.iter().enumerate() {
        let full = used + p.scratch_aligned > scratch_size || i - start >= max_per_submit;
        if full && i > start {
            rounds.push(start..i);
            start = i;
            used = 0;
        }
        used += p.scratch_aligned;
    }
    rounds.push(start..prepared.len());

    // Structures.
    let mut structs: Vec<AccelStruct> = Vec::with_capacity(descs.len());
    for (d, p) in descs.iter().zip(&prepared) {
        match AccelStruct::create(
            ctx,
            &d.name,
            AsLevel::Bottom,
            p.sizes.acceleration_structure_size,
        ) {
            Ok(s) => structs.push(s),
            Err(e) => {
                structs.into_iter().for_each(|s| s.destroy(ctx));
                return Err(e);
            }
        }
    }
    let cleanup = |structs: Vec<AccelStruct>| structs.into_iter().for_each(|s| s.destroy(ctx));

    let scratch = match Buffer::create(
        ctx,
        &BufferDesc::new(
            "blas scratch",
            scratch_size + scratch_align,
            SCRATCH_USAGE,
            MemLocation::GpuOnly,
        )
        .with_alignment(scratch_align),
    ) {
        Ok(b) => b,
        Err(e) => {
            cleanup(structs);
            return Err(e);
        }
    };
    let scratch_base = align_up(scratch.address()?, scratch_align);

    let want_compact: Vec<usize> = if opts.compact {
        (0..descs.len())
            .filter(|&i| descs[i].flags.allow_compaction)
            .collect()
    } else {
        Vec::new()
    };
    let query_pool = if want_compact.is_empty() {
        None
    } else {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR)
            .query_count(descs.len() as u32);
        // SAFETY: valid create info.
        match unsafe { ctx.device().create_query_pool(&info, None) } {
            Ok(q) => Some(q),
            Err(result) => {
                scratch.destroy(ctx);
                cleanup(structs);
                return Err(VkError::Vulkan {
                    call: "vkCreateQueryPool",
                    result,
                });
            }
        }
    };

    // Group rounds into submissions.
    let mut submissions: Vec<Vec<std::ops::Range<usize>>> = vec![Vec::new()];
    let mut in_submit = 0usize;
    for r in rounds.iter().cloned() {
        if in_submit > 0 && in_submit + r.len() > max_per_submit {
            submissions.push(Vec::new());
            in_submit = 0;
        }
        in_submit += r.len();
        submissions.last_mut().expect("non-empty").push(r);
    }

    let record = |cmd: vk::CommandBuffer, rounds: &[std::ops::Range<usize>]| {
        for (ri, round) in rounds.iter().enumerate() {
            if ri > 0 {
                // The next round reuses scratch memory written by this one.
                cmd_memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::AS_BUILD_RW);
            }
            let mut offset = 0u64;
            let mut infos = Vec::with_capacity(round.len());
            let mut ranges: Vec<&[vk::AccelerationStructureBuildRangeInfoKHR]> =
                Vec::with_capacity(round.len());
            for i in round.clone() {
                let p = &prepared[i];
                infos.push(
                    vk::AccelerationStructureBuildGeometryInfoKHR::default()
                        .ty(vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL)
                        .flags(p.flags)
                        .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
                        .dst_acceleration_structure(structs[i].raw)
                        .geometries(&p.geometries)
                        .scratch_data(vk::DeviceOrHostAddressKHR {
                            device_address: scratch_base + offset,
                        }),
                );
                ranges.push(&p.ranges);
                offset += p.scratch_aligned;
            }
            // SAFETY: each build has its own scratch range inside the scratch buffer (aligned to
            // minAccelerationStructureScratchOffsetAlignment), its own destination structure
            // sized from the build-size query, and inputs provided by the caller.
            unsafe { loader.cmd_build_acceleration_structures(cmd, &infos, &ranges) };
        }
        cmd_memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::ALL);
        if let Some(pool) = query_pool {
            let first = rounds.first().map(|r| r.start).unwrap_or(0);
            let last = rounds.last().map(|r| r.end).unwrap_or(0);
            let handles: Vec<_> = (first..last)
                .filter(|i| descs[*i].flags.allow_compaction)
                .collect();
            // SAFETY: `cmd` is recording; the queries are reset before being written, and the
            // structures were built with ALLOW_COMPACTION and made visible by the barrier above.
            unsafe {
                ctx.device()
                    .cmd_reset_query_pool(cmd, pool, first as u32, (last - first) as u32);
                for i in handles {
                    loader.cmd_write_acceleration_structures_properties(
                        cmd,
                        &[structs[i].raw],
                        vk::QueryType::ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR,
                        pool,
                        i as u32,
                    );
                }
            }
        }
    };

    let mut result: VkResult<()> = Ok(());
    for rounds in &submissions {
        if let Err(e) = ctx.submit_and_wait(|cmd| record(cmd, rounds)) {
            result = Err(e);
            break;
        }
        stats.submissions += 1;
    }
    scratch.destroy(ctx);
    stats.built = descs.len();
    stats.rounds = rounds.len();
    stats.scratch_size = scratch_size;
    stats.built_bytes = structs.iter().map(|s| s.size).sum();
    stats.final_bytes = stats.built_bytes;

    if let (Ok(()), Some(pool)) = (&result, query_pool) {
        match compact(ctx, pool, &want_compact, &mut structs, descs) {
            Ok(n) => {
                stats.compacted = want_compact.len();
                stats.submissions += n;
                stats.final_bytes = structs.iter().map(|s| s.size).sum();
            }
            Err(e) => result = Err(e),
        }
    }
    if let Some(pool) = query_pool {
        // SAFETY: all submissions using the pool completed (waited on).
        unsafe { ctx.device().destroy_query_pool(pool, None) };
    }
    match result {
        Ok(()) => Ok((structs, stats)),
        Err(e) => {
            cleanup(structs);
            Err(e)
        }
    }
}

/// Replace `structs[i]` for `i` in `which` by compacted copies. Returns submissions made.
fn compact(
    ctx: &Context,
    pool: vk::QueryPool,
    which: &[usize],
    structs: &mut [AccelStruct],
    descs: &[BlasDesc],
) -> VkResult<usize> {
    let loader = ctx.accel_loader()?;
    let mut sizes = vec![0u64; descs.len()];
    // SAFETY: the queries were written in completed submissions; u64 results with WAIT.
    unsafe {
        for &i in which {
            ctx.device()
                .get_query_pool_results(
                    pool,
                    i as u32,
                    std::slice::from_mut(&mut sizes[i]),
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .vk("vkGetQueryPoolResults")?;
        }
    }
    let mut compacted: Vec<(usize, AccelStruct)> = Vec::with_capacity(which.len());
    for &i in which {
        let size = sizes[i].max(1);
        match AccelStruct::create(ctx, &descs[i].name, AsLevel::Bottom, size) {
            Ok(s) => compacted.push((i, s)),
            Err(e) => {
                compacted.into_iter().for_each(|(_, s)| s.destroy(ctx));
                return Err(e);
            }
        }
    }
    let copied = ctx.submit_and_wait(|cmd| {
        for (i, dst) in &compacted {
            let info = vk::CopyAccelerationStructureInfoKHR::default()
                .src(structs[*i].raw)
                .dst(dst.raw)
                .mode(vk::CopyAccelerationStructureModeKHR::COMPACT);
            // SAFETY: the source was built with ALLOW_COMPACTION and is complete; the destination
            // has at least the queried compacted size.
            unsafe { loader.cmd_copy_acceleration_structure(cmd, &info) };
        }
        cmd_memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::ALL);
    });
    if let Err(e) = copied {
        compacted.into_iter().for_each(|(_, s)| s.destroy(ctx));
        return Err(e);
    }
    for (i, s) in compacted {
        let old = std::mem::replace(&mut structs[i], s);
        old.destroy(ctx);
    }
    Ok(1)
}

/// A device-local scratch buffer for acceleration-structure builds whose base address is aligned
/// to `minAccelerationStructureScratchOffsetAlignment`.
#[derive(Debug)]
pub struct AsScratch {
    buffer: Buffer,
    base: vk::DeviceAddress,
    size: u64,
}

impl AsScratch {
    /// At least `size` usable bytes from [`AsScratch::address`].
    pub fn create(ctx: &Context, name: &str, size: u64) -> VkResult<Self> {
        let align = ctx
            .require_rt_properties()?
            .min_acceleration_structure_scratch_offset_alignment
            .max(1) as u64;
        let buffer = Buffer::create(
            ctx,
            &BufferDesc::new(
                name,
                size.max(1) + align,
                SCRATCH_USAGE,
                MemLocation::GpuOnly,
            )
            .with_alignment(align),
        )?;
        let base = match buffer.address() {
            Ok(a) => align_up(a, align),
            Err(e) => {
                buffer.destroy(ctx);
                return Err(e);
            }
        };
        Ok(Self {
            buffer,
            base,
            size: size.max(1),
        })
    }

    /// The aligned base address.
    pub fn address(&self) -> vk::DeviceAddress {
        self.base
    }

    /// Usable bytes from the base address.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Destroy. The GPU must no longer use it.
    pub fn destroy(self, ctx: &Context) {
        self.buffer.destroy(ctx);
    }
}

/// How a [`DynamicBlas`] command treats its structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlasMode {
    /// Full build into the structure's storage (mode BUILD; build scratch).
    Build,
    /// Refit in place (mode UPDATE, src = dst; update scratch): the topology of the last build
    /// is kept, only the bounds follow the moved vertices.
    Update,
}

/// A bottom-level structure over geometry whose vertices move (skinning, morphing): built with
/// `ALLOW_UPDATE`, then refit ([`BlasMode::Update`]) or rebuilt in place ([`BlasMode::Build`])
/// into the same storage, so its device address never changes. Commands are recorded into the
/// caller's command buffer; the caller provides scratch ([`DynamicBlas::scratch_size`]) and the
/// barriers (vertex writes before, acceleration-structure reads after).
#[derive(Debug)]
pub struct DynamicBlas {
    accel: AccelStruct,
    geometries: Vec<TriangleGeometry>,
    flags: AsBuildFlags,
    build_scratch: u64,
    update_scratch: u64,
    built: bool,
}

impl DynamicBlas {
    /// Storage for `desc` (its `allow_update` flag is forced on); nothing is built yet.
    pub fn create(ctx: &Context, desc: &BlasDesc) -> VkResult<Self> {
        validate_blas(desc)?;
        let loader = ctx.accel_loader()?;
        let props = ctx.require_rt_properties()?;
        let align = props
            .min_acceleration_structure_scratch_offset_alignment
            .max(1) as u64;
        let flags = AsBuildFlags {
            allow_update: true,
            ..desc.flags
        };
        let geometries: Vec<_> = desc.geometries.iter().map(triangle_geometry).collect();
        let counts: Vec<u32> = desc.geometries.iter().map(|g| g.index_count / 3).collect();
        let sizes = blas_build_sizes(loader, flags.to_vk(), &geometries, &counts);
        let accel = AccelStruct::create(
            ctx,
            &desc.name,
            AsLevel::Bottom,
            sizes.acceleration_structure_size,
        )?;
        Ok(Self {
            accel,
            geometries: desc.geometries.clone(),
            flags,
            build_scratch: align_up(sizes.build_scratch_size.max(1), align),
            update_scratch: align_up(sizes.update_scratch_size.max(1), align),
            built: false,
        })
    }

    /// Scratch bytes a command of `mode` needs (`buildScratchSize` / `updateScratchSize`,
    /// rounded up to the scratch offset alignment, so consecutive ranges stay aligned).
    pub fn scratch_size(&self, mode: BlasMode) -> u64 {
        match mode {
            BlasMode::Build => self.build_scratch,
            BlasMode::Update => self.update_scratch,
        }
    }

    /// Whether a build has been recorded (an update needs one).
    pub fn is_built(&self) -> bool {
        self.built
    }

    /// The structure (its address is stable across builds and refits).
    pub fn accel(&self) -> &AccelStruct {
        &self.accel
    }

    /// Record a build or refit into `cmd`, with `scratch_address` (aligned to
    /// `minAccelerationStructureScratchOffsetAlignment`) holding [`DynamicBlas::scratch_size`]
    /// bytes no other command in flight uses. No barriers are recorded.
    pub fn cmd_build(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        mode: BlasMode,
        scratch_address: vk::DeviceAddress,
    ) -> VkResult<()> {
        let build = self.prepare(ctx, mode, scratch_address)?;
        cmd_dynamic_blas_builds(ctx, cmd, &[build])?;
        self.mark_built();
        Ok(())
    }

    /// Records that a build of this structure was recorded (an update may follow). Call it
    /// only once [`cmd_dynamic_blas_builds`] has recorded the structure's build.
    pub fn mark_built(&mut self) {
        self.built = true;
    }

    /// The command that builds or refits this structure, checked, for
    /// [`cmd_dynamic_blas_builds`] to record with others in one call (then
    /// [`DynamicBlas::mark_built`]). Scratch as for [`DynamicBlas::cmd_build`].
    pub fn prepare(
        &self,
        ctx: &Context,
        mode: BlasMode,
        scratch_address: vk::DeviceAddress,
    ) -> VkResult<DynamicBlasBuild> {
        let align = ctx
            .require_rt_properties()?
            .min_acceleration_structure_scratch_offset_alignment
            .max(1) as u64;
        if scratch_address == 0 || !scratch_address.is_multiple_of(align) {
            return Err(VkError::InvalidArgument(format!(
                "BLAS scratch address {scratch_address:#x} is not {align}-byte aligned"
            )));
        }
        let vk_mode = match mode {
            BlasMode::Build => vk::BuildAccelerationStructureModeKHR::BUILD,
            BlasMode::Update if !self.built => {
                return Err(VkError::InvalidArgument(
                    "a BLAS refit needs a previous build".into(),
                ))
            }
            BlasMode::Update => vk::BuildAccelerationStructureModeKHR::UPDATE,
        };
        Ok(DynamicBlasBuild {
            accel: self.accel.raw,
            mode: vk_mode,
            flags: self.flags.to_vk(),
            geometries: self.geometries.iter().map(triangle_geometry).collect(),
            ranges: build_ranges(&self.geometries),
            scratch_address,
        })
    }

    /// Destroy the structure. The GPU must no longer use it.
    pub fn destroy(self, ctx: &Context) {
        self.accel.destroy(ctx);
    }
}

/// One prepared [`DynamicBlas`] build or refit ([`DynamicBlas::prepare`]).
#[derive(Debug)]
pub struct DynamicBlasBuild {
    accel: vk::AccelerationStructureKHR,
    mode: vk::BuildAccelerationStructureModeKHR,
    flags: vk::BuildAccelerationStructureFlagsKHR,
    geometries: Vec<vk::AccelerationStructureGeometryKHR<'static>>,
    ranges: Vec<vk::AccelerationStructureBuildRangeInfoKHR>,
    scratch_address: vk::DeviceAddress,
}

/// Records `builds` in one `vkCmdBuildAccelerationStructuresKHR`, so the driver may run them
/// side by side, each structure at most once. No barriers are recorded.
pub fn cmd_dynamic_blas_builds(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    builds: &[DynamicBlasBuild],
) -> VkResult<()> {
    if builds.is_empty() {
        return Ok(());
    }
    let loader = ctx.accel_loader()?;
    let infos: Vec<_> = builds
        .iter()
        .map(|b| {
            let info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
                .ty(vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL)
                .flags(b.flags)
                .mode(b.mode)
                .dst_acceleration_structure(b.accel)
                .geometries(&b.geometries)
                .scratch_data(vk::DeviceOrHostAddressKHR {
                    device_address: b.scratch_address,
                });
            match b.mode {
                vk::BuildAccelerationStructureModeKHR::UPDATE => {
                    info.src_acceleration_structure(b.accel)
                }
                _ => info,
            }
        })
        .collect();
    let ranges: Vec<&[vk::AccelerationStructureBuildRangeInfoKHR]> =
        builds.iter().map(|b| b.ranges.as_slice()).collect();
    // SAFETY: each structure's storage was sized by the build-size query for its geometries
    // and counts (unchanged since `create`); `prepare` checked each scratch address's
    // alignment and the caller gives every build its own scratch range; an update has
    // src == dst, built before with ALLOW_UPDATE and the same geometry; callers pass each
    // structure once per call (the validation layer checks overlaps in the tests).
    unsafe { loader.cmd_build_acceleration_structures(cmd, &infos, &ranges) };
    Ok(())
}

/// Mirror of `VkAccelerationStructureInstanceKHR` (64 bytes, `bytemuck::Pod`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TlasInstance {
    /// 3x4 row-major object-to-world transform.
    pub transform: [f32; 12],
    /// Bits 0..24: custom index (`gl_InstanceCustomIndexEXT`); bits 24..32: visibility mask.
    pub custom_index_and_mask: u32,
    /// Bits 0..24: SBT record offset; bits 24..32: `VkGeometryInstanceFlagsKHR`.
    pub sbt_offset_and_flags: u32,
    /// Device address of the BLAS; 0 makes the instance inactive (never hit).
    pub blas_address: u64,
}

const _: () = assert!(std::mem::size_of::<TlasInstance>() == 64);
const _: () = assert!(
    std::mem::size_of::<TlasInstance>()
        == std::mem::size_of::<vk::AccelerationStructureInstanceKHR>()
);

/// Pack a 24-bit value and an 8-bit value like the C bitfields `x:24; y:8`.
pub fn pack_24_8(low24: u32, high8: u8) -> u32 {
    (low24 & 0x00ff_ffff) | ((high8 as u32) << 24)
}

impl TlasInstance {
    /// The identity 3x4 transform.
    pub const IDENTITY: [f32; 12] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];

    /// Build an instance. `custom_index` and `sbt_offset` keep their low 24 bits.
    pub fn new(
        transform: [f32; 12],
        custom_index: u32,
        mask: u8,
        sbt_offset: u32,
        flags: vk::GeometryInstanceFlagsKHR,
        blas_address: u64,
    ) -> Self {
        Self {
            transform,
            custom_index_and_mask: pack_24_8(custom_index, mask),
            sbt_offset_and_flags: pack_24_8(sbt_offset, flags.as_raw() as u8),
            blas_address,
        }
    }

    /// A 3x4 row-major transform from a uniform scale and translation.
    pub fn scale_translate(scale: [f32; 3], translate: [f32; 3]) -> [f32; 12] {
        [
            scale[0],
            0.0,
            0.0,
            translate[0],
            0.0,
            scale[1],
            0.0,
            translate[1],
            0.0,
            0.0,
            scale[2],
            translate[2],
        ]
    }

    /// Custom index (24 bits).
    pub fn custom_index(&self) -> u32 {
        self.custom_index_and_mask & 0x00ff_ffff
    }

    /// Visibility mask.
    pub fn mask(&self) -> u8 {
        (self.custom_index_and_mask >> 24) as u8
    }

    /// SBT record offset (24 bits).
    pub fn sbt_offset(&self) -> u32 {
        self.sbt_offset_and_flags & 0x00ff_ffff
    }

    /// Instance flags.
    pub fn flags(&self) -> vk::GeometryInstanceFlagsKHR {
        vk::GeometryInstanceFlagsKHR::from_raw(self.sbt_offset_and_flags >> 24)
    }

    /// Set the custom index.
    pub fn set_custom_index(&mut self, v: u32) {
        self.custom_index_and_mask = pack_24_8(v, self.mask());
    }

    /// Set the mask.
    pub fn set_mask(&mut self, m: u8) {
        self.custom_index_and_mask = pack_24_8(self.custom_index(), m);
    }

    /// Set the SBT record offset.
    pub fn set_sbt_offset(&mut self, v: u32) {
        self.sbt_offset_and_flags = pack_24_8(v, self.flags().as_raw() as u8);
    }

    /// Set the flags.
    pub fn set_flags(&mut self, f: vk::GeometryInstanceFlagsKHR) {
        self.sbt_offset_and_flags = pack_24_8(self.sbt_offset(), f.as_raw() as u8);
    }
}

/// Build mode of a TLAS command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TlasMode {
    /// Full rebuild.
    Build,
    /// Refit in place (`src == dst`); instance count must equal the last build's.
    Update,
}

/// A top-level structure that keeps its storage and scratch across rebuilds and refits.
#[derive(Debug)]
pub struct Tlas {
    name: String,
    flags: AsBuildFlags,
    accel: Option<AccelStruct>,
    scratch: Option<Buffer>,
    scratch_base: vk::DeviceAddress,
    capacity: u32,
    built_count: Option<u32>,
    reallocations: u32,
}

impl Tlas {
    /// An empty TLAS; storage is created by the first build.
    pub fn new(name: &str, flags: AsBuildFlags) -> Self {
        Self {
            name: name.to_owned(),
            flags,
            accel: None,
            scratch: None,
            scratch_base: 0,
            capacity: 0,
            built_count: None,
            reallocations: 0,
        }
    }

    /// The structure (after the first build).
    pub fn accel(&self) -> Option<&AccelStruct> {
        self.accel.as_ref()
    }

    /// Raw handle (null before the first build).
    pub fn raw(&self) -> vk::AccelerationStructureKHR {
        self.accel.as_ref().map(|a| a.raw).unwrap_or_default()
    }

    /// Instance count the storage is sized for.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// How many times storage was (re)created.
    pub fn reallocations(&self) -> u32 {
        self.reallocations
    }

    /// Instance count of the last build.
    pub fn built_count(&self) -> Option<u32> {
        self.built_count
    }

    fn geometry(
        instance_address: vk::DeviceAddress,
    ) -> vk::AccelerationStructureGeometryKHR<'static> {
        let instances = vk::AccelerationStructureGeometryInstancesDataKHR::default()
            .array_of_pointers(false)
            .data(vk::DeviceOrHostAddressConstKHR {
                device_address: instance_address,
            });
        vk::AccelerationStructureGeometryKHR::default()
            .geometry_type(vk::GeometryTypeKHR::INSTANCES)
            .geometry(vk::AccelerationStructureGeometryDataKHR { instances })
    }

    /// Make sure storage and scratch fit `count` instances (no GPU work). Returns true if storage
    /// was (re)created: the old one is destroyed, so the GPU must not be using it.
    pub fn prepare(&mut self, ctx: &Context, count: u32) -> VkResult<bool> {
        let loader = ctx.accel_loader()?;
        let props = ctx.require_rt_properties()?;
        if count <= self.capacity && self.accel.is_some() {
            return Ok(false);
        }
        let capacity = count.max(1).next_power_of_two().max(16);
        let geometry = [Self::geometry(0)];
        let info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
            .ty(vk::AccelerationStructureTypeKHR::TOP_LEVEL)
            .flags(self.flags.to_vk())
            .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
            .geometries(&geometry);
        let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
        // SAFETY: valid instance-geometry description; one count for one geometry.
        unsafe {
            loader.get_acceleration_structure_build_sizes(
                vk::AccelerationStructureBuildTypeKHR::DEVICE,
                &info,
                &[capacity],
                &mut sizes,
            )
        };
        let align = props
            .min_acceleration_structure_scratch_offset_alignment
            .max(1) as u64;
        let scratch_size = sizes
            .build_scratch_size
            .max(sizes.update_scratch_size)
            .max(1);
        let accel = AccelStruct::create(
            ctx,
            &self.name,
            AsLevel::Top,
            sizes.acceleration_structure_size,
        )?;
        let scratch = match Buffer::create(
            ctx,
            &BufferDesc::new(
                "tlas scratch",
                scratch_size + align,
                SCRATCH_USAGE,
                MemLocation::GpuOnly,
            )
            .with_alignment(align),
        ) {
            Ok(s) => s,
            Err(e) => {
                accel.destroy(ctx);
                return Err(e);
            }
        };
        if let Some(old) = self.accel.replace(accel) {
            old.destroy(ctx);
        }
        if let Some(old) = self.scratch.replace(scratch) {
            old.destroy(ctx);
        }
        self.scratch_base = align_up(
            self.scratch
                .as_ref()
                .and_then(|s| s.device_address())
                .unwrap_or(0),
            align,
        );
        self.capacity = capacity;
        self.built_count = None;
        self.reallocations += 1;
        Ok(true)
    }

    /// Record a build or refit into `cmd`. Call [`Tlas::prepare`] first (for `Build`). The
    /// instance data (`count` × [`TlasInstance`] at `instance_address`, 16-byte aligned) must be
    /// written before; barriers for transfer writes before and shader reads after are included.
    pub fn cmd_build(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        instance_address: vk::DeviceAddress,
        count: u32,
        mode: TlasMode,
    ) -> VkResult<()> {
        let loader = ctx.accel_loader()?;
        let accel = self.accel.as_ref().ok_or_else(|| {
            VkError::InvalidArgument(format!(
                "TLAS '{}' has no storage: call prepare()",
                self.name
            ))
        })?;
        if count > self.capacity {
            return Err(VkError::InvalidArgument(format!(
                "TLAS '{}' holds {} instances, {count} requested",
                self.name, self.capacity
            )));
        }
        if !instance_address.is_multiple_of(16) {
            return Err(VkError::InvalidArgument(
                "TLAS instance address must be 16-byte aligned".into(),
            ));
        }
        let vk_mode = match mode {
            TlasMode::Build => vk::BuildAccelerationStructureModeKHR::BUILD,
            TlasMode::Update => {
                if !self.flags.allow_update {
                    return Err(VkError::InvalidArgument(format!(
                        "TLAS '{}' was not created with allow_update",
                        self.name
                    )));
                }
                if self.built_count != Some(count) {
                    return Err(VkError::InvalidArgument(format!(
                        "TLAS '{}' update needs the instance count of the last build ({:?}), got {count}",
                        self.name, self.built_count
                    )));
                }
                vk::BuildAccelerationStructureModeKHR::UPDATE
            }
        };
        let geometry = [Self::geometry(instance_address)];
        let mut info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
            .ty(vk::AccelerationStructureTypeKHR::TOP_LEVEL)
            .flags(self.flags.to_vk())
            .mode(vk_mode)
            .dst_acceleration_structure(accel.raw)
            .geometries(&geometry)
            .scratch_data(vk::DeviceOrHostAddressKHR {
                device_address: self.scratch_base,
            });
        if mode == TlasMode::Update {
            info = info.src_acceleration_structure(accel.raw);
        }
        let range = [vk::AccelerationStructureBuildRangeInfoKHR {
            primitive_count: count,
            primitive_offset: 0,
            first_vertex: 0,
            transform_offset: 0,
        }];
        // Instance data written by transfers/shaders and earlier uses of the TLAS/scratch.
        cmd_memory_barrier(ctx, cmd, Access::ALL, Access::AS_BUILD_RW);
        // SAFETY: storage and scratch were sized by `prepare` for >= `count` instances (checked
        // above); for updates src == dst was built with ALLOW_UPDATE and the same count.
        unsafe { loader.cmd_build_acceleration_structures(cmd, &[info], &[&range]) };
        cmd_memory_barrier(ctx, cmd, Access::AS_BUILD_WRITE, Access::ALL);
        self.built_count = Some(count);
        Ok(())
    }

    /// Full build from `instances` (a buffer of [`TlasInstance`] with [`AS_INPUT_USAGE`]),
    /// submitted and waited for. Storage is reused when large enough.
    pub fn build(&mut self, ctx: &Context, instances: &Buffer, count: u32) -> VkResult<()> {
        self.check_instances(instances, count)?;
        self.prepare(ctx, count)?;
        let address = instances.address()?;
        ctx.submit_and_wait(|cmd| self.cmd_build(ctx, cmd, address, count, TlasMode::Build))?
    }

    /// Refit (mode UPDATE, src = dst) with new instance transforms; same count as the last build.
    pub fn update(&mut self, ctx: &Context, instances: &Buffer, count: u32) -> VkResult<()> {
        self.check_instances(instances, count)?;
        let address = instances.address()?;
        ctx.submit_and_wait(|cmd| self.cmd_build(ctx, cmd, address, count, TlasMode::Update))?
    }

    /// [`Tlas::build`] or [`Tlas::update`] in the same submission as the uploads pending on
    /// `up` (the instance data among them), one wait for both.
    pub fn build_after_uploads(
        &mut self,
        ctx: &Context,
        up: &mut crate::staging::StagingUploader,
        instances: &Buffer,
        count: u32,
        mode: TlasMode,
    ) -> VkResult<()> {
        self.check_instances(instances, count)?;
        if mode == TlasMode::Build {
            self.prepare(ctx, count)?;
        }
        let address = instances.address()?;
        up.flush_then(ctx, |cmd| self.cmd_build(ctx, cmd, address, count, mode))?
    }

    fn check_instances(&self, instances: &Buffer, count: u32) -> VkResult<()> {
        if (count as u64) * 64 > instances.size() {
            return Err(VkError::OutOfBounds {
                name: instances.name().to_owned(),
                offset: 0,
                end: count as u64 * 64,
                size: instances.size(),
            });
        }
        Ok(())
    }

    /// Destroy storage and scratch.
    pub fn destroy(mut self, ctx: &Context) {
        if let Some(a) = self.accel.take() {
            a.destroy(ctx);
        }
        if let Some(s) = self.scratch.take() {
            s.destroy(ctx);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instance_packing_roundtrips() {
        let mut i = TlasInstance::new(
            TlasInstance::IDENTITY,
            0x12_3456,
            0xAB,
            0x00_0102,
            vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE,
            42,
        );
        assert_eq!(i.custom_index(), 0x12_3456);
        assert_eq!(i.mask(), 0xAB);
        assert_eq!(i.sbt_offset(), 0x102);
        assert_eq!(i.flags(), vk::GeometryInstanceFlagsKHR::FORCE_OPAQUE);
        assert_eq!(i.custom_index_and_mask, 0xAB12_3456);
        i.set_mask(0x01);
        i.set_custom_index(0xFFFF_FFFF);
        assert_eq!(i.custom_index(), 0xFF_FFFF);
        assert_eq!(i.mask(), 1);
        i.set_flags(vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE);
        i.set_sbt_offset(7);
        assert_eq!(i.sbt_offset(), 7);
        assert_eq!(
            i.flags(),
            vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE
        );
    }

    #[test]
    fn layout_matches_ash() {
        let ours = TlasInstance::new(
            TlasInstance::scale_translate([2.0, 3.0, 4.0], [5.0, 6.0, 7.0]),
            77,
            0x0F,
            3,
            vk::GeometryInstanceFlagsKHR::FORCE_NO_OPAQUE,
            0xDEAD_BEEF,
        );
        let theirs = vk::AccelerationStructureInstanceKHR {
            transform: vk::TransformMatrixKHR {
                matrix: ours.transform,
            },
            instance_custom_index_and_mask: vk::Packed24_8::new(77, 0x0F),
            instance_shader_binding_table_record_offset_and_flags: vk::Packed24_8::new(
                3,
                vk::GeometryInstanceFlagsKHR::FORCE_NO_OPAQUE.as_raw() as u8,
            ),
            acceleration_structure_reference: vk::AccelerationStructureReferenceKHR {
                device_handle: 0xDEAD_BEEF,
            },
        };
        // SAFETY: the ash struct is a plain 64-byte C struct without padding.
        let theirs_bytes: [u8; 64] = unsafe { std::mem::transmute(theirs) };
        assert_eq!(bytemuck::bytes_of(&ours), &theirs_bytes[..]);
    }
}
