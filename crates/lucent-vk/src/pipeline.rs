//! Shader modules, descriptor sets, pipeline layouts and compute pipelines.

use ash::vk;

use crate::accel::AccelStruct;
use crate::context::Context;
use crate::error::{VkCall, VkError, VkResult};
use crate::memory::Buffer;

/// SPIR-V magic number.
pub const SPIRV_MAGIC: u32 = 0x0723_0203;

/// Turn SPIR-V bytes (e.g. from `include_bytes!`, any alignment) into words.
pub fn spirv_words(bytes: &[u8]) -> VkResult<Vec<u32>> {
    if !bytes.len().is_multiple_of(4) || bytes.len() < 20 {
        return Err(VkError::InvalidSpirv(
            "length is not a multiple of 4 or too short",
        ));
    }
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if words[0] != SPIRV_MAGIC {
        return Err(VkError::InvalidSpirv("bad magic number"));
    }
    Ok(words)
}

/// A `VkShaderModule`.
#[derive(Debug)]
pub struct ShaderModule {
    raw: vk::ShaderModule,
}

impl ShaderModule {
    /// Create from SPIR-V words.
    pub fn create(ctx: &Context, words: &[u32]) -> VkResult<Self> {
        if words.first() != Some(&SPIRV_MAGIC) {
            return Err(VkError::InvalidSpirv("bad magic number"));
        }
        let info = vk::ShaderModuleCreateInfo::default().code(words);
        // SAFETY: `words` is SPIR-V (magic checked); the driver validates the rest.
        let raw =
            unsafe { ctx.device().create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
        Ok(Self { raw })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::ShaderModule {
        self.raw
    }

    /// Destroy (pipelines made from it stay valid).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: modules may be destroyed once pipelines are created.
        unsafe { ctx.device().destroy_shader_module(self.raw, None) };
    }
}

/// One binding of a descriptor set layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DescriptorBinding {
    /// Binding number.
    pub binding: u32,
    /// Descriptor type.
    pub ty: vk::DescriptorType,
    /// Array size.
    pub count: u32,
    /// Stages that access it.
    pub stages: vk::ShaderStageFlags,
    /// `PARTIALLY_BOUND` (descriptor indexing: unused array slots may stay unwritten).
    pub partially_bound: bool,
}

impl DescriptorBinding {
    /// A single, fully bound descriptor.
    pub fn new(binding: u32, ty: vk::DescriptorType, stages: vk::ShaderStageFlags) -> Self {
        Self {
            binding,
            ty,
            count: 1,
            stages,
            partially_bound: false,
        }
    }

    /// An array of `count` descriptors, partially bound.
    pub fn array(
        binding: u32,
        ty: vk::DescriptorType,
        count: u32,
        stages: vk::ShaderStageFlags,
    ) -> Self {
        Self {
            binding,
            ty,
            count,
            stages,
            partially_bound: true,
        }
    }
}

/// A `VkDescriptorSetLayout` plus its bindings.
#[derive(Debug)]
pub struct DescriptorSetLayout {
    raw: vk::DescriptorSetLayout,
    bindings: Vec<DescriptorBinding>,
}

impl DescriptorSetLayout {
    /// Create a layout.
    pub fn create(ctx: &Context, bindings: &[DescriptorBinding]) -> VkResult<Self> {
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(b.ty)
                    .descriptor_count(b.count)
                    .stage_flags(b.stages)
            })
            .collect();
        let flags: Vec<_> = bindings
            .iter()
            .map(|b| {
                if b.partially_bound {
                    vk::DescriptorBindingFlags::PARTIALLY_BOUND
                } else {
                    vk::DescriptorBindingFlags::empty()
                }
            })
            .collect();
        let mut flags_info =
            vk::DescriptorSetLayoutBindingFlagsCreateInfo::default().binding_flags(&flags);
        let info = vk::DescriptorSetLayoutCreateInfo::default()
            .bindings(&vk_bindings)
            .push_next(&mut flags_info);
        // SAFETY: arrays referenced by `info` live across the call; PARTIALLY_BOUND requires
        // descriptorBindingPartiallyBound, which the context always enables.
        let raw = unsafe { ctx.device().create_descriptor_set_layout(&info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        Ok(Self {
            raw,
            bindings: bindings.to_vec(),
        })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::DescriptorSetLayout {
        self.raw
    }

    /// The bindings.
    pub fn bindings(&self) -> &[DescriptorBinding] {
        &self.bindings
    }

    /// Destroy.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: caller guarantees no pending use.
        unsafe { ctx.device().destroy_descriptor_set_layout(self.raw, None) };
    }
}

/// A descriptor pool sized for `max_sets` sets of given layouts.
#[derive(Debug)]
pub struct DescriptorPool {
    raw: vk::DescriptorPool,
}

