//! The deformation pass: skinned and morphed geometry, deformed on the GPU.
//!
//! Every deformation of the scene (`Scene::deformations`) gets its own deformed vertex streams
//! (positions `vec3`, normals `vec3`, tangents `vec4`: the layouts of the primitive table),
//! written by `shaders/deform.comp`, its own primitive-table entry (render-primitive count +
//! deformation index) sharing UVs, colours and indices with the source primitive, and — on
//! ray-tracing devices — its own BLAS over the deformed positions, built with `ALLOW_UPDATE`,
//! refit while its deformation changes and rebuilt every
//! [`crate::GpuSceneOptions::max_blas_refits_before_rebuild`] refits (the first time sooner,
//! by a phase of its own: deformations built together then do not all rebuild at once).
//!
//! Uploads: morph-target deltas, joints and weights once per render primitive when the
//! deformations are (re)created; per sync only the joint matrices of the skins and the morph
//! weights of the dirty deformations, and only those are dispatched and refit.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use lucent_scene::{Deformation, DeformedVertices, MorphTarget, Scene};
use lucent_vk::{
    vk, Access, AsBuildFlags, AsScratch, BlasDesc, BlasMode, Buffer, Context, DynamicBlas,
    Pipeline, PipelineLayout, StagingUploader,
};

use crate::buffers::{self, GpuArray};
use crate::error::{RenderError, Result};
use crate::gpu_types::GltfRenderPrimitive;
use crate::vertex::GeometryBuffers;

const SHADER: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/deform.comp.spv"));
/// Invocations per workgroup (`local_size_x` of the shader).
const GROUP: u32 = 64;
/// Most workgroups of one dispatch (the guaranteed `maxComputeWorkGroupCount[0]`).
const MAX_GROUPS: u32 = 65_535;
/// Stream alignment inside the deformation buffers.
const ALIGN: u64 = 16;

/// Bit of [`DeformJob::flags`]: normals are flat (recomputed from the deformed triangle).
const FLAT_NORMALS: u32 = 1;

/// One deformation as the shader reads it (`DeformJob` in `shaders/deform.comp`, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub(crate) struct DeformJob {
    pub base_positions: u64,
    pub base_normals: u64,
    pub base_tangents: u64,
    pub morph_positions: u64,
    pub morph_normals: u64,
    pub morph_tangents: u64,
    pub joints: u64,
    pub skin_weights: u64,
    pub joint_matrices: u64,
    pub morph_weights: u64,
    pub out_positions: u64,
    pub out_normals: u64,
    pub out_tangents: u64,
    pub vertex_count: u32,
    pub target_count: u32,
    pub influence_sets: u32,
    pub joint_count: u32,
    pub flags: u32,
    pub _pad: [u32; 3],
}

const _: () = assert!(std::mem::size_of::<DeformJob>() == 136);

/// Push constants of the shader.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Push {
    jobs: u64,
    index: u32,
    first: u32,
}

fn align(v: u64) -> u64 {
    v.div_ceil(ALIGN) * ALIGN
}

/// The compute pipeline (made once per mirror, on the first scene with deformations).
pub(crate) struct DeformPipeline {
    layout: PipelineLayout,
    pipeline: Pipeline,
}

impl DeformPipeline {
    pub(crate) fn new(ctx: &Context) -> Result<Self> {
        let layout = PipelineLayout::create(
            ctx,
            &[],
            std::mem::size_of::<Push>() as u32,
            vk::ShaderStageFlags::COMPUTE,
        )?;
        match lucent_vk::spirv_words(SHADER).and_then(|w| Pipeline::compute(ctx, &w, &layout)) {
            Ok(pipeline) => Ok(Self { layout, pipeline }),
            Err(e) => {
                layout.destroy(ctx);
                Err(e.into())
            }
        }
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
    }
}

