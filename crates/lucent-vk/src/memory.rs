//! Buffers, images and samplers backed by `gpu-allocator`.
//!
//! Ownership: each resource is a plain owned value created from a [`Context`] and destroyed with
//! its `destroy(self, ctx)` method. Nothing is freed on `Drop` (the device is not reachable from
//! the resource); forgetting to destroy shows up as a non-zero [`Context::live_resources`] and as
//! validation-layer leak reports when the device is destroyed.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use crate::context::Context;
use crate::error::{VkCall, VkError, VkResult};

/// Where a buffer's memory lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MemLocation {
    /// Device-local, not host visible.
    GpuOnly,
    /// Host visible, written by the CPU, read by the GPU (uploads, per-frame data).
    CpuToGpu,
    /// Host visible and cached, written by the GPU, read by the CPU (readback).
    GpuToCpu,
}

impl MemLocation {
    fn to_alloc(self) -> MemoryLocation {
        match self {
            Self::GpuOnly => MemoryLocation::GpuOnly,
            Self::CpuToGpu => MemoryLocation::CpuToGpu,
            Self::GpuToCpu => MemoryLocation::GpuToCpu,
        }
    }
}

/// How to create a [`Buffer`].
#[derive(Debug, Clone)]
pub struct BufferDesc<'a> {
    /// Debug name (also the allocation name).
    pub name: &'a str,
    /// Size in bytes (> 0).
    pub size: u64,
    /// Usage flags. Add `SHADER_DEVICE_ADDRESS` to get [`Buffer::device_address`].
    pub usage: vk::BufferUsageFlags,
    /// Memory location.
    pub location: MemLocation,
    /// Minimum alignment of the allocation (0: what the driver requires).
    pub alignment: u64,
}

impl<'a> BufferDesc<'a> {
    /// A description with default alignment.
    pub fn new(
        name: &'a str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemLocation,
    ) -> Self {
        Self {
            name,
            size,
            usage,
            location,
            alignment: 0,
        }
    }

    /// Require a minimum alignment (also of the device address).
    pub fn with_alignment(mut self, alignment: u64) -> Self {
        self.alignment = alignment;
        self
    }
}

/// A `VkBuffer` with its memory.
#[derive(Debug)]
pub struct Buffer {
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    address: Option<vk::DeviceAddress>,
    usage: vk::BufferUsageFlags,
    location: MemLocation,
    name: String,
}

fn check_range(name: &str, size: u64, offset: u64, len: u64) -> VkResult<()> {
    let end = offset.saturating_add(len);
    if end > size {
        return Err(VkError::OutOfBounds {
            name: name.to_owned(),
            offset,
            end,
            size,
        });
    }
    Ok(())
}

