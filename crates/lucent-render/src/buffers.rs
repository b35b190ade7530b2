//! Small helpers for the device-local buffers the scene mirror owns.

use lucent_vk::{vk, Buffer, BufferDesc, Context, MemLocation, StagingUploader};

use crate::error::Result;

/// Fewest spare entries a growing array gets (small scenes grow by a few entries per copy).
const GROWTH_HEADROOM_MIN: usize = 64;

/// The capacity an array growing to `len` entries gets.
fn grown(len: usize) -> usize {
    len + (len / 8).max(GROWTH_HEADROOM_MIN)
}

/// Usage of every SSBO-like array of the mirror: storage buffer with a device address,
/// written through staging, readable back (validator), and AS build input when ray tracing
/// is on (the flag is invalid without the extension).
pub(crate) fn array_usage(ctx: &Context) -> vk::BufferUsageFlags {
    let mut usage = vk::BufferUsageFlags::STORAGE_BUFFER
        | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
        | vk::BufferUsageFlags::TRANSFER_DST
        | vk::BufferUsageFlags::TRANSFER_SRC;
    if ctx.ray_tracing() {
        usage |= vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR;
    }
    usage
}

/// A device-local buffer of `size` bytes (at least 16, so empty arrays still have an address).
pub(crate) fn create(
    ctx: &Context,
    name: &str,
    size: u64,
    usage: vk::BufferUsageFlags,
) -> Result<Buffer> {
    Ok(Buffer::create(
        ctx,
        &BufferDesc::new(name, size.max(16), usage, MemLocation::GpuOnly).with_alignment(16),
    )?)
}

/// A device-local array of `T` that is re-created only when it must grow (or shrinks a lot),
/// so surgical writes can keep using it across edits.
pub(crate) struct GpuArray {
    name: &'static str,
    buffer: Buffer,
    stride: u64,
    capacity: usize,
    len: usize,
}

impl GpuArray {
    /// An array sized for `len` entries of `stride` bytes.
    pub(crate) fn new(ctx: &Context, name: &'static str, stride: u64, len: usize) -> Result<Self> {
        let capacity = len.max(1);
        let buffer = create(ctx, name, stride * capacity as u64, array_usage(ctx))?;
        Ok(Self {
            name,
            buffer,
            stride,
            capacity,
            len,
        })
    }

    /// Adopt a new length. Returns true when the buffer was re-created (its address changed and
    /// its contents are gone).
    pub(crate) fn resize(&mut self, ctx: &Context, len: usize) -> Result<bool> {
        let shrink = self.capacity > 4 * grown(len);
        if len <= self.capacity && !shrink {
            self.len = len;
            return Ok(false);
        }
        // Growth leaves headroom, so that appending edits (duplicate) after the first one
        // keep the buffer and write only their new entries.
        let capacity = if len > self.capacity {
            grown(len)
        } else {
            len.max(1)
        };
        let buffer = create(
            ctx,
            self.name,
            self.stride * capacity as u64,
            array_usage(ctx),
        )?;
        // The GPU is idle here: every submission of the mirror waits for its fence.
        std::mem::replace(&mut self.buffer, buffer).destroy(ctx);
        self.capacity = capacity;
        self.len = len;
        Ok(true)
    }

    /// Queue entries starting at `first`.
    pub(crate) fn write<T: bytemuck::Pod>(
        &self,
        ctx: &Context,
        up: &mut StagingUploader,
        first: usize,
        data: &[T],
    ) -> Result<u64> {
        debug_assert_eq!(std::mem::size_of::<T>() as u64, self.stride);
        if data.is_empty() {
            return Ok(0);
        }
        up.write_pod(ctx, &self.buffer, first as u64 * self.stride, data)?;
        Ok(std::mem::size_of_val(data) as u64)
    }

    pub(crate) fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }

    pub(crate) fn address(&self) -> u64 {
        self.buffer.device_address().unwrap_or(0)
    }

    /// Read `len` entries back from the GPU.
    pub(crate) fn read<T: bytemuck::Pod>(&self, ctx: &Context) -> Result<Vec<T>> {
        if self.len == 0 {
            return Ok(Vec::new());
        }
        let bytes = ctx.read_buffer(&self.buffer, 0, self.len as u64 * self.stride)?;
        Ok(bytes
            .chunks_exact(self.stride as usize)
            .map(bytemuck::pod_read_unaligned)
            .collect())
    }

    pub(crate) fn destroy(self, ctx: &Context) {
        self.buffer.destroy(ctx);
    }
}
