//! Physical-device enumeration, capability reports and selection.

use std::ffi::CStr;
use std::fmt;

use ash::vk;

use crate::error::{VkCall, VkError, VkResult};

/// Device extensions needed for hardware ray tracing (all must be present).
pub const RT_EXTENSIONS: [&CStr; 3] = [
    ash::khr::acceleration_structure::NAME,
    ash::khr::ray_tracing_pipeline::NAME,
    ash::khr::deferred_host_operations::NAME,
];

/// Kind of physical device, in our order of preference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeviceType {
    /// A discrete GPU.
    Discrete,
    /// A GPU integrated with the CPU.
    Integrated,
    /// A virtualised GPU.
    Virtual,
    /// A software rasterizer (lavapipe, SwiftShader).
    Cpu,
    /// Anything else.
    Other,
}

impl DeviceType {
    fn from_vk(t: vk::PhysicalDeviceType) -> Self {
        match t {
            vk::PhysicalDeviceType::DISCRETE_GPU => Self::Discrete,
            vk::PhysicalDeviceType::INTEGRATED_GPU => Self::Integrated,
            vk::PhysicalDeviceType::VIRTUAL_GPU => Self::Virtual,
            vk::PhysicalDeviceType::CPU => Self::Cpu,
            _ => Self::Other,
        }
    }

    /// Lower is better for automatic selection.
    pub fn preference_rank(self) -> u32 {
        match self {
            Self::Discrete => 0,
            Self::Integrated => 1,
            Self::Virtual => 2,
            Self::Cpu => 3,
            Self::Other => 4,
        }
    }
}

impl fmt::Display for DeviceType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Discrete => "discrete GPU",
            Self::Integrated => "integrated GPU",
            Self::Virtual => "virtual GPU",
            Self::Cpu => "CPU",
            Self::Other => "other",
        })
    }
}

/// A Vulkan API version, decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ApiVersion {
    /// Major version.
    pub major: u32,
    /// Minor version.
    pub minor: u32,
    /// Patch version.
    pub patch: u32,
}

impl ApiVersion {
    /// Decode a packed `VK_MAKE_API_VERSION` value.
    pub fn from_packed(v: u32) -> Self {
        Self {
            major: vk::api_version_major(v),
            minor: vk::api_version_minor(v),
            patch: vk::api_version_patch(v),
        }
    }

    /// True when this version is at least `major.minor`.
    pub fn at_least(&self, major: u32, minor: u32) -> bool {
        (self.major, self.minor) >= (major, minor)
    }
}

impl fmt::Display for ApiVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}

/// Feature bits this crate cares about (what the device supports, or what was enabled).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FeatureSupport {
    /// Vulkan 1.2 `bufferDeviceAddress`.
    pub buffer_device_address: bool,
    /// Vulkan 1.2 `descriptorIndexing`.
    pub descriptor_indexing: bool,
    /// `runtimeDescriptorArray`.
    pub runtime_descriptor_array: bool,
    /// `shaderSampledImageArrayNonUniformIndexing`.
    pub shader_sampled_image_array_non_uniform_indexing: bool,
    /// `shaderStorageBufferArrayNonUniformIndexing`.
    pub shader_storage_buffer_array_non_uniform_indexing: bool,
    /// `descriptorBindingPartiallyBound`.
    pub descriptor_binding_partially_bound: bool,
    /// `descriptorBindingVariableDescriptorCount`.
    pub descriptor_binding_variable_descriptor_count: bool,
    /// `descriptorBindingSampledImageUpdateAfterBind`.
    pub descriptor_binding_sampled_image_update_after_bind: bool,
    /// `scalarBlockLayout`.
    pub scalar_block_layout: bool,
    /// `timelineSemaphore`.
    pub timeline_semaphore: bool,
    /// `hostQueryReset`.
    pub host_query_reset: bool,
    /// Vulkan 1.3 `synchronization2`.
    pub synchronization2: bool,
    /// Vulkan 1.3 `dynamicRendering`.
    pub dynamic_rendering: bool,
    /// Vulkan 1.3 `maintenance4`.
    pub maintenance4: bool,
    /// Core `samplerAnisotropy`.
    pub sampler_anisotropy: bool,
    /// Core `shaderInt64`.
    pub shader_int64: bool,
    /// Core `multiDrawIndirect`.
    pub multi_draw_indirect: bool,
    /// Core `drawIndirectFirstInstance`.
    pub draw_indirect_first_instance: bool,
    /// Core `fillModeNonSolid`.
    pub fill_mode_non_solid: bool,
    /// `VkPhysicalDeviceAccelerationStructureFeaturesKHR::accelerationStructure`.
    pub acceleration_structure: bool,
    /// `VkPhysicalDeviceRayTracingPipelineFeaturesKHR::rayTracingPipeline`.
    pub ray_tracing_pipeline: bool,
    /// `VkPhysicalDeviceRayQueryFeaturesKHR::rayQuery`.
    pub ray_query: bool,
}

