//! Copying buffer and image contents back to the host (for output and tests).

use ash::vk;

use crate::context::Context;
use crate::error::{VkError, VkResult};
use crate::memory::{Buffer, BufferDesc, Image, MemLocation};
use crate::sync::{
    cmd_buffer_barrier, cmd_image_transitions, cmd_memory_barrier, Access, ImageTransition,
};

impl Context {
    /// Copy `size` bytes at `offset` of `buffer` (which needs `TRANSFER_SRC` usage) into a
    /// temporary host buffer, wait, and return them. Prior GPU writes in earlier submissions are
    /// made visible by a barrier.
    pub fn read_buffer(&self, buffer: &Buffer, offset: u64, size: u64) -> VkResult<Vec<u8>> {
        let end = offset.saturating_add(size);
        if end > buffer.size() {
            return Err(VkError::OutOfBounds {
                name: buffer.name().to_owned(),
                offset,
                end,
                size: buffer.size(),
            });
        }
        if size == 0 {
            return Ok(Vec::new());
        }
        if !buffer.usage().contains(vk::BufferUsageFlags::TRANSFER_SRC) {
            return Err(VkError::InvalidArgument(format!(
                "buffer '{}' lacks TRANSFER_SRC usage",
                buffer.name()
            )));
        }
        self.read_through_host("readback", size, |cmd, host| {
            cmd_memory_barrier(self, cmd, Access::ALL, Access::TRANSFER_READ);
            let region = [vk::BufferCopy {
                src_offset: offset,
                dst_offset: 0,
                size,
            }];
            // SAFETY: `cmd` is recording; both buffers are live and the range was checked.
            unsafe {
                self.device()
                    .cmd_copy_buffer(cmd, buffer.raw(), host.raw(), &region)
            };
        })
    }

    /// Read one mip level of `image` (tightly packed rows). The image must have `TRANSFER_SRC`
    /// usage and currently be in `layout`; it is returned to `layout` afterwards.
    pub fn read_image_raw(
        &self,
        image: &Image,
        mip_level: u32,
        layout: vk::ImageLayout,
    ) -> VkResult<Vec<u8>> {
        let (w, h, texel) = image.copy_extent(mip_level, vk::ImageUsageFlags::TRANSFER_SRC)?;
        let size = w as u64 * h as u64 * texel;
        let range = vk::ImageSubresourceRange {
            aspect_mask: image.aspect(),
            base_mip_level: mip_level,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        self.read_through_host("image readback", size, |cmd, host| {
            let src = ImageTransition {
                image: image.raw(),
                range,
                old_layout: layout,
                new_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src: Access::ALL,
                dst: Access::TRANSFER_READ,
            };
            cmd_image_transitions(self, cmd, &[src]);
            let region = [vk::BufferImageCopy {
                buffer_offset: 0,
                buffer_row_length: 0,
                buffer_image_height: 0,
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: image.aspect(),
                    mip_level,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_offset: vk::Offset3D::default(),
                image_extent: vk::Extent3D {
                    width: w,
                    height: h,
                    depth: 1,
                },
            }];
            // SAFETY: `cmd` is recording; the image is in TRANSFER_SRC_OPTIMAL and the host
            // buffer holds exactly one tightly packed copy of the mip.
            unsafe {
                self.device().cmd_copy_image_to_buffer(
                    cmd,
                    image.raw(),
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    host.raw(),
                    &region,
                )
            };
            if layout != vk::ImageLayout::UNDEFINED
                && layout != vk::ImageLayout::TRANSFER_SRC_OPTIMAL
            {
                let back = ImageTransition {
                    image: image.raw(),
                    range,
                    old_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    new_layout: layout,
                    src: Access::TRANSFER_READ,
                    dst: Access::ALL,
                };
                cmd_image_transitions(self, cmd, &[back]);
            }
        })
    }

    /// Records `copy` (GPU → `host`) into one submission, makes the writes visible to the
    /// host, waits, and returns the `size` bytes of a temporary host buffer.
    fn read_through_host(
        &self,
        name: &str,
        size: u64,
        copy: impl FnOnce(vk::CommandBuffer, &Buffer),
    ) -> VkResult<Vec<u8>> {
        let host = Buffer::create(
            self,
            &BufferDesc::new(
                name,
                size,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemLocation::GpuToCpu,
            ),
        )?;
        let r = self.submit_and_wait(|cmd| {
            copy(cmd, &host);
            cmd_buffer_barrier(
                self,
                cmd,
                host.raw(),
                0,
                vk::WHOLE_SIZE,
                Access::TRANSFER_WRITE,
                Access::HOST_READ,
            );
        });
        let out = r.and_then(|()| host.read_bytes(0, size));
        host.destroy(self);
        out
    }

    /// Read mip 0 of an RGBA8 (UNORM/SRGB) or BGRA8 image as RGBA8 bytes.
    pub fn read_image_rgba8(&self, image: &Image, layout: vk::ImageLayout) -> VkResult<Vec<u8>> {
        let mut raw = match image.format() {
            vk::Format::R8G8B8A8_UNORM
            | vk::Format::R8G8B8A8_SRGB
            | vk::Format::B8G8R8A8_UNORM
            | vk::Format::B8G8R8A8_SRGB => self.read_image_raw(image, 0, layout)?,
            other => return Err(VkError::UnsupportedFormat(other)),
        };
        if matches!(
            image.format(),
            vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
        ) {
            for px in raw.chunks_exact_mut(4) {
                px.swap(0, 2);
            }
        }
        Ok(raw)
    }
}
