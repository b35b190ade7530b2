//! The validator's look into the built TLAS: a compute shader with ray queries
//! (`shaders/validate/tlas_probe.comp`) traces one short ray per probe and reports what the
//! acceleration structure itself answers — which instance, custom index and triangle were hit,
//! where, and whether the instance behaves as opaque. The instance buffer can say what was
//! written; only this says what the TLAS was built (or refit) from.

use bytemuck::{Pod, Zeroable};
use lucent_vk::{
    vk, AccelStruct, Buffer, BufferDesc, Context, DescriptorBinding, DescriptorPool,
    DescriptorSetLayout, DescriptorWrite, MemLocation, Pipeline, PipelineLayout,
};

use crate::error::Result;

const SHADER: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/tlas_probe.comp.spv"));
const GROUP: u32 = 64;

/// One probe ray (std430 layout of `ProbeRay` in the shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(crate) struct ProbeRay {
    pub origin: [f32; 3],
    pub tmin: f32,
    pub dir: [f32; 3],
    pub tmax: f32,
    /// The TLAS instance (render node) the ray is aimed at.
    pub instance: u32,
    pub _pad: [u32; 3],
}

/// What the TLAS answered for one probe (`ProbeResult` in the shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(crate) struct ProbeResult {
    /// Triangle candidates of the probed instance on the segment.
    pub hits: u32,
    /// `instanceCustomIndex` of the hit nearest the segment's middle.
    pub custom_index: u32,
    /// Primitive (triangle) index of that hit.
    pub primitive: u32,
    /// Bit 0: committed as opaque; bit 1: reported as a non-opaque candidate.
    pub opacity: u32,
    /// Ray parameter of that hit.
    pub t: f32,
    /// Candidates of instances at or past the render-node count.
    pub stray: u32,
    pub _pad: [u32; 2],
}

pub(crate) const OPACITY_OPAQUE: u32 = 1;
pub(crate) const OPACITY_NON_OPAQUE: u32 = 2;

const _: () = assert!(std::mem::size_of::<ProbeRay>() == 48);
const _: () = assert!(std::mem::size_of::<ProbeResult>() == 32);

/// The probe pipeline (created once per mirror, on its first validation).
pub(crate) struct TlasProbe {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    pool: DescriptorPool,
    set: vk::DescriptorSet,
}

impl TlasProbe {
    /// `None` when the context cannot run ray queries.
    pub(crate) fn new(ctx: &Context) -> Result<Option<Self>> {
        if !ctx.ray_tracing() || !ctx.enabled_features().ray_query {
            return Ok(None);
        }
        let stage = vk::ShaderStageFlags::COMPUTE;
        let set_layout = DescriptorSetLayout::create(
            ctx,
            &[
                DescriptorBinding::new(0, vk::DescriptorType::ACCELERATION_STRUCTURE_KHR, stage),
                DescriptorBinding::new(1, vk::DescriptorType::STORAGE_BUFFER, stage),
                DescriptorBinding::new(2, vk::DescriptorType::STORAGE_BUFFER, stage),
            ],
        )?;
        let layout = match PipelineLayout::create(ctx, &[&set_layout], 8, stage) {
            Ok(l) => l,
            Err(e) => {
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        let pipeline = match lucent_vk::spirv_words(SHADER)
            .and_then(|words| Pipeline::compute(ctx, &words, &layout))
        {
            Ok(p) => p,
            Err(e) => {
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        let pool = match DescriptorPool::for_layouts(ctx, &[&set_layout], 1) {
            Ok(p) => p,
            Err(e) => {
                pipeline.destroy(ctx);
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        let set = match pool.allocate(ctx, &set_layout) {
            Ok(s) => s,
            Err(e) => {
                pool.destroy(ctx);
                pipeline.destroy(ctx);
                layout.destroy(ctx);
                set_layout.destroy(ctx);
                return Err(e.into());
            }
        };
        Ok(Some(Self {
            set_layout,
            layout,
            pipeline,
            pool,
            set,
        }))
    }

    /// Trace `rays` against `tlas`, whose instances `0..instance_count` are the render nodes.
    pub(crate) fn run(
        &self,
        ctx: &Context,
        tlas: &AccelStruct,
        rays: &[ProbeRay],
        instance_count: u32,
    ) -> Result<Vec<ProbeResult>> {
        if rays.is_empty() {
            return Ok(Vec::new());
        }
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut input = Buffer::create(
            ctx,
            &BufferDesc::new(
                "tlas probe rays",
                std::mem::size_of_val(rays) as u64,
                storage,
                MemLocation::CpuToGpu,
            ),
        )?;
        let result_bytes = (rays.len() * std::mem::size_of::<ProbeResult>()) as u64;
        let output = match Buffer::create(
            ctx,
            &BufferDesc::new(
                "tlas probe results",
                result_bytes,
                storage | vk::BufferUsageFlags::TRANSFER_SRC,
                MemLocation::GpuOnly,
            ),
        ) {
            Ok(b) => b,
            Err(e) => {
                input.destroy(ctx);
                return Err(e.into());
            }
        };
        let traced = self.trace(ctx, tlas, &mut input, &output, rays, instance_count);
        input.destroy(ctx);
        output.destroy(ctx);
        traced
    }

    fn trace(
        &self,
        ctx: &Context,
        tlas: &AccelStruct,
        input: &mut Buffer,
        output: &Buffer,
        rays: &[ProbeRay],
        instance_count: u32,
    ) -> Result<Vec<ProbeResult>> {
        input.write_pod(0, rays)?;
        // Every submission of the mirror is waited for: the set is not in use.
        lucent_vk::write_descriptor_set(
            ctx,
            self.set,
            &[
                DescriptorWrite::AccelerationStructure {
                    binding: 0,
                    accel: tlas,
                },
                DescriptorWrite::StorageBuffer {
                    binding: 1,
                    buffer: input,
                },
                DescriptorWrite::StorageBuffer {
                    binding: 2,
                    buffer: output,
                },
            ],
        );
        let push = [rays.len() as u32, instance_count];
        ctx.submit_and_wait(|cmd| {
            self.pipeline.cmd_bind(
                ctx,
                cmd,
                &self.layout,
                &[self.set],
                bytemuck::cast_slice(&push),
                vk::ShaderStageFlags::COMPUTE,
            );
            self.pipeline
                .cmd_dispatch(ctx, cmd, (rays.len() as u32).div_ceil(GROUP), 1, 1);
        })?;
        let bytes = ctx.read_buffer(
            output,
            0,
            (rays.len() * std::mem::size_of::<ProbeResult>()) as u64,
        )?;
        Ok(bytes
            .chunks_exact(std::mem::size_of::<ProbeResult>())
            .map(bytemuck::pod_read_unaligned)
            .collect())
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        self.pool.destroy(ctx);
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.set_layout.destroy(ctx);
    }
}