/// Ray-tracing related limits of a device.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RtProperties {
    /// `shaderGroupHandleSize`.
    pub shader_group_handle_size: u32,
    /// `shaderGroupBaseAlignment`.
    pub shader_group_base_alignment: u32,
    /// `shaderGroupHandleAlignment`.
    pub shader_group_handle_alignment: u32,
    /// `maxRayRecursionDepth`.
    pub max_ray_recursion_depth: u32,
    /// `maxShaderGroupStride`.
    pub max_shader_group_stride: u32,
    /// `minAccelerationStructureScratchOffsetAlignment`.
    pub min_acceleration_structure_scratch_offset_alignment: u32,
    /// `maxInstanceCount`.
    pub max_instance_count: u64,
    /// `maxPrimitiveCount`.
    pub max_primitive_count: u64,
    /// `maxGeometryCount`.
    pub max_geometry_count: u64,
}

/// What a physical device is and supports; printable by `lucent devices`.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    /// Index in `vkEnumeratePhysicalDevices` order.
    pub index: usize,
    /// `deviceName`.
    pub name: String,
    /// Device type.
    pub device_type: DeviceType,
    /// Highest API version the device supports.
    pub api_version: ApiVersion,
    /// Driver name (`VkPhysicalDeviceDriverProperties::driverName`).
    pub driver_name: String,
    /// Driver info string.
    pub driver_info: String,
    /// Raw driver version.
    pub driver_version: u32,
    /// PCI vendor id.
    pub vendor_id: u32,
    /// PCI device id.
    pub device_id: u32,
    /// Total size of device-local heaps, bytes.
    pub device_local_memory: u64,
    /// `maxStorageBufferRange`.
    pub max_storage_buffer_range: u32,
    /// `VK_KHR_acceleration_structure` present.
    pub ext_acceleration_structure: bool,
    /// `VK_KHR_ray_tracing_pipeline` present.
    pub ext_ray_tracing_pipeline: bool,
    /// `VK_KHR_deferred_host_operations` present.
    pub ext_deferred_host_operations: bool,
    /// `VK_KHR_ray_query` present.
    pub ext_ray_query: bool,
    /// Supported features.
    pub features: FeatureSupport,
    /// Ray-tracing limits (only when the RT extensions are present).
    pub rt_properties: Option<RtProperties>,
    /// A queue family with graphics and compute, if any.
    pub graphics_compute_queue_family: Option<u32>,
}

impl DeviceInfo {
    /// Why hardware ray tracing (AS + RT pipeline + deferred host ops) cannot be used, if it cannot.
    pub fn ray_tracing_missing(&self) -> Option<String> {
        let mut missing = Vec::new();
        if !self.ext_acceleration_structure {
            missing.push("VK_KHR_acceleration_structure");
        }
        if !self.ext_ray_tracing_pipeline {
            missing.push("VK_KHR_ray_tracing_pipeline");
        }
        if !self.ext_deferred_host_operations {
            missing.push("VK_KHR_deferred_host_operations");
        }
        if self.ext_acceleration_structure && !self.features.acceleration_structure {
            missing.push("accelerationStructure feature");
        }
        if self.ext_ray_tracing_pipeline && !self.features.ray_tracing_pipeline {
            missing.push("rayTracingPipeline feature");
        }
        if missing.is_empty() {
            None
        } else {
            Some(format!("missing {}", missing.join(", ")))
        }
    }