/// Where one deformation's data lives, and its BLAS.
pub(crate) struct DeformEntry {
    pub render_prim: u32,
    pub skin: Option<u32>,
    pub vertex_count: u32,
    pub target_count: u32,
    /// Byte offset of the morph weights in the dynamic buffer.
    weights_offset: u64,
    /// Byte offsets of the deformed streams in the output buffer.
    pub positions: u64,
    pub normals: Option<u64>,
    pub tangents: Option<u64>,
    blas: Option<DynamicBlas>,
    /// Byte offset of this BLAS's scratch range.
    scratch_offset: u64,
    refits: u32,
}

/// What one deformation pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct DeformPassReport {
    pub deformed: usize,
    pub vertices: u64,
    pub blas_refit: usize,
    pub blas_rebuilt: usize,
    pub upload_bytes: u64,
}

/// Every deformation's buffers and BLAS (re-created whenever the deformation list or the
/// geometry changes).
pub(crate) struct Deformer {
    entries: Vec<DeformEntry>,
    /// Morph deltas, joints and skin weights (static).
    inputs: Buffer,
    /// Joint matrices per skin, then morph weights per deformation (per sync).
    dynamic: Buffer,
    /// Deformed streams.
    outputs: Buffer,
    jobs: GpuArray,
    /// Skin → (byte offset in `dynamic`, joint count).
    skins: BTreeMap<u32, (u64, u32)>,
    /// Primitive-table entries of the deformations, in order.
    records: Vec<GltfRenderPrimitive>,
    scratch: Option<AsScratch>,
    /// How the deformed BLAS are built (`ALLOW_UPDATE`, fast trace or fast build).
    blas_flags: AsBuildFlags,
}

/// Bytes of a slice as a `u8` slice.
fn bytes_of<T: Pod>(v: &[T]) -> &[u8] {
    bytemuck::cast_slice(v)
}

/// Byte offsets of one render primitive's static inputs in the input buffer.
#[derive(Default, Clone, Copy)]
struct InputLayout {
    target_count: u32,
    morph_positions: Option<u64>,
    morph_normals: Option<u64>,
    morph_tangents: Option<u64>,
    joints: Option<u64>,
    weights: Option<u64>,
    influence_sets: u32,
    flat_normals: bool,
}