impl Buffer {
    /// Create a buffer and bind fresh memory to it.
    pub fn create(ctx: &Context, desc: &BufferDesc<'_>) -> VkResult<Self> {
        if desc.size == 0 {
            return Err(VkError::InvalidArgument(format!(
                "buffer '{}' has size 0",
                desc.name
            )));
        }
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed on every error path below.
        let raw = unsafe { device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: `raw` is a live buffer of this device.
        let mut requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        requirements.alignment = requirements.alignment.max(desc.alignment.max(1));
        let allocation = {
            let mut guard = ctx.allocator();
            let alloc = guard.as_mut().expect("allocator alive while context lives");
            alloc.allocate(&AllocationCreateDesc {
                name: desc.name,
                requirements,
                location: desc.location.to_alloc(),
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
        };
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: never bound nor used.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(e.into());
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements (size, alignment, type).
        if let Err(result) =
            unsafe { device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) }
        {
            // SAFETY: unbound buffer; the allocation goes back to the allocator.
            unsafe { device.destroy_buffer(raw, None) };
            let _ = ctx.allocator().as_mut().map(|a| a.free(allocation));
            return Err(VkError::Vulkan {
                call: "vkBindBufferMemory",
                result,
            });
        }
        let address = desc
            .usage
            .contains(vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS)
            .then(|| {
                // SAFETY: the buffer has SHADER_DEVICE_ADDRESS usage and bound memory; the
                // bufferDeviceAddress feature is always enabled by the context.
                unsafe {
                    device.get_buffer_device_address(
                        &vk::BufferDeviceAddressInfo::default().buffer(raw),
                    )
                }
            });
        if let Some(a) = address {
            if desc.alignment > 1 && a % desc.alignment != 0 {
                tracing::warn!(
                    name = desc.name,
                    address = a,
                    alignment = desc.alignment,
                    "buffer device address is less aligned than requested"
                );
            }
        }
        ctx.set_object_name(raw, desc.name);
        ctx.track_created();
        Ok(Self {
            raw,
            allocation: Some(allocation),
            size: desc.size,
            address,
            usage: desc.usage,
            location: desc.location,
            name: desc.name.to_owned(),
        })
    }

    /// Convenience: create a host-visible buffer holding `data`.
    pub fn from_bytes(
        ctx: &Context,
        name: &str,
        usage: vk::BufferUsageFlags,
        data: &[u8],
    ) -> VkResult<Self> {
        let mut b = Self::create(
            ctx,
            &BufferDesc::new(name, data.len() as u64, usage, MemLocation::CpuToGpu),
        )?;
        if let Err(e) = b.write_bytes(0, data) {
            b.destroy(ctx);
            return Err(e);
        }
        Ok(b)
    }

    /// Destroy the buffer and free its memory. The GPU must no longer use it.
    pub fn destroy(mut self, ctx: &Context) {
        // SAFETY: the caller guarantees no pending GPU work references the buffer.
        unsafe { ctx.device().destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Some(alloc) = ctx.allocator().as_mut() {
                if let Err(e) = alloc.free(a) {
                    tracing::error!(name = %self.name, "freeing buffer memory failed: {e}");
                }
            }
        }
        ctx.track_destroyed();
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Usage flags.
    pub fn usage(&self) -> vk::BufferUsageFlags {
        self.usage
    }

    /// Debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Memory location.
    pub fn location(&self) -> MemLocation {
        self.location
    }

    /// Device address (only with `SHADER_DEVICE_ADDRESS` usage).
    pub fn device_address(&self) -> Option<vk::DeviceAddress> {
        self.address
    }

    /// Device address or an error naming the buffer.
    pub fn address(&self) -> VkResult<vk::DeviceAddress> {
        self.address.ok_or_else(|| {
            VkError::InvalidArgument(format!(
                "buffer '{}' was created without SHADER_DEVICE_ADDRESS usage",
                self.name
            ))
        })
    }

    /// Host mapping of a `CpuToGpu`/`GpuToCpu` buffer. `GpuOnly` buffers are never mapped, even
    /// where the memory happens to be host visible (lavapipe, UMA), so code behaves the same on
    /// every device.
    pub fn mapped(&self) -> Option<&[u8]> {
        if self.location == MemLocation::GpuOnly {
            return None;
        }
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
    }

    /// Mutable host mapping (see [`Buffer::mapped`]).
    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        if self.location == MemLocation::GpuOnly {
            return None;
        }
        let size = self.size as usize;
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
    }

    /// Write bytes into a host-visible buffer (memory is host coherent).
    pub fn write_bytes(&mut self, offset: u64, data: &[u8]) -> VkResult<()> {
        check_range(&self.name, self.size, offset, data.len() as u64)?;
        let name = self.name.clone();
        let map = self.mapped_mut().ok_or(VkError::NotHostVisible(name))?;
        map[offset as usize..offset as usize + data.len()].copy_from_slice(data);
        Ok(())
    }

    /// Write plain-old-data values into a host-visible buffer.
    pub fn write_pod<T: bytemuck::Pod>(&mut self, offset: u64, data: &[T]) -> VkResult<()> {
        self.write_bytes(offset, bytemuck::cast_slice(data))
    }

    /// Read bytes from a host-visible buffer.
    pub fn read_bytes(&self, offset: u64, len: u64) -> VkResult<Vec<u8>> {
        check_range(&self.name, self.size, offset, len)?;
        let map = self
            .mapped()
            .ok_or_else(|| VkError::NotHostVisible(self.name.clone()))?;
        Ok(map[offset as usize..(offset + len) as usize].to_vec())
    }

    /// Read plain-old-data values from a host-visible buffer.
    pub fn read_pod<T: bytemuck::Pod>(&self, offset: u64, count: usize) -> VkResult<Vec<T>> {
        let bytes = self.read_bytes(offset, (count * std::mem::size_of::<T>()) as u64)?;
        Ok(bytes
            .chunks_exact(std::mem::size_of::<T>().max(1))
            .map(bytemuck::pod_read_unaligned)
            .collect())
    }
}

/// Bytes per texel of uncompressed formats this crate can upload and read back.
pub fn format_texel_size(format: vk::Format) -> Option<u32> {
    use vk::Format as F;
    Some(match format {
        F::R8_UNORM | F::R8_SNORM | F::R8_UINT | F::R8_SRGB => 1,
        F::R8G8_UNORM | F::R8G8_SNORM | F::R8G8_UINT | F::R8G8_SRGB => 2,
        F::R16_UNORM | F::R16_SFLOAT | F::R16_UINT | F::D16_UNORM => 2,
        F::R8G8B8A8_UNORM
        | F::R8G8B8A8_SNORM
        | F::R8G8B8A8_UINT
        | F::R8G8B8A8_SRGB
        | F::B8G8R8A8_UNORM
        | F::B8G8R8A8_SRGB
        | F::A2B10G10R10_UNORM_PACK32
        | F::B10G11R11_UFLOAT_PACK32
        | F::E5B9G9R9_UFLOAT_PACK32
        | F::R16G16_UNORM
        | F::R16G16_SFLOAT
        | F::R32_SFLOAT
        | F::R32_UINT
        | F::R32_SINT
        | F::D32_SFLOAT
        | F::X8_D24_UNORM_PACK32
        | F::D24_UNORM_S8_UINT => 4,
        F::R16G16B16A16_UNORM
        | F::R16G16B16A16_SFLOAT
        | F::R16G16B16A16_UINT
        | F::R32G32_SFLOAT
        | F::R32G32_UINT => 8,
        F::R32G32B32_SFLOAT => 12,
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT => 16,
        _ => return None,
    })
}

/// Aspect flags for views and copies of `format`.
pub fn format_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    use vk::Format as F;
    match format {
        F::D16_UNORM | F::D32_SFLOAT | F::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        F::D16_UNORM_S8_UINT | F::D24_UNORM_S8_UINT | F::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH
        }
        F::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Number of mip levels of a full chain for `width` x `height`.
pub fn full_mip_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// How to create an [`Image`] (2D, optimal tiling, device local; one layer and one sample
/// unless set).
#[derive(Debug, Clone)]
pub struct ImageDesc<'a> {
    /// Debug name.
    pub name: &'a str,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Texel format.
    pub format: vk::Format,
    /// Usage flags (add `TRANSFER_DST` to upload, `TRANSFER_SRC` to read back).
    pub usage: vk::ImageUsageFlags,
    /// Number of mip levels (>= 1).
    pub mip_levels: u32,
    /// Number of array layers (>= 1).
    pub layers: u32,
    /// A layered image (set by [`ImageDesc::with_layers`]): its main view is a 2D array, even
    /// of one layer, and an attachment gets a 2D view per layer to render into.
    pub array: bool,
    /// Samples per texel (multisampled attachments).
    pub samples: vk::SampleCountFlags,
}

impl<'a> ImageDesc<'a> {
    /// One mip level.
    pub fn new(
        name: &'a str,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> Self {
        Self {
            name,
            width,
            height,
            format,
            usage,
            mip_levels: 1,
            layers: 1,
            array: false,
            samples: vk::SampleCountFlags::TYPE_1,
        }
    }