impl DescriptorPool {
    /// A pool holding `sets_per_layout` sets of each of `layouts`.
    pub fn for_layouts(
        ctx: &Context,
        layouts: &[&DescriptorSetLayout],
        sets_per_layout: u32,
    ) -> VkResult<Self> {
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for l in layouts {
            for b in &l.bindings {
                match sizes.iter_mut().find(|s| s.ty == b.ty) {
                    Some(s) => s.descriptor_count += b.count * sets_per_layout,
                    None => sizes.push(vk::DescriptorPoolSize {
                        ty: b.ty,
                        descriptor_count: b.count * sets_per_layout,
                    }),
                }
            }
        }
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets((layouts.len() as u32 * sets_per_layout).max(1))
            .pool_sizes(&sizes);
        // SAFETY: valid create info.
        let raw = unsafe { ctx.device().create_descriptor_pool(&info, None) }
            .vk("vkCreateDescriptorPool")?;
        Ok(Self { raw })
    }

    /// Allocate one set.
    pub fn allocate(
        &self,
        ctx: &Context,
        layout: &DescriptorSetLayout,
    ) -> VkResult<vk::DescriptorSet> {
        let layouts = [layout.raw];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.raw)
            .set_layouts(&layouts);
        // SAFETY: pool and layout are live; the pool is not used concurrently (caller owns it).
        let sets = unsafe { ctx.device().allocate_descriptor_sets(&info) }
            .vk("vkAllocateDescriptorSets")?;
        Ok(sets[0])
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::DescriptorPool {
        self.raw
    }

    /// Destroy the pool and every set allocated from it.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: caller guarantees no pending use of its sets.
        unsafe { ctx.device().destroy_descriptor_pool(self.raw, None) };
    }
}

/// One descriptor to write.
#[derive(Debug, Clone, Copy)]
pub enum DescriptorWrite<'a> {
    /// A whole buffer as storage buffer.
    StorageBuffer {
        /// Binding.
        binding: u32,
        /// Buffer.
        buffer: &'a Buffer,
    },
    /// A whole buffer as uniform buffer.
    UniformBuffer {
        /// Binding.
        binding: u32,
        /// Buffer.
        buffer: &'a Buffer,
    },
    /// A storage image view.
    StorageImage {
        /// Binding.
        binding: u32,
        /// View.
        view: vk::ImageView,
        /// Layout at use (usually `GENERAL`).
        layout: vk::ImageLayout,
    },
    /// A combined image sampler, at an array element.
    SampledImage {
        /// Binding.
        binding: u32,
        /// Array element.
        element: u32,
        /// View.
        view: vk::ImageView,
        /// Sampler.
        sampler: vk::Sampler,
        /// Layout at use.
        layout: vk::ImageLayout,
    },
    /// An acceleration structure.
    AccelerationStructure {
        /// Binding.
        binding: u32,
        /// Structure.
        accel: &'a AccelStruct,
    },
}

/// Write descriptors into `set` (the set must not be in use by pending GPU work).
pub fn write_descriptor_set(ctx: &Context, set: vk::DescriptorSet, writes: &[DescriptorWrite<'_>]) {
    // Arrays the write structs point into; sized up front so the pointers stay valid.
    let mut buffer_infos = Vec::with_capacity(writes.len());
    let mut image_infos = Vec::with_capacity(writes.len());
    let mut accels = Vec::with_capacity(writes.len());
    for w in writes {
        match *w {
            DescriptorWrite::StorageBuffer { buffer, .. }
            | DescriptorWrite::UniformBuffer { buffer, .. } => {
                buffer_infos.push([vk::DescriptorBufferInfo {
                    buffer: buffer.raw(),
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }]);
            }
            DescriptorWrite::StorageImage { view, layout, .. } => {
                image_infos.push([vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: view,
                    image_layout: layout,
                }]);
            }
            DescriptorWrite::SampledImage {
                view,
                sampler,
                layout,
                ..
            } => {
                image_infos.push([vk::DescriptorImageInfo {
                    sampler,
                    image_view: view,
                    image_layout: layout,
                }]);
            }
            DescriptorWrite::AccelerationStructure { accel, .. } => accels.push([accel.raw()]),
        }
    }
    let mut as_writes: Vec<vk::WriteDescriptorSetAccelerationStructureKHR<'_>> = accels
        .iter()
        .map(|a| {
            vk::WriteDescriptorSetAccelerationStructureKHR::default().acceleration_structures(a)
        })
        .collect();
    let (mut bi, mut ii) = (0, 0);
    let mut as_iter = as_writes.iter_mut();
    let vk_writes: Vec<vk::WriteDescriptorSet<'_>> = writes
        .iter()
        .map(|w| {
            let base = vk::WriteDescriptorSet::default().dst_set(set);
            match *w {
                DescriptorWrite::StorageBuffer { binding, .. } => {
                    bi += 1;
                    base.dst_binding(binding)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(&buffer_infos[bi - 1])
                }
                DescriptorWrite::UniformBuffer { binding, .. } => {
                    bi += 1;
                    base.dst_binding(binding)
                        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                        .buffer_info(&buffer_infos[bi - 1])
                }
                DescriptorWrite::StorageImage { binding, .. } => {
                    ii += 1;
                    base.dst_binding(binding)
                        .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                        .image_info(&image_infos[ii - 1])
                }
                DescriptorWrite::SampledImage {
                    binding, element, ..
                } => {
                    ii += 1;
                    base.dst_binding(binding)
                        .dst_array_element(element)
                        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                        .image_info(&image_infos[ii - 1])
                }
                DescriptorWrite::AccelerationStructure { binding, .. } => {
                    let next = as_iter.next().expect("one AS write per AS descriptor");
                    let mut wr = base
                        .dst_binding(binding)
                        .descriptor_type(vk::DescriptorType::ACCELERATION_STRUCTURE_KHR)
                        .push_next(next);
                    wr.descriptor_count = 1;
                    wr
                }
            }
        })
        .collect();
    // SAFETY: every pointer in `vk_writes` refers to the info vectors above, alive for the call.
    unsafe { ctx.device().update_descriptor_sets(&vk_writes, &[]) };
}