impl Deformer {
    /// Buffers, jobs and BLAS of every deformation of `scene`, inputs queued on `up`; `None`
    /// when the scene has none. Nothing is dispatched or built yet (see [`Deformer::run`]).
    pub(crate) fn build(
        ctx: &Context,
        up: &mut StagingUploader,
        scene: &Scene,
        geometry: &GeometryBuffers,
        fast_trace: bool,
    ) -> Result<Option<Self>> {
        let defs = scene.deformations();
        if defs.is_empty() {
            return Ok(None);
        }
        let base = geometry.records();
        let layouts = geometry.layouts();
        let usage = buffers::array_usage(ctx);

        // Static inputs, once per render primitive.
        let prims: BTreeSet<u32> = defs.iter().map(|d| d.render_prim).collect();
        let mut input_bytes: Vec<u8> = Vec::new();
        let mut input_of: BTreeMap<u32, InputLayout> = BTreeMap::new();
        for &p in &prims {
            let Some(src) = layouts.get(p as usize) else {
                return Err(deform_error(p, "no such render primitive".into()));
            };
            let inputs = scene.deform_inputs(p)?;
            let vc = src.vertex_count as usize;
            if inputs.vertex_count as usize != vc {
                return Err(deform_error(
                    p,
                    format!(
                        "{} deformation vertices, the geometry has {vc}",
                        inputs.vertex_count
                    ),
                ));
            }
            let mut put = |data: &[u8]| -> u64 {
                let o = input_bytes.len() as u64;
                input_bytes.extend_from_slice(data);
                input_bytes.resize(align(input_bytes.len() as u64) as usize, 0);
                o
            };
            let mp = target_deltas(&inputs.targets, vc, p, |t| &t.positions)?;
            let mn = if src.normals.is_some() && !inputs.flat_normals {
                target_deltas(&inputs.targets, vc, p, |t| &t.normals)?
            } else {
                None
            };
            let mt = if src.tangents.is_some() {
                target_deltas(&inputs.targets, vc, p, |t| &t.tangents)?
            } else {
                None
            };
            let sets = inputs.influence_sets as usize;
            if inputs.joints.len() != sets * vc || inputs.weights.len() != sets * vc {
                return Err(deform_error(
                    p,
                    format!(
                        "{} joints / {} weights for {sets} influence sets of {vc} vertices",
                        inputs.joints.len(),
                        inputs.weights.len()
                    ),
                ));
            }
            let layout = InputLayout {
                target_count: inputs.targets.len() as u32,
                morph_positions: mp.map(|d| put(bytes_of(&d))),
                morph_normals: mn.map(|d| put(bytes_of(&d))),
                morph_tangents: mt.map(|d| put(bytes_of(&d))),
                joints: (sets > 0).then(|| put(bytes_of(&inputs.joints))),
                weights: (sets > 0).then(|| put(bytes_of(&inputs.weights))),
                influence_sets: inputs.influence_sets,
                flat_normals: inputs.flat_normals,
            };
            input_of.insert(p, layout);
        }

        // Dynamic data: joint matrices per skin, then weights per deformation.
        let mut dynamic_size = 0u64;
        let mut skins: BTreeMap<u32, (u64, u32)> = BTreeMap::new();
        for d in defs {
            if let Some(s) = skin_of(d) {
                if let std::collections::btree_map::Entry::Vacant(slot) = skins.entry(s) {
                    let joints = scene.joint_matrices(s).len() as u32;
                    slot.insert((dynamic_size, joints));
                    dynamic_size += align(joints as u64 * 64);
                }
            }
        }
        // Outputs and entries.
        let mut out_size = 0u64;
        let mut entries: Vec<DeformEntry> = Vec::with_capacity(defs.len());
        for d in defs {
            let src = &layouts[d.render_prim as usize];
            let vc = src.vertex_count as u64;
            let mut place = |bytes: u64| {
                let o = out_size;
                out_size += align(bytes);
                o
            };
            let positions = place(vc * 12);
            let normals = src.normals.map(|_| place(vc * 12));
            let tangents = src.tangents.map(|_| place(vc * 16));
            let target_count = input_of.get(&d.render_prim).map_or(0, |i| i.target_count);
            let weights_offset = dynamic_size;
            dynamic_size += align(target_count as u64 * 4);
            entries.push(DeformEntry {
                render_prim: d.render_prim,
                skin: skin_of(d),
                vertex_count: src.vertex_count,
                target_count,
                weights_offset,
                positions,
                normals,
                tangents,
                blas: None,
                scratch_offset: 0,
                refits: 0,
            });
        }

        let inputs = buffers::create(ctx, "deform inputs", input_bytes.len() as u64, usage)?;
        let dynamic = match buffers::create(ctx, "deform joints+weights", dynamic_size, usage) {
            Ok(b) => b,
            Err(e) => {
                inputs.destroy(ctx);
                return Err(e);
            }
        };
        let outputs = match buffers::create(ctx, "deformed vertices", out_size, usage) {
            Ok(b) => b,
            Err(e) => {
                inputs.destroy(ctx);
                dynamic.destroy(ctx);
                return Err(e);
            }
        };
        let jobs = match GpuArray::new(
            ctx,
            "deform jobs",
            std::mem::size_of::<DeformJob>() as u64,
            entries.len(),
        ) {
            Ok(j) => j,
            Err(e) => {
                inputs.destroy(ctx);
                dynamic.destroy(ctx);
                outputs.destroy(ctx);
                return Err(e);
            }
        };
        let mut me = Self {
            entries,
            inputs,
            dynamic,
            outputs,
            jobs,
            skins,
            records: Vec::new(),
            scratch: None,
            blas_flags: AsBuildFlags {
                prefer_fast_trace: fast_trace,
                allow_update: true,
                allow_compaction: false,
            },
        };
        if let Err(e) = me.finish_build(ctx, up, base, &input_bytes, &input_of, geometry) {
            me.destroy(ctx);
            return Err(e);
        }
        Ok(Some(me))
    }

