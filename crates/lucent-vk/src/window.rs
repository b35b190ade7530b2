//! Presenting to a window: a surface (X11 Xlib/XCB or Wayland, through `ash-window`), its
//! swapchain with one render pass that clears each image and leaves it ready to present, and the
//! per-frame acquire / record / submit / present loop.
//!
//! Resizing marks the swapchain stale; it is recreated before the next frame, also when the
//! driver reports it out of date or suboptimal. A zero-sized (minimized) window skips frames.
//! `vsync` picks FIFO; without it MAILBOX, else IMMEDIATE, else FIFO (always available).
//!
//! Only a context created with [`crate::ContextConfig::window`] can present.

use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use crate::context::Context;
use crate::error::{VkCall, VkError, VkResult};

/// How to create a [`Swapchain`].
#[derive(Debug, Clone, Copy)]
pub struct SwapchainDesc {
    /// Window width in physical pixels (used when the surface does not dictate its size).
    pub width: u32,
    /// Window height in physical pixels.
    pub height: u32,
    /// Wait for vertical blank (FIFO) instead of presenting at once.
    pub vsync: bool,
}

/// What [`Swapchain::draw_frame`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameOutcome {
    /// The frame was recorded, submitted and presented.
    Presented,
    /// Nothing was drawn: the window has no area (minimized) or the swapchain was out of date
    /// (it is recreated before the next frame).
    Skipped,
}