    /// True when hardware ray tracing pipelines can be enabled.
    pub fn supports_ray_tracing(&self) -> bool {
        self.ray_tracing_missing().is_none()
    }

    /// Why the device cannot be used by this crate at all, if it cannot.
    pub fn unsuitable_reason(&self) -> Option<String> {
        let f = &self.features;
        let mut missing = Vec::new();
        if !self.api_version.at_least(1, 3) {
            missing.push("Vulkan 1.3");
        }
        if self.graphics_compute_queue_family.is_none() {
            missing.push("a graphics+compute queue");
        }
        let required = [
            (f.buffer_device_address, "bufferDeviceAddress"),
            (f.descriptor_indexing, "descriptorIndexing"),
            (f.runtime_descriptor_array, "runtimeDescriptorArray"),
            (
                f.shader_sampled_image_array_non_uniform_indexing,
                "shaderSampledImageArrayNonUniformIndexing",
            ),
            (
                f.descriptor_binding_partially_bound,
                "descriptorBindingPartiallyBound",
            ),
            (f.synchronization2, "synchronization2"),
            (f.dynamic_rendering, "dynamicRendering"),
        ];
        for (ok, name) in required {
            if !ok {
                missing.push(name);
            }
        }
        if missing.is_empty() {
            None
        } else {
            Some(format!("missing {}", missing.join(", ")))
        }
    }
}

impl fmt::Display for DeviceInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "[{}] {} ({})", self.index, self.name, self.device_type)?;
        writeln!(
            f,
            "    Vulkan {}, driver {} ({})",
            self.api_version, self.driver_name, self.driver_info
        )?;
        let yn = |b: bool| if b { "yes" } else { "no" };
        writeln!(
            f,
            "    acceleration_structure: {}, ray_tracing_pipeline: {}, deferred_host_operations: {}, ray_query: {}",
            yn(self.ext_acceleration_structure),
            yn(self.ext_ray_tracing_pipeline),
            yn(self.ext_deferred_host_operations),
            yn(self.ext_ray_query)
        )?;
        let ft = &self.features;
        writeln!(
            f,
            "    bufferDeviceAddress: {}, descriptorIndexing: {} (runtime arrays: {}, non-uniform sampled images: {}), synchronization2: {}, dynamicRendering: {}",
            yn(ft.buffer_device_address),
            yn(ft.descriptor_indexing),
            yn(ft.runtime_descriptor_array),
            yn(ft.shader_sampled_image_array_non_uniform_indexing),
            yn(ft.synchronization2),
            yn(ft.dynamic_rendering)
        )?;
        match (&self.rt_properties, self.ray_tracing_missing()) {
            (Some(p), None) => write!(
                f,
                "    ray tracing: yes (handle size {}, base alignment {}, max recursion {})",
                p.shader_group_handle_size,
                p.shader_group_base_alignment,
                p.max_ray_recursion_depth
            ),
            (_, Some(reason)) => write!(f, "    ray tracing: no ({reason})"),
            (None, None) => write!(f, "    ray tracing: yes"),
        }
    }
}

/// How to pick a device.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum DeviceSelector {
    /// Best suitable device: discrete, then integrated, virtual, CPU; ray tracing breaks ties.
    #[default]
    Auto,
    /// The device at this enumeration index.
    Index(usize),
    /// The first device whose name contains this (case-insensitive).
    Name(String),
}

impl fmt::Display for DeviceSelector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Auto => f.write_str("auto"),
            Self::Index(i) => write!(f, "index {i}"),
            Self::Name(n) => write!(f, "name containing '{n}'"),
        }
    }
}

fn has_ext(exts: &[vk::ExtensionProperties], name: &CStr) -> bool {
    exts.iter()
        .any(|e| e.extension_name_as_c_str().ok() == Some(name))
}