    fn finish_build(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        base: &[GltfRenderPrimitive],
        input_bytes: &[u8],
        input_of: &BTreeMap<u32, InputLayout>,
        geometry: &GeometryBuffers,
    ) -> Result<()> {
        if !input_bytes.is_empty() {
            up.write(ctx, &self.inputs, 0, input_bytes)?;
        }
        let inputs = self.inputs.address()?;
        let dynamic = self.dynamic.address()?;
        let outputs = self.outputs.address()?;
        let at = |base: u64, o: Option<u64>| o.map_or(0, |o| base + o);
        let mut jobs = Vec::with_capacity(self.entries.len());
        let mut records = Vec::with_capacity(self.entries.len());
        for e in &self.entries {
            let src = base
                .get(e.render_prim as usize)
                .copied()
                .unwrap_or_default();
            let input = input_of.get(&e.render_prim).copied().unwrap_or_default();
            let (joint_matrices, joint_count) = e
                .skin
                .and_then(|s| self.skins.get(&s))
                .map_or((0, 0), |&(o, n)| (dynamic + o, n));
            let skinned = e.skin.is_some() && input.influence_sets > 0;
            let out_positions = outputs + e.positions;
            let out_normals = at(outputs, e.normals);
            let out_tangents = at(outputs, e.tangents);
            jobs.push(DeformJob {
                base_positions: src.positions,
                base_normals: src.normals,
                base_tangents: src.tangents,
                morph_positions: at(inputs, input.morph_positions),
                morph_normals: at(inputs, input.morph_normals),
                morph_tangents: at(inputs, input.morph_tangents),
                joints: if skinned { at(inputs, input.joints) } else { 0 },
                skin_weights: if skinned {
                    at(inputs, input.weights)
                } else {
                    0
                },
                joint_matrices,
                morph_weights: if e.target_count > 0 {
                    dynamic + e.weights_offset
                } else {
                    0
                },
                out_positions,
                out_normals,
                out_tangents,
                vertex_count: e.vertex_count,
                target_count: e.target_count,
                influence_sets: if skinned { input.influence_sets } else { 0 },
                joint_count,
                flags: if input.flat_normals { FLAT_NORMALS } else { 0 },
                _pad: [0; 3],
            });
            records.push(GltfRenderPrimitive {
                positions: out_positions,
                normals: out_normals,
                tangents: out_tangents,
                ..src
            });
        }
        self.jobs.write(ctx, up, 0, &jobs)?;
        self.records = records;

        if ctx.ray_tracing() {
            let mut scratch = 0u64;
            for e in &mut self.entries {
                let Some(mut g) = geometry.triangle_geometry(e.render_prim as usize) else {
                    continue;
                };
                g.vertex_address = outputs + e.positions;
                let blas = DynamicBlas::create(
                    ctx,
                    &BlasDesc {
                        name: format!("deformed blas (primitive {})", e.render_prim),
                        geometries: vec![g],
                        flags: self.blas_flags,
                    },
                )?;
                e.scratch_offset = scratch;
                scratch += blas
                    .scratch_size(BlasMode::Build)
                    .max(blas.scratch_size(BlasMode::Update));
                e.blas = Some(blas);
            }
            if scratch > 0 {
                self.scratch = Some(AsScratch::create(ctx, "deformed blas scratch", scratch)?);
            }
        }
        Ok(())
    }

    /// Primitive-table entries of the deformations (entry `render-primitive count + i`).
    pub(crate) fn records(&self) -> &[GltfRenderPrimitive] {
        &self.records
    }