/// A `VkPipelineLayout`.
#[derive(Debug)]
pub struct PipelineLayout {
    raw: vk::PipelineLayout,
}

impl PipelineLayout {
    /// Create from set layouts and one push-constant range of `push_constant_size` bytes
    /// (0: none) visible to `push_stages`.
    pub fn create(
        ctx: &Context,
        set_layouts: &[&DescriptorSetLayout],
        push_constant_size: u32,
        push_stages: vk::ShaderStageFlags,
    ) -> VkResult<Self> {
        let sets: Vec<_> = set_layouts.iter().map(|l| l.raw).collect();
        let ranges = [vk::PushConstantRange {
            stage_flags: push_stages,
            offset: 0,
            size: push_constant_size,
        }];
        let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&sets);
        if push_constant_size > 0 {
            info = info.push_constant_ranges(&ranges);
        }
        // SAFETY: arrays live across the call.
        let raw = unsafe { ctx.device().create_pipeline_layout(&info, None) }
            .vk("vkCreatePipelineLayout")?;
        Ok(Self { raw })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::PipelineLayout {
        self.raw
    }

    /// Destroy.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: caller guarantees no pending use.
        unsafe { ctx.device().destroy_pipeline_layout(self.raw, None) };
    }
}

/// A `VkPipeline` (compute or ray tracing).
#[derive(Debug)]
pub struct Pipeline {
    pub(crate) raw: vk::Pipeline,
    pub(crate) bind_point: vk::PipelineBindPoint,
}

impl Pipeline {
    /// Create a compute pipeline with entry point `main`.
    pub fn compute(ctx: &Context, spirv: &[u32], layout: &PipelineLayout) -> VkResult<Self> {
        let module = ShaderModule::create(ctx, spirv)?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout.raw)];
        // SAFETY: module and layout are live; the info array lives across the call.
        let r = unsafe {
            ctx.device()
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None)
        };
        module.destroy(ctx);
        let raw = r.map_err(|(_, result)| VkError::Vulkan {
            call: "vkCreateComputePipelines",
            result,
        })?[0];
        Ok(Self {
            raw,
            bind_point: vk::PipelineBindPoint::COMPUTE,
        })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::Pipeline {
        self.raw
    }

    /// Bind point.
    pub fn bind_point(&self) -> vk::PipelineBindPoint {
        self.bind_point
    }

    /// Record: bind this pipeline, `sets` from set 0, and push constants (if non-empty).
    pub fn cmd_bind(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        layout: &PipelineLayout,
        sets: &[vk::DescriptorSet],
        push_constants: &[u8],
        push_stages: vk::ShaderStageFlags,
    ) {
        let d = ctx.device();
        // SAFETY: `cmd` is recording; pipeline, layout and sets are live and compatible
        // (caller contract).
        unsafe {
            d.cmd_bind_pipeline(cmd, self.bind_point, self.raw);
            if !sets.is_empty() {
                d.cmd_bind_descriptor_sets(cmd, self.bind_point, layout.raw, 0, sets, &[]);
            }
            if !push_constants.is_empty() {
                d.cmd_push_constants(cmd, layout.raw, push_stages, 0, push_constants);
            }
        }
    }

    /// Record a compute dispatch (pipeline must be bound).
    pub fn cmd_dispatch(&self, ctx: &Context, cmd: vk::CommandBuffer, x: u32, y: u32, z: u32) {
        // SAFETY: `cmd` is recording with a compute pipeline bound (caller contract).
        unsafe { ctx.device().cmd_dispatch(cmd, x, y, z) };
    }

    /// Destroy.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: caller guarantees no pending use.
        unsafe { ctx.device().destroy_pipeline(self.raw, None) };
    }
}