/// Query everything about one physical device.
pub(crate) fn query_device(
    instance: &ash::Instance,
    pdev: vk::PhysicalDevice,
    index: usize,
) -> VkResult<DeviceInfo> {
    // SAFETY: `pdev` was enumerated from this live instance; the out-structs are properly
    // initialised and only chain structs that the device supports (checked via extensions/version).
    unsafe {
        let exts = instance
            .enumerate_device_extension_properties(pdev)
            .vk("vkEnumerateDeviceExtensionProperties")?;
        let ext_as = has_ext(&exts, ash::khr::acceleration_structure::NAME);
        let ext_rtp = has_ext(&exts, ash::khr::ray_tracing_pipeline::NAME);
        let ext_dho = has_ext(&exts, ash::khr::deferred_host_operations::NAME);
        let ext_rq = has_ext(&exts, ash::khr::ray_query::NAME);

        let base = instance.get_physical_device_properties(pdev);
        let api_version = ApiVersion::from_packed(base.api_version);
        let v12 = api_version.at_least(1, 2);
        let v13 = api_version.at_least(1, 3);

        // Properties.
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut rtp = vk::PhysicalDeviceRayTracingPipelinePropertiesKHR::default();
        let mut asp = vk::PhysicalDeviceAccelerationStructurePropertiesKHR::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default();
        if v12 {
            props2 = props2.push_next(&mut driver);
        }
        if ext_rtp {
            props2 = props2.push_next(&mut rtp);
        }
        if ext_as {
            props2 = props2.push_next(&mut asp);
        }
        instance.get_physical_device_properties2(pdev, &mut props2);
        let props = props2.properties;
        let (driver_name, driver_info) = if v12 {
            (
                driver
                    .driver_name_as_c_str()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                driver
                    .driver_info_as_c_str()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            )
        } else {
            (String::new(), String::new())
        };
        let rt_properties = (ext_rtp && ext_as).then_some(RtProperties {
            shader_group_handle_size: rtp.shader_group_handle_size,
            shader_group_base_alignment: rtp.shader_group_base_alignment,
            shader_group_handle_alignment: rtp.shader_group_handle_alignment,
            max_ray_recursion_depth: rtp.max_ray_recursion_depth,
            max_shader_group_stride: rtp.max_shader_group_stride,
            min_acceleration_structure_scratch_offset_alignment: asp
                .min_acceleration_structure_scratch_offset_alignment,
            max_instance_count: asp.max_instance_count,
            max_primitive_count: asp.max_primitive_count,
            max_geometry_count: asp.max_geometry_count,
        });

        // Features.
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut fas = vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default();
        let mut frt = vk::PhysicalDeviceRayTracingPipelineFeaturesKHR::default();
        let mut frq = vk::PhysicalDeviceRayQueryFeaturesKHR::default();
        let mut feats2 = vk::PhysicalDeviceFeatures2::default();
        if v12 {
            feats2 = feats2.push_next(&mut f12);
        }
        if v13 {
            feats2 = feats2.push_next(&mut f13);
        }
        if ext_as {
            feats2 = feats2.push_next(&mut fas);
        }
        if ext_rtp {
            feats2 = feats2.push_next(&mut frt);
        }
        if ext_rq {
            feats2 = feats2.push_next(&mut frq);
        }
        instance.get_physical_device_features2(pdev, &mut feats2);
        let core = feats2.features;
        let b = |v: vk::Bool32| v == vk::TRUE;
        let features = FeatureSupport {
            buffer_device_address: b(f12.buffer_device_address),
            descriptor_indexing: b(f12.descriptor_indexing),
            runtime_descriptor_array: b(f12.runtime_descriptor_array),
            shader_sampled_image_array_non_uniform_indexing: b(
                f12.shader_sampled_image_array_non_uniform_indexing
            ),
            shader_storage_buffer_array_non_uniform_indexing: b(
                f12.shader_storage_buffer_array_non_uniform_indexing
            ),
            descriptor_binding_partially_bound: b(f12.descriptor_binding_partially_bound),
            descriptor_binding_variable_descriptor_count: b(
                f12.descriptor_binding_variable_descriptor_count
            ),
            descriptor_binding_sampled_image_update_after_bind: b(
                f12.descriptor_binding_sampled_image_update_after_bind
            ),
            scalar_block_layout: b(f12.scalar_block_layout),
            timeline_semaphore: b(f12.timeline_semaphore),
            host_query_reset: b(f12.host_query_reset),
            synchronization2: b(f13.synchronization2),
            dynamic_rendering: b(f13.dynamic_rendering),
            maintenance4: b(f13.maintenance4),
            sampler_anisotropy: b(core.sampler_anisotropy),
            shader_int64: b(core.shader_int64),
            multi_draw_indirect: b(core.multi_draw_indirect),
            draw_indirect_first_instance: b(core.draw_indirect_first_instance),
            fill_mode_non_solid: b(core.fill_mode_non_solid),
            acceleration_structure: ext_as && b(fas.acceleration_structure),
            ray_tracing_pipeline: ext_rtp && b(frt.ray_tracing_pipeline),
            ray_query: ext_rq && b(frq.ray_query),
        };

        let families = instance.get_physical_device_queue_family_properties(pdev);
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let graphics_compute_queue_family = families
            .iter()
            .position(|q| q.queue_flags.contains(want) && q.queue_count > 0)
            .map(|i| i as u32);

        let mem = instance.get_physical_device_memory_properties(pdev);
        let device_local_memory = mem.memory_heaps[..mem.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .sum();

        Ok(DeviceInfo {
            index,
            name: props
                .device_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            device_type: DeviceType::from_vk(props.device_type),
            api_version,
            driver_name,
            driver_info,
            driver_version: props.driver_version,
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            device_local_memory,
            max_storage_buffer_range: props.limits.max_storage_buffer_range,
            ext_acceleration_structure: ext_as,
            ext_ray_tracing_pipeline: ext_rtp,
            ext_deferred_host_operations: ext_dho,
            ext_ray_query: ext_rq,
            features,
            rt_properties,
            graphics_compute_queue_family,
        })
    }
}

/// Enumerate and describe all physical devices of `instance`.
pub(crate) fn enumerate(
    instance: &ash::Instance,
) -> VkResult<Vec<(vk::PhysicalDevice, DeviceInfo)>> {
    // SAFETY: the instance is alive for the duration of the call.
    let pdevs =
        unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    pdevs
        .into_iter()
        .enumerate()
        .map(|(i, p)| Ok((p, query_device(instance, p, i)?)))
        .collect()
}

/// Apply a selector to a device list; returns the index into `infos`.
pub fn select_device(infos: &[DeviceInfo], selector: &DeviceSelector) -> VkResult<usize> {
    if infos.is_empty() {
        return Err(VkError::NoDevice);
    }
    let chosen = match selector {
        DeviceSelector::Auto => {
            let best = infos
                .iter()
                .enumerate()
                .filter(|(_, d)| d.unsuitable_reason().is_none())
                .min_by_key(|(i, d)| {
                    (
                        d.device_type.preference_rank(),
                        !d.supports_ray_tracing(),
                        *i,
                    )
                })
                .map(|(i, _)| i);
            match best {
                Some(i) => i,
                None => {
                    let d = &infos[0];
                    return Err(VkError::UnsuitableDevice {
                        device: d.name.clone(),
                        reason: d.unsuitable_reason().unwrap_or_default(),
                    });
                }
            }
        }
        DeviceSelector::Index(i) => {
            if *i >= infos.len() {
                return Err(VkError::NoMatchingDevice(format!(
                    "{selector} ({} devices present)",
                    infos.len()
                )));
            }
            *i
        }
        DeviceSelector::Name(n) => {
            let needle = n.to_lowercase();
            infos
                .iter()
                .position(|d| d.name.to_lowercase().contains(&needle))
                .ok_or_else(|| VkError::NoMatchingDevice(selector.to_string()))?
        }
    };
    if let Some(reason) = infos[chosen].unsuitable_reason() {
        return Err(VkError::UnsuitableDevice {
            device: infos[chosen].name.clone(),
            reason,
        });
    }
    Ok(chosen)
}