    /// Number of deformations.
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }

    /// Vertices over all deformations.
    pub(crate) fn vertex_total(&self) -> u64 {
        self.entries.iter().map(|e| e.vertex_count as u64).sum()
    }

    /// Read deformation `d`'s deformed streams back (empty streams where the source has
    /// none); `None` for an index past the deformations.
    pub(crate) fn read(&self, ctx: &Context, d: usize) -> Result<Option<DeformedVertices>> {
        let Some(e) = self.entries.get(d) else {
            return Ok(None);
        };
        let vc = e.vertex_count as u64;
        let read = |offset: Option<u64>, stride: u64| -> Result<Vec<u8>> {
            match offset {
                Some(o) if vc > 0 => Ok(ctx.read_buffer(&self.outputs, o, vc * stride)?),
                _ => Ok(Vec::new()),
            }
        };
        let positions = read(Some(e.positions), 12)?;
        let normals = read(e.normals, 12)?;
        let tangents = read(e.tangents, 16)?;
        Ok(Some(DeformedVertices {
            positions: bytemuck::pod_collect_to_vec(&positions),
            normals: bytemuck::pod_collect_to_vec(&normals),
            tangents: bytemuck::pod_collect_to_vec(&tangents),
        }))
    }

    /// Device address of deformation `d`'s BLAS, 0 when it has none.
    pub(crate) fn blas_address(&self, d: usize) -> u64 {
        self.entries
            .get(d)
            .and_then(|e| e.blas.as_ref())
            .map_or(0, |b| b.accel().address())
    }

    /// The BLAS of every deformation that has one.
    pub(crate) fn structures(&self) -> impl Iterator<Item = (usize, &lucent_vk::AccelStruct)> {
        self.entries
            .iter()
            .enumerate()
            .filter_map(|(d, e)| e.blas.as_ref().map(|b| (d, b.accel())))
    }

    /// The deformed-vertex buffer and the entries' stream offsets in it.
    pub(crate) fn outputs(&self) -> &Buffer {
        &self.outputs
    }

    /// Upload the joint matrices and morph weights of `list` (deformation indices).
    fn upload(
        &self,
        ctx: &Context,
        up: &mut StagingUploader,
        scene: &Scene,
        list: &[u32],
    ) -> Result<u64> {
        let defs = scene.deformations();
        let mut bytes = 0u64;
        let mut skins: BTreeSet<u32> = BTreeSet::new();
        for &d in list {
            let (Some(e), Some(def)) = (self.entries.get(d as usize), defs.get(d as usize)) else {
                continue;
            };
            if e.target_count > 0 {
                let mut w: Vec<f32> = def.weights.clone();
                w.resize(e.target_count as usize, 0.0);
                up.write(ctx, &self.dynamic, e.weights_offset, bytes_of(&w))?;
                bytes += w.len() as u64 * 4;
            }
            if let Some(s) = e.skin {
                skins.insert(s);
            }
        }
        for s in skins {
            let Some(&(offset, count)) = self.skins.get(&s) else {
                continue;
            };
            let m = scene.joint_matrices(s);
            let n = m.len().min(count as usize);
            if n == 0 {
                continue;
            }
            let cols: Vec<[f32; 16]> = m[..n].iter().map(|m| m.to_cols_array()).collect();
            up.write(ctx, &self.dynamic, offset, bytes_of(&cols))?;
            bytes += n as u64 * 64;
        }
        Ok(bytes)
    }

    /// Record the dispatches of `list`.
    fn cmd_dispatch(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipe: &DeformPipeline,
        list: &[u32],
    ) {
        let jobs = self.jobs.address();
        for &d in list {
            let Some(e) = self.entries.get(d as usize) else {
                continue;
            };
            let mut first = 0u32;
            while first < e.vertex_count {
                let groups = (e.vertex_count - first).div_ceil(GROUP).min(MAX_GROUPS);
                let push = Push {
                    jobs,
                    index: d,
                    first,
                };
                pipe.pipeline.cmd_bind(
                    ctx,
                    cmd,
                    &pipe.layout,
                    &[],
                    bytemuck::bytes_of(&push),
                    vk::ShaderStageFlags::COMPUTE,
                );
                pipe.pipeline.cmd_dispatch(ctx, cmd, groups, 1, 1);
                first = first.saturating_add(groups * GROUP);
            }
        }
    }

    /// Record the BLAS refits/rebuilds of `list`; returns (refit, rebuilt).
    fn cmd_blas(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        list: &[u32],
        rule: BlasRule,
    ) -> Result<(usize, usize)> {
        let Some(scratch) = self.scratch.as_ref().map(|s| s.address()) else {
            return Ok((0, 0));
        };
        // Prepared first, recorded in one call (on an H200 as fast as one call per skin), and
        // only then counted: a failure on the way leaves every structure and counter as it was.
        let mut builds = Vec::with_capacity(list.len());
        let mut planned = Vec::with_capacity(list.len());
        for &d in list {
            let Some(e) = self.entries.get(d as usize) else {
                continue;
            };
            let Some(blas) = &e.blas else { continue };
            let first = !blas.is_built();
            let mode = rule.mode(!first, e.refits);
            builds.push(blas.prepare(ctx, mode, scratch + e.scratch_offset)?);
            planned.push((d as usize, mode, first));
        }
        lucent_vk::cmd_dynamic_blas_builds(ctx, cmd, &builds)?;
        let (mut refit, mut rebuilt) = (0, 0);
        for (d, mode, first) in planned {
            let e = &mut self.entries[d];
            if let Some(blas) = &mut e.blas {
                blas.mark_built();
            }
            match mode {
                BlasMode::Build => {
                    e.refits = if first { rule.phase(d as u32) } else { 0 };
                    rebuilt += 1;
                }
                BlasMode::Update => {
                    e.refits += 1;
                    refit += 1;
                }
            }
        }
        Ok((refit, rebuilt))
    }

    /// Upload, dispatch and refit/rebuild the BLAS of `list` (all when `None`), in one
    /// submission: compute writes → BLAS build reads → (the TLAS build, next) reads.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run(
        &mut self,
        ctx: &Context,
        up: &mut StagingUploader,
        scene: &Scene,
        pipe: &DeformPipeline,
        list: Option<&[u32]>,
        rule: BlasRule,
        timing: Option<&mut PhaseTimes>,
    ) -> Result<DeformPassReport> {
        let all: Vec<u32>;
        let list = match list {
            Some(l) => l,
            None => {
                all = (0..self.entries.len() as u32).collect();
                &all
            }
        };
        let mut report = DeformPassReport {
            upload_bytes: self.upload(ctx, up, scene, list)?,
            ..Default::default()
        };
        if list.is_empty() {
            return Ok(report);
        }
        // Joint matrices, weights, jobs and inputs must be on the GPU before the dispatch.
        up.flush(ctx)?;
        // BLAS exist (and acceleration-structure stages may be named) only with ray tracing.
        let traced = self.scratch.is_some();
        let built = match timing {
            None => ctx.submit_and_wait(|cmd| -> Result<(usize, usize)> {
                // Earlier transfers (uploads) and earlier readers of the outputs (renderers,
                // previous BLAS builds) before the shader writes.
                lucent_vk::cmd_memory_barrier(ctx, cmd, Access::ALL, COMPUTE_RW);
                self.cmd_dispatch(ctx, cmd, pipe, list);
                if !traced {
                    lucent_vk::cmd_memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::ALL);
                    return Ok((0, 0));
                }
                lucent_vk::cmd_memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::AS_BUILD_RW);
                let r = self.cmd_blas(ctx, cmd, list, rule)?;
                // Deformed vertices and BLAS for the TLAS build, renderers and readbacks.
                lucent_vk::cmd_memory_barrier(ctx, cmd, COMPUTE_OR_AS_WRITE, Access::ALL);
                Ok(r)
            })??,
            Some(times) => {
                // The benchmark: the same commands in two fenced submissions, timed apart.
                let t = Instant::now();
                ctx.submit_and_wait(|cmd| {
                    lucent_vk::cmd_memory_barrier(ctx, cmd, Access::ALL, COMPUTE_RW);
                    self.cmd_dispatch(ctx, cmd, pipe, list);
                    lucent_vk::cmd_memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::ALL);
                })?;
                times.dispatch_ms = ms(t);
                let t = Instant::now();
                let r = if traced {
                    ctx.submit_and_wait(|cmd| -> Result<(usize, usize)> {
                        lucent_vk::cmd_memory_barrier(ctx, cmd, Access::ALL, Access::AS_BUILD_RW);
                        let r = self.cmd_blas(ctx, cmd, list, rule)?;
                        lucent_vk::cmd_memory_barrier(
                            ctx,
                            cmd,
                            Access::AS_BUILD_WRITE,
                            Access::ALL,
                        );
                        Ok(r)
                    })??
                } else {
                    (0, 0)
                };
                times.blas_ms = ms(t);
                r
            }
        };
        report.blas_refit = built.0;
        report.blas_rebuilt = built.1;
        report.deformed = list.len();
        report.vertices = list
            .iter()
            .filter_map(|&d| self.entries.get(d as usize))
            .map(|e| e.vertex_count as u64)
            .sum();
        Ok(report)
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        for e in self.entries {
            if let Some(b) = e.blas {
                b.destroy(ctx);
            }
        }
        if let Some(s) = self.scratch {
            s.destroy(ctx);
        }
        self.inputs.destroy(ctx);
        self.dynamic.destroy(ctx);
        self.outputs.destroy(ctx);
        self.jobs.destroy(ctx);
    }
}