    /// A layered image of `layers` array layers (see [`ImageDesc::array`]).
    pub fn with_layers(mut self, layers: u32) -> Self {
        self.layers = layers;
        self.array = true;
        self
    }

    /// Set the sample count (multisampled attachments).
    pub fn with_samples(mut self, samples: vk::SampleCountFlags) -> Self {
        self.samples = samples;
        self
    }

    /// Set the number of mip levels.
    pub fn with_mips(mut self, mip_levels: u32) -> Self {
        self.mip_levels = mip_levels;
        self
    }
}

/// A 2D image (or 2D array) with its memory and a view over all its mip levels and layers
/// (when its usage allows one).
#[derive(Debug)]
pub struct Image {
    raw: vk::Image,
    view: vk::ImageView,
    /// One 2D view per layer of a layered attachment (empty otherwise).
    layer_views: Vec<vk::ImageView>,
    layers: u32,
    allocation: Option<Allocation>,
    format: vk::Format,
    width: u32,
    height: u32,
    mip_levels: u32,
    usage: vk::ImageUsageFlags,
    name: String,
}

impl Image {
    /// Create the image, its memory and a 2D view. Initial layout is `UNDEFINED`.
    pub fn create(ctx: &Context, desc: &ImageDesc<'_>) -> VkResult<Self> {
        if desc.width == 0 || desc.height == 0 || desc.mip_levels == 0 || desc.layers == 0 {
            return Err(VkError::InvalidArgument(format!(
                "image '{}' has zero extent, mip or layer count",
                desc.name
            )));
        }
        if desc.mip_levels > full_mip_count(desc.width, desc.height) {
            return Err(VkError::InvalidArgument(format!(
                "image '{}': {} mip levels exceed the full chain",
                desc.name, desc.mip_levels
            )));
        }
        let device = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(desc.mip_levels)
            .array_layers(desc.layers)
            .samples(desc.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed on every error path below.
        let raw = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        // SAFETY: `raw` is a live image of this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = ctx
            .allocator()
            .as_mut()
            .expect("allocator alive while context lives")
            .allocate(&AllocationCreateDesc {
                name: desc.name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: unused image.
                unsafe { device.destroy_image(raw, None) };
                return Err(e.into());
            }
        };
        // SAFETY: the allocation satisfies the image's requirements.
        let bound =
            unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        let view_usages = vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::INPUT_ATTACHMENT
            | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT;
        let wants_view = desc.usage.intersects(view_usages);
        let view = bound.and_then(|()| {
            if !wants_view {
                // Views of transfer-only images are invalid (VUID-VkImageViewCreateInfo-image-04441).
                return Ok(vk::ImageView::null());
            }
            let main = if desc.array {
                vk::ImageViewType::TYPE_2D_ARRAY
            } else {
                vk::ImageViewType::TYPE_2D
            };
            create_view(ctx, raw, desc, main, 0, desc.layers)
        });
        let attachment =
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        let mut layer_views = Vec::new();
        let view = view.and_then(|v| {
            if desc.array && desc.usage.intersects(attachment) {
                for layer in 0..desc.layers {
                    match create_view(ctx, raw, desc, vk::ImageViewType::TYPE_2D, layer, 1) {
                        Ok(l) => layer_views.push(l),
                        Err(e) => {
                            destroy_views(ctx, v, &layer_views);
                            return Err(e);
                        }
                    }
                }
            }
            Ok(v)
        });
        let view = match view {
            Ok(v) => v,
            Err(result) => {
                // SAFETY: no view exists and the image was never used.
                unsafe { device.destroy_image(raw, None) };
                let _ = ctx.allocator().as_mut().map(|a| a.free(allocation));
                return Err(VkError::Vulkan {
                    call: "vkBindImageMemory/vkCreateImageView",
                    result,
                });
            }
        };
        ctx.set_object_name(raw, desc.name);
        ctx.track_created();
        Ok(Self {
            raw,
            view,
            layer_views,
            layers: desc.layers,
            allocation: Some(allocation),
            format: desc.format,
            width: desc.width,
            height: desc.height,
            mip_levels: desc.mip_levels,
            usage: desc.usage,
            name: desc.name.to_owned(),
        })
    }

    /// Destroy view, image and memory. The GPU must no longer use it.
    pub fn destroy(mut self, ctx: &Context) {
        // SAFETY: the caller guarantees no pending GPU work references the image or its view.
        destroy_views(ctx, self.view, &self.layer_views);
        // SAFETY: as above; the views are gone.
        unsafe { ctx.device().destroy_image(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Some(alloc) = ctx.allocator().as_mut() {
                if let Err(e) = alloc.free(a) {
                    tracing::error!(name = %self.name, "freeing image memory failed: {e}");
                }
            }
        }
        ctx.track_destroyed();
    }

    /// Raw image handle.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    /// View over all mip levels and layers (2D, or 2D array for a layered image); null for
    /// images whose usage allows no view (transfer only).
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// The 2D view of one layer of a layered attachment (to render into it).
    pub fn layer_view(&self, layer: u32) -> Option<vk::ImageView> {
        self.layer_views.get(layer as usize).copied()
    }

    /// Number of array layers.
    pub fn layers(&self) -> u32 {
        self.layers
    }

    /// Format.
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// Width of mip 0.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of mip 0.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Number of mip levels.
    pub fn mip_levels(&self) -> u32 {
        self.mip_levels
    }

    /// Usage flags.
    pub fn usage(&self) -> vk::ImageUsageFlags {
        self.usage
    }

    /// Debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Aspect of the image's format.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        format_aspect(self.format)
    }

    /// Checks that mip `mip_level` exists and that the image has `usage` (for a copy to or
    /// from it), and returns the mip's width, height and bytes per texel.
    pub(crate) fn copy_extent(
        &self,
        mip_level: u32,
        usage: vk::ImageUsageFlags,
    ) -> VkResult<(u32, u32, u64)> {
        if mip_level >= self.mip_levels {
            return Err(VkError::InvalidArgument(format!(
                "image '{}' has no mip {mip_level}",
                self.name
            )));
        }
        if !self.usage.contains(usage) {
            return Err(VkError::InvalidArgument(format!(
                "image '{}' lacks {usage:?} usage",
                self.name
            )));
        }
        let texel =
            format_texel_size(self.format).ok_or(VkError::UnsupportedFormat(self.format))? as u64;
        let (w, h) = self.mip_extent(mip_level);
        Ok((w, h, texel))
    }

    /// Extent of one mip level.
    pub fn mip_extent(&self, level: u32) -> (u32, u32) {
        ((self.width >> level).max(1), (self.height >> level).max(1))
    }

    /// Subresource range of all mips.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.aspect(),
            base_mip_level: 0,
            level_count: self.mip_levels,
            base_array_layer: 0,
            layer_count: self.layers,
        }
    }
}

