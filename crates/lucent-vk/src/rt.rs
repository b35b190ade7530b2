//! Ray-tracing pipelines and shader binding tables.

use ash::vk;

use crate::context::Context;
use crate::device::RtProperties;
use crate::error::{VkCall, VkError, VkResult};
use crate::memory::{Buffer, BufferDesc, MemLocation};
use crate::pipeline::{Pipeline, PipelineLayout, ShaderModule};

/// A triangle hit group.
#[derive(Debug, Clone, Copy, Default)]
pub struct HitGroup<'a> {
    /// Closest-hit shader (SPIR-V words).
    pub closest_hit: Option<&'a [u32]>,
    /// Any-hit shader (SPIR-V words).
    pub any_hit: Option<&'a [u32]>,
}

/// Description of a ray-tracing pipeline: group 0 is the raygen shader, then the miss shaders,
/// then the hit groups (so the SBT hit region index equals the position in `hit_groups`).
#[derive(Debug, Clone, Copy)]
pub struct RtPipelineDesc<'a> {
    /// Ray generation shader.
    pub raygen: &'a [u32],
    /// Miss shaders (miss index = position).
    pub misses: &'a [&'a [u32]],
    /// Hit groups (SBT record = position).
    pub hit_groups: &'a [HitGroup<'a>],
    /// Maximum recursion depth (clamped to the device limit).
    pub max_recursion_depth: u32,
}

/// A ray-tracing pipeline with its group counts.
#[derive(Debug)]
pub struct RtPipeline {
    pipeline: Pipeline,
    miss_count: u32,
    hit_count: u32,
}

impl RtPipeline {
    /// Create the pipeline (entry points are `main`).
    pub fn create(
        ctx: &Context,
        layout: &PipelineLayout,
        desc: &RtPipelineDesc<'_>,
    ) -> VkResult<Self> {
        let loader = ctx.rt_pipeline_loader()?;
        let props = ctx.require_rt_properties()?;
        let mut modules: Vec<ShaderModule> = Vec::new();
        let mut stages: Vec<vk::PipelineShaderStageCreateInfo<'_>> = Vec::new();
        let mut groups: Vec<vk::RayTracingShaderGroupCreateInfoKHR<'_>> = Vec::new();
        let cleanup = |modules: Vec<ShaderModule>| modules.into_iter().for_each(|m| m.destroy(ctx));

        let add_stage = |modules: &mut Vec<ShaderModule>,
                         stages: &mut Vec<vk::PipelineShaderStageCreateInfo<'_>>,
                         words: &[u32],
                         stage: vk::ShaderStageFlags|
         -> VkResult<u32> {
            let m = ShaderModule::create(ctx, words)?;
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(stage)
                    .module(m.raw())
                    .name(c"main"),
            );
            modules.push(m);
            Ok(stages.len() as u32 - 1)
        };
        let general = |index: u32| {
            vk::RayTracingShaderGroupCreateInfoKHR::default()
                .ty(vk::RayTracingShaderGroupTypeKHR::GENERAL)
                .general_shader(index)
                .closest_hit_shader(vk::SHADER_UNUSED_KHR)
                .any_hit_shader(vk::SHADER_UNUSED_KHR)
                .intersection_shader(vk::SHADER_UNUSED_KHR)
        };