/// Wall times of the phases of one sync, recorded only for the benchmark
/// ([`crate::bench::bench_deform`]), which then splits the deformation submission in two.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct PhaseTimes {
    pub dispatch_ms: f64,
    pub blas_ms: f64,
    pub tlas_ms: f64,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// When a deformed BLAS is rebuilt rather than refit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct BlasRule {
    /// Refits in a row after which the next change rebuilds.
    pub max_refits: u32,
}

impl BlasRule {
    /// Refits deformation `d` counts as having done after its first build: deformations built
    /// together (a crowd) then reach the limit on different frames, so each frame rebuilds
    /// about one in `max_refits + 1` of them instead of all at once every so many frames.
    fn phase(self, d: u32) -> u32 {
        self.max_refits.checked_add(1).map_or(0, |span| d % span)
    }

    fn mode(self, built: bool, refits: u32) -> BlasMode {
        if !built || refits >= self.max_refits {
            BlasMode::Build
        } else {
            BlasMode::Update
        }
    }
}

const COMPUTE_RW: Access = Access::new(
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
    ),
);

const COMPUTE_OR_AS_WRITE: Access = Access::new(
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
            | vk::AccessFlags2::ACCELERATION_STRUCTURE_WRITE_KHR.as_raw(),
    ),
);