/// A view of `count` layers from `first` over every mip.
fn create_view(
    ctx: &Context,
    image: vk::Image,
    desc: &ImageDesc<'_>,
    view_type: vk::ImageViewType,
    first: u32,
    count: u32,
) -> Result<vk::ImageView, vk::Result> {
    let view_info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(view_type)
        .format(desc.format)
        .subresource_range(vk::ImageSubresourceRange {
            aspect_mask: format_aspect(desc.format),
            base_mip_level: 0,
            level_count: desc.mip_levels,
            base_array_layer: first,
            layer_count: count,
        });
    // SAFETY: the image is bound to memory and the view matches its format and ranges.
    unsafe { ctx.device().create_image_view(&view_info, None) }
}

fn destroy_views(ctx: &Context, view: vk::ImageView, layer_views: &[vk::ImageView]) {
    // SAFETY: the caller guarantees no pending GPU work uses the views.
    unsafe {
        if view != vk::ImageView::null() {
            ctx.device().destroy_image_view(view, None);
        }
        for v in layer_views {
            ctx.device().destroy_image_view(*v, None);
        }
    }
}

/// Texel filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// Nearest texel.
    Nearest,
    /// Bilinear.
    #[default]
    Linear,
}

/// Mipmap selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MipmapMode {
    /// Nearest mip.
    Nearest,
    /// Blend between mips.
    #[default]
    Linear,
}