        let mut build = || -> VkResult<()> {
            let rg = add_stage(
                &mut modules,
                &mut stages,
                desc.raygen,
                vk::ShaderStageFlags::RAYGEN_KHR,
            )?;
            groups.push(general(rg));
            for m in desc.misses {
                let i = add_stage(&mut modules, &mut stages, m, vk::ShaderStageFlags::MISS_KHR)?;
                groups.push(general(i));
            }
            for h in desc.hit_groups {
                let ch = match h.closest_hit {
                    Some(w) => add_stage(
                        &mut modules,
                        &mut stages,
                        w,
                        vk::ShaderStageFlags::CLOSEST_HIT_KHR,
                    )?,
                    None => vk::SHADER_UNUSED_KHR,
                };
                let ah = match h.any_hit {
                    Some(w) => add_stage(
                        &mut modules,
                        &mut stages,
                        w,
                        vk::ShaderStageFlags::ANY_HIT_KHR,
                    )?,
                    None => vk::SHADER_UNUSED_KHR,
                };
                groups.push(
                    vk::RayTracingShaderGroupCreateInfoKHR::default()
                        .ty(vk::RayTracingShaderGroupTypeKHR::TRIANGLES_HIT_GROUP)
                        .general_shader(vk::SHADER_UNUSED_KHR)
                        .closest_hit_shader(ch)
                        .any_hit_shader(ah)
                        .intersection_shader(vk::SHADER_UNUSED_KHR),
                );
            }
            Ok(())
        };
        if let Err(e) = build() {
            cleanup(modules);
            return Err(e);
        }
        let depth = desc
            .max_recursion_depth
            .clamp(1, props.max_ray_recursion_depth.max(1));
        let info = [vk::RayTracingPipelineCreateInfoKHR::default()
            .stages(&stages)
            .groups(&groups)
            .max_pipeline_ray_recursion_depth(depth)
            .layout(layout.raw())];
        // SAFETY: stage/group arrays and modules live across the call; group indices refer to
        // `stages`; no deferred operation or cache is used.
        let r = unsafe {
            loader.create_ray_tracing_pipelines(
                vk::DeferredOperationKHR::null(),
                vk::PipelineCache::null(),
                &info,
                None,
            )
        };
        cleanup(modules);
        let raw = r.map_err(|(_, result)| VkError::Vulkan {
            call: "vkCreateRayTracingPipelinesKHR",
            result,
        })?[0];
        Ok(Self {
            pipeline: Pipeline {
                raw,
                bind_point: vk::PipelineBindPoint::RAY_TRACING_KHR,
            },
            miss_count: desc.misses.len() as u32,
            hit_count: desc.hit_groups.len() as u32,
        })
    }

    /// The pipeline (bind with [`Pipeline::cmd_bind`]).
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }

    /// Number of miss shaders.
    pub fn miss_count(&self) -> u32 {
        self.miss_count
    }

    /// Number of hit groups.
    pub fn hit_count(&self) -> u32 {
        self.hit_count
    }

    /// Total shader groups.
    pub fn group_count(&self) -> u32 {
        1 + self.miss_count + self.hit_count
    }

    /// Destroy.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

/// Offsets, strides and sizes of an SBT, relative to its (base-aligned) start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SbtLayout {
    /// Bytes of one handle.
    pub handle_size: u64,
    /// Stride of raygen (= its size, as the spec requires).
    pub raygen_stride: u64,
    /// Offset of the miss region.
    pub miss_offset: u64,
    /// Stride of miss records.
    pub miss_stride: u64,
    /// Size of the miss region.
    pub miss_size: u64,
    /// Offset of the hit region.
    pub hit_offset: u64,
    /// Stride of hit records.
    pub hit_stride: u64,
    /// Size of the hit region.
    pub hit_size: u64,
    /// Total bytes.
    pub total_size: u64,
}

fn align_up(v: u64, a: u64) -> u64 {
    v.div_ceil(a.max(1)) * a.max(1)
}

impl SbtLayout {
    /// Compute the layout: each region starts at a multiple of `shaderGroupBaseAlignment`,
    /// records are `shaderGroupHandleSize` rounded up to `shaderGroupHandleAlignment`.
    pub fn new(props: &RtProperties, miss_count: u32, hit_count: u32) -> Self {
        let handle_size = props.shader_group_handle_size as u64;
        let base = props.shader_group_base_alignment as u64;
        let stride = align_up(handle_size, props.shader_group_handle_alignment as u64);
        let raygen_stride = align_up(stride, base);
        let miss_offset = raygen_stride;
        let miss_size = stride * miss_count as u64;
        let hit_offset = align_up(miss_offset + miss_size, base);
        let hit_size = stride * hit_count as u64;
        Self {
            handle_size,
            raygen_stride,
            miss_offset,
            miss_stride: stride,
            miss_size,
            hit_offset,
            hit_stride: stride,
            hit_size,
            total_size: align_up(hit_offset + hit_size, base).max(raygen_stride),
        }
    }
}

/// A shader binding table in a host-visible buffer and the regions to pass to `vkCmdTraceRaysKHR`.
#[derive(Debug)]
pub struct ShaderBindingTable {
    buffer: Buffer,
    layout: SbtLayout,
    /// Raygen region.
    pub raygen: vk::StridedDeviceAddressRegionKHR,
    /// Miss region.
    pub miss: vk::StridedDeviceAddressRegionKHR,
    /// Hit region.
    pub hit: vk::StridedDeviceAddressRegionKHR,
    /// Callable region (empty).
    pub callable: vk::StridedDeviceAddressRegionKHR,
}