/// Deltas of one attribute over every target, target-major, zeros where a target has none;
/// `None` when no target has any.
fn target_deltas(
    targets: &[MorphTarget],
    vc: usize,
    prim: u32,
    pick: fn(&MorphTarget) -> &Vec<[f32; 3]>,
) -> Result<Option<Vec<[f32; 3]>>> {
    if targets.iter().all(|t| pick(t).is_empty()) {
        return Ok(None);
    }
    let mut all = Vec::with_capacity(vc * targets.len());
    for (i, t) in targets.iter().enumerate() {
        let d = pick(t);
        match d.len() {
            0 => all.extend(std::iter::repeat_n([0.0f32; 3], vc)),
            n if n == vc => all.extend_from_slice(d),
            n => {
                return Err(deform_error(
                    prim,
                    format!("morph target {i} has {n} entries for {vc} vertices"),
                ))
            }
        }
    }
    Ok(Some(all))
}

fn skin_of(d: &Deformation) -> Option<u32> {
    (d.skin != lucent_scene::flatten::NONE).then_some(d.skin)
}

fn deform_error(prim: u32, message: String) -> RenderError {
    RenderError::Deform { prim, message }
}

#[cfg(test)]
mod tests {
    use lucent_scene::{Scene, Trs};
    use lucent_vk::Access;