/// Address (wrap) mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum AddressMode {
    /// Repeat.
    #[default]
    Repeat,
    /// Mirrored repeat.
    MirroredRepeat,
    /// Clamp to edge.
    ClampToEdge,
    /// Clamp to an opaque-black border.
    ClampToBorder,
}

/// Plain description of a sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplerDesc {
    /// Magnification filter.
    pub mag_filter: Filter,
    /// Minification filter.
    pub min_filter: Filter,
    /// Mipmap mode.
    pub mipmap_mode: MipmapMode,
    /// U address mode.
    pub address_u: AddressMode,
    /// V address mode.
    pub address_v: AddressMode,
    /// W address mode.
    pub address_w: AddressMode,
    /// Anisotropy (clamped to the device limit; ignored if the feature is off).
    pub max_anisotropy: Option<f32>,
    /// Maximum LOD (`None`: all mips).
    pub max_lod: Option<f32>,
    /// Depth comparison (shadow samplers: `texture()` returns the filtered comparison result).
    pub compare: Option<vk::CompareOp>,
}

impl Default for SamplerDesc {
    fn default() -> Self {
        Self {
            mag_filter: Filter::Linear,
            min_filter: Filter::Linear,
            mipmap_mode: MipmapMode::Linear,
            address_u: AddressMode::Repeat,
            address_v: AddressMode::Repeat,
            address_w: AddressMode::Repeat,
            max_anisotropy: None,
            max_lod: None,
            compare: None,
        }
    }
}