impl ShaderBindingTable {
    /// Fetch the group handles of `pipeline` and lay them out.
    pub fn create(ctx: &Context, pipeline: &RtPipeline) -> VkResult<Self> {
        let loader = ctx.rt_pipeline_loader()?;
        let props = ctx.require_rt_properties()?;
        let layout = SbtLayout::new(&props, pipeline.miss_count, pipeline.hit_count);
        let hs = layout.handle_size as usize;
        let groups = pipeline.group_count();
        // SAFETY: the pipeline is a live RT pipeline with `groups` groups; the data size matches.
        let handles = unsafe {
            loader.get_ray_tracing_shader_group_handles(
                pipeline.pipeline.raw,
                0,
                groups,
                groups as usize * hs,
            )
        }
        .vk("vkGetRayTracingShaderGroupHandlesKHR")?;
        let mut data = vec![0u8; layout.total_size as usize];
        data[..hs].copy_from_slice(&handles[..hs]);
        for m in 0..pipeline.miss_count as usize {
            let at = (layout.miss_offset + layout.miss_stride * m as u64) as usize;
            data[at..at + hs].copy_from_slice(&handles[(1 + m) * hs..(2 + m) * hs]);
        }
        for h in 0..pipeline.hit_count as usize {
            let g = 1 + pipeline.miss_count as usize + h;
            let at = (layout.hit_offset + layout.hit_stride * h as u64) as usize;
            data[at..at + hs].copy_from_slice(&handles[g * hs..(g + 1) * hs]);
        }
        let base_align = props.shader_group_base_alignment.max(1) as u64;
        let mut buffer = Buffer::create(
            ctx,
            &BufferDesc::new(
                "shader binding table",
                layout.total_size + base_align,
                vk::BufferUsageFlags::SHADER_BINDING_TABLE_KHR
                    | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
                MemLocation::CpuToGpu,
            )
            .with_alignment(base_align),
        )?;
        let raw_address = buffer.address()?;
        let start = align_up(raw_address, base_align);
        if let Err(e) = buffer.write_bytes(start - raw_address, &data) {
            buffer.destroy(ctx);
            return Err(e);
        }
        let region = |offset: u64, stride: u64, size: u64| vk::StridedDeviceAddressRegionKHR {
            device_address: if size == 0 { 0 } else { start + offset },
            stride: if size == 0 { 0 } else { stride },
            size,
        };
        Ok(Self {
            raygen: region(0, layout.raygen_stride, layout.raygen_stride),
            miss: region(layout.miss_offset, layout.miss_stride, layout.miss_size),
            hit: region(layout.hit_offset, layout.hit_stride, layout.hit_size),
            callable: vk::StridedDeviceAddressRegionKHR::default(),
            buffer,
            layout,
        })
    }

    /// The layout used.
    pub fn layout(&self) -> &SbtLayout {
        &self.layout
    }

    /// Record `vkCmdTraceRaysKHR` with this table (pipeline must be bound).
    pub fn cmd_trace_rays(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        width: u32,
        height: u32,
        depth: u32,
    ) -> VkResult<()> {
        let loader = ctx.rt_pipeline_loader()?;
        // SAFETY: `cmd` is recording with the matching RT pipeline bound (caller contract); the
        // regions point into this table's live buffer.
        unsafe {
            loader.cmd_trace_rays(
                cmd,
                &self.raygen,
                &self.miss,
                &self.hit,
                &self.callable,
                width,
                height,
                depth,
            )
        };
        Ok(())
    }

    /// Destroy the table's buffer.
    pub fn destroy(self, ctx: &Context) {
        self.buffer.destroy(ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_respects_alignments() {
        let props = RtProperties {
            shader_group_handle_size: 32,
            shader_group_base_alignment: 64,
            shader_group_handle_alignment: 32,
            ..Default::default()
        };
        let l = SbtLayout::new(&props, 3, 2);
        assert_eq!(l.raygen_stride, 64);
        assert_eq!(l.miss_offset, 64);
        assert_eq!(l.miss_stride, 32);
        assert_eq!(l.miss_size, 96);
        assert_eq!(l.hit_offset, 192);
        assert_eq!(l.hit_size, 64);
        assert_eq!(l.total_size, 256);
        let odd = RtProperties {
            shader_group_handle_size: 20,
            shader_group_base_alignment: 32,
            shader_group_handle_alignment: 8,
            ..Default::default()
        };
        let l = SbtLayout::new(&odd, 1, 1);
        assert_eq!(l.miss_stride, 24);
        assert_eq!(l.hit_offset % 32, 0);
    }
}
