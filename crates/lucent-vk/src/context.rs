//! The [`Context`]: instance + device + queue + allocator, and one-time command submission.

use std::ffi::c_char;
use std::sync::atomic::{AtomicIsize, Ordering};
use std::sync::{Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use crate::device::{self, DeviceInfo, DeviceSelector, FeatureSupport, RtProperties};
use crate::error::{VkCall, VkError, VkResult};
use crate::instance::{validation_forced_by_env, InstanceOptions, InstanceParts};
use crate::validation::{MessageSink, ValidationMessage};

/// How to create a [`Context`].
#[derive(Debug, Clone)]
pub struct ContextConfig {
    /// Application name reported to the driver.
    pub app_name: String,
    /// Enable `VK_LAYER_KHRONOS_validation` (also forced on by `LUCENT_VALIDATE=1`).
    pub validation: bool,
    /// Also collect info/verbose messages (warnings and errors are always collected).
    pub validation_verbose: bool,
    /// Ask the validation layer for synchronization validation (slow).
    pub sync_validation: bool,
    /// Which physical device to use.
    pub device: DeviceSelector,
    /// Enable hardware ray tracing when the device supports it. `false` forces it off.
    pub ray_tracing: bool,
    /// Enable the window-system extensions: `VK_KHR_surface` with every platform surface
    /// extension the loader offers (X11 Xlib/XCB, Wayland) on the instance, and
    /// `VK_KHR_swapchain` on the device. `false` (the default) is a headless context.
    pub window: bool,
}

impl Default for ContextConfig {
    fn default() -> Self {
        Self {
            app_name: "lucent".to_owned(),
            validation: false,
            validation_verbose: false,
            sync_validation: false,
            device: DeviceSelector::Auto,
            ray_tracing: true,
            window: false,
        }
    }
}

/// Ray-tracing extension loaders, present only when ray tracing is enabled.
struct RtLoaders {
    accel: ash::khr::acceleration_structure::Device,
    pipeline: ash::khr::ray_tracing_pipeline::Device,
    props: RtProperties,
}

/// The Vulkan context. Owns instance, device, one graphics+compute queue and the allocator.
///
/// Resources created through it ([`crate::Buffer`], [`crate::Image`], ...) are destroyed
/// explicitly with their `destroy(ctx)` methods before the context goes away; the context counts
/// live resources (see [`Context::live_resources`]) and the validation layer reports any leaked
/// Vulkan object when the device is destroyed ([`Context::finish`] returns those messages).
pub struct Context {
    parts: InstanceParts,
    sink: MessageSink,
    physical_device: vk::PhysicalDevice,
    info: DeviceInfo,
    device: ash::Device,
    queue: Mutex<vk::Queue>,
    queue_family: u32,
    allocator: Mutex<Option<Allocator>>,
    free_pools: Mutex<Vec<vk::CommandPool>>,
    rt: Option<RtLoaders>,
    rt_reason: Option<String>,
    enabled: FeatureSupport,
    debug_utils: Option<ash::ext::debug_utils::Device>,
    live: AtomicIsize,
    torn_down: bool,
    window: bool,
}

impl Context {
    /// Create a headless context.
    pub fn new(config: &ContextConfig) -> VkResult<Self> {
        let validation = config.validation || validation_forced_by_env();
        let sink = MessageSink::default();
        let parts = InstanceParts::new(
            &InstanceOptions {
                app_name: &config.app_name,
                validation,
                verbose: config.validation_verbose,
                sync_validation: config.sync_validation,
                window: config.window,
            },
            &sink,
        )?;
        match Self::with_instance(config, parts, sink) {
            Ok(ctx) => Ok(ctx),
            Err((e, mut parts)) => {
                // SAFETY: device creation failed, so nothing else lives on this instance.
                unsafe { parts.destroy() };
                Err(e)
            }
        }
    }

    /// Second half of [`Context::new`]; hands the instance back on error for cleanup.
    #[allow(clippy::result_large_err)]
    fn with_instance(
        config: &ContextConfig,
        parts: InstanceParts,
        sink: MessageSink,
    ) -> Result<Self, (VkError, InstanceParts)> {
        let devices = match device::enumerate(&parts.instance) {
            Ok(d) => d,
            Err(e) => return Err((e, parts)),
        };
        let infos: Vec<DeviceInfo> = devices.iter().map(|(_, i)| i.clone()).collect();
        let chosen = match device::select_device(&infos, &config.device) {
            Ok(i) => i,
            Err(e) => return Err((e, parts)),
        };
        let (physical_device, info) = devices[chosen].clone();
        match create_device(
            &parts.instance,
            physical_device,
            &info,
            config.ray_tracing,
            config.window,
        ) {
            Ok(created) => {
                let CreatedDevice {
                    device,
                    queue_family,
                    enabled,
                    rt_enabled,
                    rt_reason,
                } = created;
                // SAFETY: family/queue index 0 were requested at device creation.
                let queue = unsafe { device.get_device_queue(queue_family, 0) };
                let allocator = Allocator::new(&AllocatorCreateDesc {
                    instance: parts.instance.clone(),
                    device: device.clone(),
                    physical_device,
                    debug_settings: Default::default(),
                    buffer_device_address: true,
                    allocation_sizes: Default::default(),
                });
                let allocator = match allocator {
                    Ok(a) => a,
                    Err(e) => {
                        // SAFETY: the device has no children yet.
                        unsafe { device.destroy_device(None) };
                        return Err((e.into(), parts));
                    }
                };
                let rt = if rt_enabled {
                    Some(RtLoaders {
                        accel: ash::khr::acceleration_structure::Device::new(
                            &parts.instance,
                            &device,
                        ),
                        pipeline: ash::khr::ray_tracing_pipeline::Device::new(
                            &parts.instance,
                            &device,
                        ),
                        props: info.rt_properties.unwrap_or_default(),
                    })
                } else {
                    None
                };
                let debug_utils = parts
                    .validation
                    .then(|| ash::ext::debug_utils::Device::new(&parts.instance, &device));
                tracing::info!(
                    device = %info.name,
                    ray_tracing = rt_enabled,
                    validation = parts.validation,
                    "Vulkan context created"
                );
                Ok(Self {
                    parts,
                    sink,
                    physical_device,
                    info,
                    device,
                    queue: Mutex::new(queue),
                    queue_family,
                    allocator: Mutex::new(Some(allocator)),
                    free_pools: Mutex::new(Vec::new()),
                    rt,
                    rt_reason,
                    enabled,
                    debug_utils,
                    live: AtomicIsize::new(0),
                    torn_down: false,
                    window: config.window,
                })
            }
            Err(e) => Err((e, parts)),
        }
    }

    /// The logical device (function table).
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// The instance (function table).
    pub fn instance(&self) -> &ash::Instance {
        &self.parts.instance
    }

    /// The loader entry.
    pub fn entry(&self) -> &ash::Entry {
        &self.parts.entry
    }

    /// The chosen physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    /// Report of the chosen physical device.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The graphics+compute queue family index.
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    /// Lock and use the queue (e.g. for your own submissions).
    pub fn with_queue<R>(&self, f: impl FnOnce(vk::Queue) -> R) -> R {
        let q = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        f(*q)
    }

    /// Features that were enabled on the device.
    pub fn enabled_features(&self) -> &FeatureSupport {
        &self.enabled
    }

    /// Whether hardware ray tracing is enabled on this context.
    pub fn ray_tracing(&self) -> bool {
        self.rt.is_some()
    }

    /// Why ray tracing is off (`None` when it is on).
    pub fn ray_tracing_unavailable_reason(&self) -> Option<&str> {
        self.rt_reason.as_deref()
    }

    /// Ray-tracing limits, when ray tracing is enabled.
    pub fn rt_properties(&self) -> Option<&RtProperties> {
        self.rt.as_ref().map(|r| &r.props)
    }

    fn rt_loaders(&self) -> VkResult<&RtLoaders> {
        self.rt.as_ref().ok_or_else(|| {
            VkError::RayTracingUnavailable(self.rt_reason.clone().unwrap_or_default())
        })
    }

    /// `VK_KHR_acceleration_structure` function table.
    pub fn accel_loader(&self) -> VkResult<&ash::khr::acceleration_structure::Device> {
        Ok(&self.rt_loaders()?.accel)
    }

    /// `VK_KHR_ray_tracing_pipeline` function table.
    pub fn rt_pipeline_loader(&self) -> VkResult<&ash::khr::ray_tracing_pipeline::Device> {
        Ok(&self.rt_loaders()?.pipeline)
    }

    /// Ray-tracing properties or an error explaining why ray tracing is off.
    pub fn require_rt_properties(&self) -> VkResult<RtProperties> {
        Ok(self.rt_loaders()?.props)
    }

    /// Whether the validation layer is active.
    pub fn validation_enabled(&self) -> bool {
        self.parts.validation
    }

    /// A copy of all collected validation messages (they stay collected).
    pub fn validation_messages(&self) -> Vec<ValidationMessage> {
        self.sink.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Remove and return all collected validation messages.
    pub fn take_validation_messages(&self) -> Vec<ValidationMessage> {
        self.sink
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// Collected messages of warning or error severity.
    pub fn validation_problems(&self) -> Vec<ValidationMessage> {
        self.validation_messages()
            .into_iter()
            .filter(|m| m.is_problem())
            .collect()
    }

    /// The shared sink the messenger writes into.
    pub fn message_sink(&self) -> MessageSink {
        self.sink.clone()
    }

    /// Number of resources created through this crate and not yet destroyed.
    pub fn live_resources(&self) -> isize {
        self.live.load(Ordering::SeqCst)
    }

    pub(crate) fn track_created(&self) {
        self.live.fetch_add(1, Ordering::SeqCst);
    }

    pub(crate) fn track_destroyed(&self) {
        self.live.fetch_sub(1, Ordering::SeqCst);
    }

    /// Attach a debug name to a Vulkan object (no-op without validation / debug utils).
    pub fn set_object_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(du) = &self.debug_utils else { return };
        if name.is_empty() {
            return;
        }
        let Ok(cname) = std::ffi::CString::new(name.replace('\0', " ")) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&cname);
        // SAFETY: the handle belongs to this device; the name lives for the call.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Option<Allocator>> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Record commands with `record`, submit them on the queue and wait for a fence.
    ///
    /// The command buffer is a fresh primary buffer in the recording state; do not end it.
    pub fn submit_and_wait<R>(&self, record: impl FnOnce(vk::CommandBuffer) -> R) -> VkResult<R> {
        let pool = self.acquire_pool()?;
        let result = self.submit_with_pool(pool, record);
        // SAFETY: the submission finished (or never started); no buffer of the pool is in use.
        let reset = unsafe {
            self.device
                .reset_command_pool(pool, vk::CommandPoolResetFlags::empty())
        };
        match reset {
            Ok(()) => self
                .free_pools
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(pool),
            // SAFETY: as above; a pool we cannot reset is simply destroyed.
            Err(_) => unsafe { self.device.destroy_command_pool(pool, None) },
        }
        result
    }

    fn acquire_pool(&self) -> VkResult<vk::CommandPool> {
        if let Some(p) = self
            .free_pools
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .pop()
        {
            return Ok(p);
        }
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::TRANSIENT)
            .queue_family_index(self.queue_family);
        // SAFETY: valid create info for our queue family.
        unsafe { self.device.create_command_pool(&info, None) }.vk("vkCreateCommandPool")
    }

    fn submit_with_pool<R>(
        &self,
        pool: vk::CommandPool,
        record: impl FnOnce(vk::CommandBuffer) -> R,
    ) -> VkResult<R> {
        let d = &self.device;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is exclusively ours for the duration of this call (taken from the free
        // list); the command buffer is recorded, submitted and waited for before we return, and
        // the fence is destroyed only after it signalled (or the submission failed).
        unsafe {
            let cmd = d
                .allocate_command_buffers(&alloc)
                .vk("vkAllocateCommandBuffers")?[0];
            d.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .vk("vkBeginCommandBuffer")?;
            let out = record(cmd);
            d.end_command_buffer(cmd).vk("vkEndCommandBuffer")?;
            let fence = d
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .vk("vkCreateFence")?;
            let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmd_infos)];
            let submitted = {
                let q = self.queue.lock().unwrap_or_else(|p| p.into_inner());
                d.queue_submit2(*q, &submit, fence)
            };
            let waited = match submitted {
                Ok(()) => d
                    .wait_for_fences(&[fence], true, u64::MAX)
                    .vk("vkWaitForFences"),
                Err(result) => Err(VkError::Vulkan {
                    call: "vkQueueSubmit2",
                    result,
                }),
            };
            d.destroy_fence(fence, None);
            d.free_command_buffers(pool, &[cmd]);
            waited?;
            Ok(out)
        }
    }

    /// Whether the context was created for a window (surface and swapchain extensions).
    pub fn window_enabled(&self) -> bool {
        self.window
    }

    /// Wait until the device is idle.
    pub fn wait_idle(&self) -> VkResult<()> {
        // SAFETY: waiting has no preconditions besides a live device; the queue lock keeps
        // other threads from submitting concurrently (queue access is externally synchronised).
        let _q = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        unsafe { self.device.device_wait_idle() }.vk("vkDeviceWaitIdle")
    }

    /// Destroy the context and return every validation message collected during its life,
    /// including those emitted while destroying the device (e.g. leaked objects).
    pub fn finish(mut self) -> Vec<ValidationMessage> {
        self.teardown();
        let sink = self.sink.clone();
        drop(self);
        let mut v = sink.lock().unwrap_or_else(|p| p.into_inner());
        std::mem::take(&mut *v)
    }

    fn teardown(&mut self) {
        if self.torn_down {
            return;
        }
        self.torn_down = true;
        let live = self.live_resources();
        if live != 0 {
            tracing::error!(live, "Context destroyed with live lucent-vk resources");
        }
        // SAFETY: after waiting idle no command uses any object; the pools, the allocator (which
        // frees its memory blocks), the device, the messenger and the instance are destroyed
        // in child-before-parent order, once (guarded by `torn_down`).
        unsafe {
            let _ = self.device.device_wait_idle();
            for pool in self
                .free_pools
                .get_mut()
                .unwrap_or_else(|p| p.into_inner())
                .drain(..)
            {
                self.device.destroy_command_pool(pool, None);
            }
            drop(
                self.allocator
                    .get_mut()
                    .unwrap_or_else(|p| p.into_inner())
                    .take(),
            );
            self.device.destroy_device(None);
            self.parts.destroy();
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        self.teardown();
    }
}

impl std::fmt::Debug for Context {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context")
            .field("device", &self.info.name)
            .field("ray_tracing", &self.ray_tracing())
            .field("validation", &self.validation_enabled())
            .finish()
    }
}