fn vk_filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

fn vk_address(a: AddressMode) -> vk::SamplerAddressMode {
    match a {
        AddressMode::Repeat => vk::SamplerAddressMode::REPEAT,
        AddressMode::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        AddressMode::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        AddressMode::ClampToBorder => vk::SamplerAddressMode::CLAMP_TO_BORDER,
    }
}

/// A `VkSampler`.
#[derive(Debug)]
pub struct Sampler {
    raw: vk::Sampler,
    desc: SamplerDesc,
}

impl Sampler {
    /// Create a sampler from a plain description.
    pub fn create(ctx: &Context, desc: &SamplerDesc) -> VkResult<Self> {
        let aniso = desc
            .max_anisotropy
            .filter(|a| *a > 1.0 && ctx.enabled_features().sampler_anisotropy);
        let limit = {
            // SAFETY: query on the context's live physical device.
            let props = unsafe {
                ctx.instance()
                    .get_physical_device_properties(ctx.physical_device())
            };
            props.limits.max_sampler_anisotropy
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk_filter(desc.mag_filter))
            .min_filter(vk_filter(desc.min_filter))
            .mipmap_mode(match desc.mipmap_mode {
                MipmapMode::Nearest => vk::SamplerMipmapMode::NEAREST,
                MipmapMode::Linear => vk::SamplerMipmapMode::LINEAR,
            })
            .address_mode_u(vk_address(desc.address_u))
            .address_mode_v(vk_address(desc.address_v))
            .address_mode_w(vk_address(desc.address_w))
            .anisotropy_enable(aniso.is_some())
            .max_anisotropy(aniso.map(|a| a.min(limit)).unwrap_or(1.0))
            .min_lod(0.0)
            .max_lod(desc.max_lod.unwrap_or(vk::LOD_CLAMP_NONE))
            .compare_enable(desc.compare.is_some())
            .compare_op(desc.compare.unwrap_or(vk::CompareOp::ALWAYS))
            .border_color(vk::BorderColor::FLOAT_OPAQUE_BLACK);
        // SAFETY: valid create info; anisotropy only when the feature is enabled.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.track_created();
        Ok(Self { raw, desc: *desc })
    }

    /// Raw handle.
    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }

    /// The description it was made from.
    pub fn desc(&self) -> &SamplerDesc {
        &self.desc
    }

    /// Destroy the sampler.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller guarantees the GPU no longer uses it.
        unsafe { ctx.device().destroy_sampler(self.raw, None) };
        ctx.track_destroyed();
    }
}