    use crate::gpu_scene::{GpuScene, GpuSceneOptions};
    use crate::validate::MismatchKind;

    use super::COMPUTE_RW;

    /// Turn every joint by `angle` about X from where it is.
    fn turn_joints(scene: &mut Scene, angle: f32) {
        let joints: Vec<usize> = scene.model().doc.skins[0]
            .joints
            .iter()
            .map(|j| j.value())
            .collect();
        for n in joints {
            let t = Trs::of_node(&scene.model().doc.nodes[n]);
            let q = glam::Quat::from_array(t.rotation) * glam::Quat::from_rotation_x(angle);
            scene
                .set_node_trs(
                    n,
                    Trs {
                        rotation: q.normalize().to_array(),
                        ..t
                    },
                )
                .unwrap();
        }
        scene.update_world_matrices();
    }

    /// Vertices deformed behind the sync's back, BLAS not refit: the validator's ray queries
    /// (aimed at the deformed triangle) name the stale BLAS while the vertices check out.
    #[test]
    fn a_deformed_blas_that_was_not_refit_is_named() {
        let Some(corpus) = lucent_testdata::corpus() else {
            return;
        };
        let ctx = lucent_vk::testing::validated_context(lucent_vk::testing::validated_config(
            "lucent-render-unit",
        ));
        if !ctx.enabled_features().ray_query {
            return;
        }
        let path = &corpus.model("CesiumMan").path;
        let mut scene = Scene::load(path, &Default::default()).unwrap();
        let options = GpuSceneOptions {
            validate_after_sync: false,
            ..Default::default()
        };
        let mut gpu = GpuScene::with_options(&ctx, &mut scene, options).unwrap();
        turn_joints(&mut scene, 0.6);
        scene.take_dirty();
        {
            let deform = gpu.deform.as_ref().unwrap();
            let pipe = gpu.deform_pipeline.as_ref().unwrap();
            deform
                .upload(&ctx, &mut gpu.uploader, &scene, &[0])
                .unwrap();
            gpu.uploader.flush(&ctx).unwrap();
            ctx.submit_and_wait(|cmd| {
                lucent_vk::cmd_memory_barrier(&ctx, cmd, Access::ALL, COMPUTE_RW);
                deform.cmd_dispatch(&ctx, cmd, pipe, &[0]);
                lucent_vk::cmd_memory_barrier(&ctx, cmd, Access::COMPUTE_WRITE, Access::ALL);
            })
            .unwrap();
        }
        let node = (0..scene.render_nodes().len())
            .find(|&i| scene.deformation_of(i as u32) == Some(0))
            .unwrap();
        let m = gpu.validate(&ctx, &scene).unwrap();
        assert!(
            m.iter()
                .any(|m| m.kind == MismatchKind::Tlas && m.index == Some(node)),
            "{m:?}"
        );
        assert!(
            !m.iter().any(|m| m.kind == MismatchKind::Geometry),
            "the vertices are right: {m:?}"
        );
        // The next sync of a change refits, and the TLAS follows.
        turn_joints(&mut scene, 0.01);
        let r = gpu.update_scene_changes(&ctx, &mut scene).unwrap();
        assert_eq!(r.deformed_blas_refit, 1, "{r:?}");
        let m = gpu.validate(&ctx, &scene).unwrap();
        assert!(m.is_empty(), "{m:?}");
        gpu.destroy(&ctx);
        lucent_vk::testing::finish_clean(ctx);
    }
}