struct CreatedDevice {
    device: ash::Device,
    queue_family: u32,
    enabled: FeatureSupport,
    rt_enabled: bool,
    rt_reason: Option<String>,
}

fn create_device(
    instance: &ash::Instance,
    pdev: vk::PhysicalDevice,
    info: &DeviceInfo,
    want_rt: bool,
    window: bool,
) -> VkResult<CreatedDevice> {
    let queue_family =
        info.graphics_compute_queue_family
            .ok_or_else(|| VkError::UnsuitableDevice {
                device: info.name.clone(),
                reason: "no graphics+compute queue".into(),
            })?;
    let s = info.features;
    let rt_enabled = want_rt && info.supports_ray_tracing();
    let rt_reason = if rt_enabled {
        None
    } else if !want_rt {
        Some("ray tracing disabled by configuration".to_owned())
    } else {
        info.ray_tracing_missing()
    };
    let ray_query = rt_enabled && s.ray_query;

    let mut extensions: Vec<*const c_char> = Vec::new();
    if window {
        extensions.push(ash::khr::swapchain::NAME.as_ptr());
    }
    if rt_enabled {
        extensions.extend(device::RT_EXTENSIONS.iter().map(|e| e.as_ptr()));
        if ray_query {
            extensions.push(ash::khr::ray_query::NAME.as_ptr());
        }
    }

    let enabled = FeatureSupport {
        acceleration_structure: rt_enabled,
        ray_tracing_pipeline: rt_enabled,
        ray_query,
        ..s
    };
    let core = vk::PhysicalDeviceFeatures::default()
        .sampler_anisotropy(enabled.sampler_anisotropy)
        .shader_int64(enabled.shader_int64)
        .multi_draw_indirect(enabled.multi_draw_indirect)
        .draw_indirect_first_instance(enabled.draw_indirect_first_instance)
        .fill_mode_non_solid(enabled.fill_mode_non_solid);
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
        .buffer_device_address(true)
        .descriptor_indexing(true)
        .runtime_descriptor_array(true)
        .shader_sampled_image_array_non_uniform_indexing(true)
        .descriptor_binding_partially_bound(true)
        .shader_storage_buffer_array_non_uniform_indexing(
            enabled.shader_storage_buffer_array_non_uniform_indexing,
        )
        .descriptor_binding_variable_descriptor_count(
            enabled.descriptor_binding_variable_descriptor_count,
        )
        .descriptor_binding_sampled_image_update_after_bind(
            enabled.descriptor_binding_sampled_image_update_after_bind,
        )
        .scalar_block_layout(enabled.scalar_block_layout)
        .timeline_semaphore(enabled.timeline_semaphore)
        .host_query_reset(enabled.host_query_reset);
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(true)
        .dynamic_rendering(true)
        .maintenance4(enabled.maintenance4);
    let mut fas =
        vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default().acceleration_structure(true);
    let mut frt =
        vk::PhysicalDeviceRayTracingPipelineFeaturesKHR::default().ray_tracing_pipeline(true);
    let mut frq = vk::PhysicalDeviceRayQueryFeaturesKHR::default().ray_query(true);
    let mut features2 = vk::PhysicalDeviceFeatures2::default()
        .features(core)
        .push_next(&mut f12)
        .push_next(&mut f13);
    if rt_enabled {
        features2 = features2.push_next(&mut fas).push_next(&mut frt);
        if ray_query {
            features2 = features2.push_next(&mut frq);
        }
    }

    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let create = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&extensions)
        .push_next(&mut features2);
    // SAFETY: all pointers in `create` reference locals alive across the call; only features the
    // device reports as supported (or required and checked by `unsuitable_reason`) are enabled,
    // and only extensions it exposes.
    let device = unsafe { instance.create_device(pdev, &create, None) }.vk("vkCreateDevice")?;
    Ok(CreatedDevice {
        device,
        queue_family,
        enabled,
        rt_enabled,
        rt_reason,
    })
}