/// A copy of a presented image (UI included), as tightly packed RGBA8.
#[derive(Debug, Clone)]
pub struct Capture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` RGBA8 pixels, rows top to bottom.
    pub rgba: Vec<u8>,
}

/// A window surface and its swapchain.
pub struct Swapchain {
    surface_loader: ash::khr::surface::Instance,
    loader: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: vk::SwapchainKHR,
    format: vk::SurfaceFormatKHR,
    extent: vk::Extent2D,
    present_mode: vk::PresentModeKHR,
    render_pass: vk::RenderPass,
    views: Vec<vk::ImageView>,
    framebuffers: Vec<vk::Framebuffer>,
    /// One per swapchain image: signalled by the frame's submit, waited on by its present.
    rendered: Vec<vk::Semaphore>,
    acquired: vk::Semaphore,
    fence: vk::Fence,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    upload_pool: vk::CommandPool,
    wanted: vk::Extent2D,
    vsync: bool,
    stale: bool,
    can_capture: bool,
    images: Vec<vk::Image>,
}

impl Swapchain {
    /// Creates a surface for the window and its swapchain.
    pub fn new(
        ctx: &Context,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        desc: &SwapchainDesc,
    ) -> VkResult<Self> {
        if !ctx.window_enabled() {
            return Err(VkError::SurfaceUnsupported(
                "the context was created without ContextConfig::window".into(),
            ));
        }
        let surface_loader = ash::khr::surface::Instance::new(ctx.entry(), ctx.instance());
        // SAFETY: the handles come from a live window the caller keeps alive longer than the
        // swapchain; the instance was created with the surface extensions.
        let surface = unsafe {
            ash_window::create_surface(ctx.entry(), ctx.instance(), display, window, None)
        }
        .vk("vkCreate*SurfaceKHR")?;
        let mut me = Self {
            loader: ash::khr::swapchain::Device::new(ctx.instance(), ctx.device()),
            surface_loader,
            surface,
            swapchain: vk::SwapchainKHR::null(),
            format: vk::SurfaceFormatKHR::default(),
            extent: vk::Extent2D::default(),
            present_mode: vk::PresentModeKHR::FIFO,
            render_pass: vk::RenderPass::null(),
            views: Vec::new(),
            framebuffers: Vec::new(),
            rendered: Vec::new(),
            acquired: vk::Semaphore::null(),
            fence: vk::Fence::null(),
            pool: vk::CommandPool::null(),
            cmd: vk::CommandBuffer::null(),
            upload_pool: vk::CommandPool::null(),
            wanted: vk::Extent2D {
                width: desc.width,
                height: desc.height,
            },
            vsync: desc.vsync,
            stale: true,
            can_capture: false,
            images: Vec::new(),
        };
        match me.init(ctx) {
            Ok(()) => Ok(me),
            Err(e) => {
                me.destroy(ctx);
                Err(e)
            }
        }
    }

    fn init(&mut self, ctx: &Context) -> VkResult<()> {
        let device = ctx.device();
        // SAFETY: the surface and physical device are live; the family index is the context's.
        let supported = unsafe {
            self.surface_loader.get_physical_device_surface_support(
                ctx.physical_device(),
                ctx.queue_family(),
                self.surface,
            )
        }
        .vk("vkGetPhysicalDeviceSurfaceSupportKHR")?;
        if !supported {
            return Err(VkError::SurfaceUnsupported(format!(
                "the queue of {} cannot present to this window",
                ctx.info().name
            )));
        }
        // SAFETY: as above.
        let formats = unsafe {
            self.surface_loader
                .get_physical_device_surface_formats(ctx.physical_device(), self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
        self.format = choose_format(&formats).ok_or_else(|| {
            VkError::SurfaceUnsupported("the surface offers no colour format".into())
        })?;
        self.render_pass = create_render_pass(device, self.format.format)?;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family())
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos on a live device; every object is destroyed in `destroy`.
        unsafe {
            self.pool = device
                .create_command_pool(&pool_info, None)
                .vk("vkCreateCommandPool")?;
            self.upload_pool = device
                .create_command_pool(&pool_info, None)
                .vk("vkCreateCommandPool")?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(self.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            self.cmd = device
                .allocate_command_buffers(&alloc)
                .vk("vkAllocateCommandBuffers")?[0];
            self.acquired = device
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                .vk("vkCreateSemaphore")?;
            self.fence = device
                .create_fence(
                    &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                    None,
                )
                .vk("vkCreateFence")?;
        }
        self.recreate(ctx)?;
        Ok(())
    }

    /// The render pass every frame runs in (one colour attachment, the swapchain image).
    pub fn render_pass(&self) -> vk::RenderPass {
        self.render_pass
    }

    /// The swapchain's colour format.
    pub fn format(&self) -> vk::Format {
        self.format.format
    }

    /// The current image size (zero while minimized).
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The present mode in use.
    pub fn present_mode(&self) -> vk::PresentModeKHR {
        self.present_mode
    }

    /// A command pool for one-time uploads (for example a UI renderer's textures).
    pub fn upload_pool(&self) -> vk::CommandPool {
        self.upload_pool
    }

    /// The window changed size: the swapchain is recreated before the next frame.
    pub fn resize(&mut self, width: u32, height: u32) {
        self.wanted = vk::Extent2D { width, height };
        self.stale = true;
    }

    /// Turns vsync on or off (recreates the swapchain before the next frame).
    pub fn set_vsync(&mut self, vsync: bool) {
        if vsync != self.vsync {
            self.vsync = vsync;
            self.stale = true;
        }
    }

    /// Waits until the previous frame's commands finished (so its resources can be changed).
    pub fn wait_frame(&self, ctx: &Context) -> VkResult<()> {
        // SAFETY: the fence is live; waiting has no other precondition.
        unsafe { ctx.device().wait_for_fences(&[self.fence], true, u64::MAX) }.vk("vkWaitForFences")
    }

    fn destroy_images(&mut self, device: &ash::Device) {
        // SAFETY: called only after the device is idle; the handles were created here.
        unsafe {
            for fb in self.framebuffers.drain(..) {
                device.destroy_framebuffer(fb, None);
            }
            for v in self.views.drain(..) {
                device.destroy_image_view(v, None);
            }
            for s in self.rendered.drain(..) {
                device.destroy_semaphore(s, None);
            }
        }
    }

    /// (Re)creates the swapchain at the surface's current size; a zero size leaves none.
    fn recreate(&mut self, ctx: &Context) -> VkResult<()> {
        let device = ctx.device();
        ctx.wait_idle()?;
        // SAFETY: live surface and physical device.
        let caps = unsafe {
            self.surface_loader
                .get_physical_device_surface_capabilities(ctx.physical_device(), self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: self
                    .wanted
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: self
                    .wanted
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        self.destroy_images(device);
        if extent.width == 0 || extent.height == 0 {
            // Minimized: keep the old swapchain object (if any) for reuse, draw nothing.
            self.extent = vk::Extent2D::default();
            return Ok(());
        }
        // SAFETY: as above.
        let modes = unsafe {
            self.surface_loader
                .get_physical_device_surface_present_modes(ctx.physical_device(), self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfacePresentModesKHR")?;
        self.present_mode = choose_present_mode(&modes, self.vsync);
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let composite = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|f| caps.supported_composite_alpha.contains(*f))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        if caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_DST)
        {
            usage |= vk::ImageUsageFlags::TRANSFER_DST;
        }
        self.can_capture = caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_SRC)
            && matches!(
                self.format.format,
                vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_UNORM
            );
        if self.can_capture {
            usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(self.format.format)
            .image_color_space(self.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(composite)
            .present_mode(self.present_mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: valid create info; the old swapchain is retired by this call and destroyed
        // right after (the device is idle, so none of its images is in use).
        unsafe {
            self.swapchain = self
                .loader
                .create_swapchain(&info, None)
                .vk("vkCreateSwapchainKHR")?;
            if old != vk::SwapchainKHR::null() {
                self.loader.destroy_swapchain(old, None);
            }
        }
        self.extent = extent;
        tracing::debug!(?extent, mode = ?self.present_mode, "swapchain (re)created");
        // SAFETY: the swapchain was just created.
        let images = unsafe { self.loader.get_swapchain_images(self.swapchain) }
            .vk("vkGetSwapchainImagesKHR")?;
        self.images = images.clone();
        for image in images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(self.format.format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            // SAFETY: the image belongs to the live swapchain; the view and framebuffer are
            // destroyed (in `destroy_images`) before the swapchain.
            unsafe {
                let view = device
                    .create_image_view(&view_info, None)
                    .vk("vkCreateImageView")?;
                self.views.push(view);
                let attachments = [view];
                let fb_info = vk::FramebufferCreateInfo::default()
                    .render_pass(self.render_pass)
                    .attachments(&attachments)
                    .width(extent.width)
                    .height(extent.height)
                    .layers(1);
                self.framebuffers.push(
                    device
                        .create_framebuffer(&fb_info, None)
                        .vk("vkCreateFramebuffer")?,
                );
                self.rendered.push(
                    device
                        .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                        .vk("vkCreateSemaphore")?,
                );
            }
        }
        self.stale = false;
        Ok(())
    }

    /// Draws one frame: acquires an image, begins the render pass (cleared to `clear`), lets
    /// `record` add commands inside it, submits and presents. Skips the frame while the window
    /// has no area or the swapchain is out of date. With `capture`, the presented image is also
    /// copied back (waits for the frame).
    pub fn draw_frame(
        &mut self,
        ctx: &Context,
        clear: [f32; 4],
        capture: bool,
        record: impl FnOnce(vk::CommandBuffer, vk::Extent2D),
    ) -> VkResult<(FrameOutcome, Option<Capture>)> {
        if self.stale || self.extent.width == 0 {
            self.recreate(ctx)?;
            if self.extent.width == 0 || self.extent.height == 0 {
                return Ok((FrameOutcome::Skipped, None));
            }
        }
        if capture && !self.can_capture {
            return Err(VkError::SurfaceUnsupported(
                "this surface's images cannot be copied back (no TRANSFER_SRC or not 8-bit RGBA)"
                    .into(),
            ));
        }
        let mut readback = if capture {
            Some(crate::Buffer::create(
                ctx,
                &crate::BufferDesc::new(
                    "swapchain capture",
                    u64::from(self.extent.width) * u64::from(self.extent.height) * 4,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    crate::MemLocation::GpuToCpu,
                ),
            )?)
        } else {
            None
        };
        let result = self.draw_frame_inner(ctx, clear, readback.as_ref(), record);
        let out = match (result, readback.take()) {
            (Ok(FrameOutcome::Presented), Some(buffer)) => {
                let read = self
                    .wait_frame(ctx)
                    .and_then(|_| buffer.read_bytes(0, buffer.size()));
                buffer.destroy(ctx);
                let mut rgba = read?;
                if self.format.format == vk::Format::B8G8R8A8_UNORM {
                    for px in rgba.chunks_exact_mut(4) {
                        px.swap(0, 2);
                    }
                }
                Ok((
                    FrameOutcome::Presented,
                    Some(Capture {
                        width: self.extent.width,
                        height: self.extent.height,
                        rgba,
                    }),
                ))
            }
            (r, buffer) => {
                if let Some(b) = buffer {
                    let _ = self.wait_frame(ctx);
                    b.destroy(ctx);
                }
                r.map(|o| (o, None))
            }
        };
        out
    }

    fn draw_frame_inner(
        &mut self,
        ctx: &Context,
        clear: [f32; 4],
        readback: Option<&crate::Buffer>,
        record: impl FnOnce(vk::CommandBuffer, vk::Extent2D),
    ) -> VkResult<FrameOutcome> {
        let device = ctx.device();
        self.wait_frame(ctx)?;
        // SAFETY: the swapchain and semaphore are live; the previous use of `acquired` was
        // waited on by the previous submit, which the fence wait above saw complete.
        let acquired = unsafe {
            self.loader.acquire_next_image(
                self.swapchain,
                u64::MAX,
                self.acquired,
                vk::Fence::null(),
            )
        };
        let index = match acquired {
            Ok((i, suboptimal)) => {
                if suboptimal {
                    self.stale = true;
                }
                i as usize
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok(FrameOutcome::Skipped);
            }
            Err(result) => {
                return Err(VkError::Vulkan {
                    call: "vkAcquireNextImageKHR",
                    result,
                })
            }
        };
        let cmd = self.cmd;
        let clear_values = [vk::ClearValue {
            color: vk::ClearColorValue { float32: clear },
        }];
        let rp_begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.render_pass)
            .framebuffer(self.framebuffers[index])
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: self.extent,
            })
            .clear_values(&clear_values);
        // SAFETY: the command buffer is not in use (fence waited); the framebuffer matches the
        // render pass and the acquired image.
        unsafe {
            device.reset_fences(&[self.fence]).vk("vkResetFences")?;
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .vk("vkResetCommandBuffer")?;
            device
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .vk("vkBeginCommandBuffer")?;
            device.cmd_begin_render_pass(cmd, &rp_begin, vk::SubpassContents::INLINE);
        }
        record(cmd, self.extent);
        // SAFETY: recording inside the render pass begun above.
        unsafe { device.cmd_end_render_pass(cmd) };
        if let Some(buffer) = readback {
            let image = self.images[index];
            let range = vk::ImageSubresourceRange {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                base_mip_level: 0,
                level_count: 1,
                base_array_layer: 0,
                layer_count: 1,
            };
            let to_src = vk::ImageMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
                .old_layout(vk::ImageLayout::PRESENT_SRC_KHR)
                .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image)
                .subresource_range(range);
            let to_present = to_src
                .src_access_mask(vk::AccessFlags::TRANSFER_READ)
                .dst_access_mask(vk::AccessFlags::empty())
                .old_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .new_layout(vk::ImageLayout::PRESENT_SRC_KHR);
            let region = vk::BufferImageCopy::default()
                .image_subresource(vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                })
                .image_extent(vk::Extent3D {
                    width: self.extent.width,
                    height: self.extent.height,
                    depth: 1,
                });
            let to_host = vk::BufferMemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(buffer.raw())
                .size(vk::WHOLE_SIZE);
            // SAFETY: the image was rendered above (the render pass left it in PRESENT_SRC);
            // the buffer holds width × height × 4 bytes; the barriers order the copy after the
            // render pass and the host read after the copy, and hand the image back to present.
            unsafe {
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_src],
                );
                device.cmd_copy_image_to_buffer(
                    cmd,
                    image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buffer.raw(),
                    &[region],
                );
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE | vk::PipelineStageFlags::HOST,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[to_host],
                    &[to_present],
                );
            }
        }
        let waits = [self.acquired];
        let stages = [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT];
        let signals = [self.rendered[index]];
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals);
        let swapchains = [self.swapchain];
        let indices = [index as u32];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let presented = ctx.with_queue(|queue| {
            // SAFETY: recording is complete; the queue is locked by `with_queue`; every array
            // above lives until the calls return.
            unsafe {
                device.end_command_buffer(cmd).vk("vkEndCommandBuffer")?;
                device
                    .queue_submit(queue, &[submit], self.fence)
                    .vk("vkQueueSubmit")?;
                Ok::<_, VkError>(self.loader.queue_present(queue, &present))
            }
        })?;
        match presented {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(result) => {
                return Err(VkError::Vulkan {
                    call: "vkQueuePresentKHR",
                    result,
                })
            }
        }
        Ok(FrameOutcome::Presented)
    }

    /// Destroys the swapchain, its surface and every object made for them (waits idle first).
    pub fn destroy(&mut self, ctx: &Context) {
        let _ = ctx.wait_idle();
        let device = ctx.device();
        self.destroy_images(device);
        // SAFETY: the device is idle; each handle is destroyed once and nulled.
        unsafe {
            if self.swapchain != vk::SwapchainKHR::null() {
                self.loader.destroy_swapchain(self.swapchain, None);
                self.swapchain = vk::SwapchainKHR::null();
            }
            if self.render_pass != vk::RenderPass::null() {
                device.destroy_render_pass(self.render_pass, None);
                self.render_pass = vk::RenderPass::null();
            }
            if self.acquired != vk::Semaphore::null() {
                device.destroy_semaphore(self.acquired, None);
                self.acquired = vk::Semaphore::null();
            }
            if self.fence != vk::Fence::null() {
                device.destroy_fence(self.fence, None);
                self.fence = vk::Fence::null();
            }
            for pool in [&mut self.pool, &mut self.upload_pool] {
                if *pool != vk::CommandPool::null() {
                    device.destroy_command_pool(*pool, None);
                    *pool = vk::CommandPool::null();
                }
            }
            if self.surface != vk::SurfaceKHR::null() {
                self.surface_loader.destroy_surface(self.surface, None);
                self.surface = vk::SurfaceKHR::null();
            }
        }
    }
}

/// A second memory allocator on the context's device, for a UI renderer that manages its own
/// memory through `gpu-allocator`. Drop every user, then the allocator, before the context.
pub fn ui_allocator(ctx: &Context) -> VkResult<Arc<Mutex<Allocator>>> {
    let allocator = Allocator::new(&AllocatorCreateDesc {
        instance: ctx.instance().clone(),
        device: ctx.device().clone(),
        physical_device: ctx.physical_device(),
        debug_settings: Default::default(),
        buffer_device_address: true,
        allocation_sizes: Default::default(),
    })?;
    Ok(Arc::new(Mutex::new(allocator)))
}

/// Prefers an 8-bit UNORM format (the UI renderer writes sRGB-encoded values itself).
fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    let preferred = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];
    formats
        .iter()
        .find(|f| {
            preferred.contains(&f.format) && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
        })
        .or_else(|| formats.first())
        .copied()
}

fn choose_present_mode(modes: &[vk::PresentModeKHR], vsync: bool) -> vk::PresentModeKHR {
    if vsync {
        return vk::PresentModeKHR::FIFO;
    }
    [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
        .into_iter()
        .find(|m| modes.contains(m))
        .unwrap_or(vk::PresentModeKHR::FIFO)
}

fn create_render_pass(device: &ash::Device, format: vk::Format) -> VkResult<vk::RenderPass> {
    let attachments = [vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::PRESENT_SRC_KHR)];
    let color = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color)];
    let dependencies = [vk::SubpassDependency::default()
        .src_subpass(vk::SUBPASS_EXTERNAL)
        .dst_subpass(0)
        .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .src_access_mask(vk::AccessFlags::empty())
        .dst_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: valid create info on a live device; destroyed in `Swapchain::destroy`.
    unsafe { device.create_render_pass(&info, None) }.vk("vkCreateRenderPass")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vsync_is_fifo_and_no_vsync_prefers_mailbox_then_immediate() {
        use vk::PresentModeKHR as M;
        assert_eq!(choose_present_mode(&[M::MAILBOX, M::FIFO], true), M::FIFO);
        assert_eq!(
            choose_present_mode(&[M::FIFO, M::IMMEDIATE, M::MAILBOX], false),
            M::MAILBOX
        );
        assert_eq!(
            choose_present_mode(&[M::FIFO, M::IMMEDIATE], false),
            M::IMMEDIATE
        );
        assert_eq!(choose_present_mode(&[M::FIFO], false), M::FIFO);
    }

    #[test]
    fn unorm_bgra_is_preferred() {
        let f = |format| vk::SurfaceFormatKHR {
            format,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        };
        let chosen = choose_format(&[f(vk::Format::B8G8R8A8_SRGB), f(vk::Format::B8G8R8A8_UNORM)]);
        assert_eq!(chosen.map(|c| c.format), Some(vk::Format::B8G8R8A8_UNORM));
        assert_eq!(choose_format(&[]), None);
    }
}
