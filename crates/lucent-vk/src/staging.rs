//! [`StagingUploader`]: batches many small buffer writes and image uploads into few submissions.

use std::collections::BTreeMap;

use ash::vk;

use crate::context::Context;
use crate::error::{VkError, VkResult};
use crate::memory::{Buffer, BufferDesc, Image, MemLocation};
use crate::sync::{cmd_image_transitions, cmd_memory_barrier, Access, ImageTransition};

/// Counters of what an uploader did (cumulative until [`StagingUploader::reset_stats`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UploadStats {
    /// Calls of `write*` / `write_image`.
    pub writes: u64,
    /// Bytes copied through the staging buffer.
    pub bytes: u64,
    /// `VkBufferCopy` regions recorded (after merging contiguous writes).
    pub buffer_regions: u64,
    /// `vkCmdCopyBuffer` commands recorded.
    pub copy_commands: u64,
    /// `VkBufferImageCopy` regions recorded.
    pub image_regions: u64,
    /// Queue submissions (each waits on a fence).
    pub submissions: u64,
}

#[derive(Debug, Clone, Copy)]
struct PendingBufferCopy {
    dst: vk::Buffer,
    src_offset: u64,
    dst_offset: u64,
    size: u64,
}

#[derive(Debug, Clone, Copy)]
struct PendingImageCopy {
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    mip: u32,
    region: vk::BufferImageCopy,
    /// First chunk of this (image, mip) upload: previous contents are discarded.
    discard: bool,
    final_layout: vk::ImageLayout,
}

/// Batches copies into a persistent host-visible staging buffer and flushes them in one
/// submission per staging-buffer fill.
///
/// Destination buffers must have `TRANSFER_DST` usage and images `TRANSFER_DST` usage; they must
/// stay alive until the next [`StagingUploader::flush`] returns. When pending data reaches the
/// staging capacity the uploader flushes by itself, so arbitrarily large uploads work in chunks.
/// Writes to overlapping destination ranges of a buffer keep their order (last write wins).
pub struct StagingUploader {
    staging: Buffer,
    capacity: u64,
    cursor: u64,
    buffers: Vec<PendingBufferCopy>,
    images: Vec<PendingImageCopy>,
    stats: UploadStats,
}

impl StagingUploader {
    /// Default staging capacity: 32 MiB.
    pub const DEFAULT_CAPACITY: u64 = 32 << 20;

    /// Create an uploader with a staging buffer of `capacity` bytes.
    pub fn new(ctx: &Context, capacity: u64) -> VkResult<Self> {
        let staging = Buffer::create(
            ctx,
            &BufferDesc::new(
                "staging",
                capacity,
                vk::BufferUsageFlags::TRANSFER_SRC,
                MemLocation::CpuToGpu,
            ),
        )?;
        Ok(Self {
            staging,
            capacity,
            cursor: 0,
            buffers: Vec::new(),
            images: Vec::new(),
            stats: UploadStats::default(),
        })
    }

    /// Staging capacity in bytes.
    pub fn capacity(&self) -> u64 {
        self.capacity
    }

    /// Bytes waiting for the next flush.
    pub fn pending_bytes(&self) -> u64 {
        self.cursor
    }

    /// Statistics so far.
    pub fn stats(&self) -> UploadStats {
        self.stats
    }

    /// Zero the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = UploadStats::default();
    }

    fn stage(&mut self, bytes: &[u8]) -> VkResult<u64> {
        let at = self.cursor;
        self.staging.write_bytes(at, bytes)?;
        self.cursor += bytes.len() as u64;
        self.stats.bytes += bytes.len() as u64;
        Ok(at)
    }

    /// Queue a write of `bytes` into `dst` at `dst_offset`.
    pub fn write(
        &mut self,
        ctx: &Context,
        dst: &Buffer,
        dst_offset: u64,
        bytes: &[u8],
    ) -> VkResult<()> {
        let end = dst_offset.saturating_add(bytes.len() as u64);
        if end > dst.size() {
            return Err(VkError::OutOfBounds {
                name: dst.name().to_owned(),
                offset: dst_offset,
                end,
                size: dst.size(),
            });
        }
        if !dst.usage().contains(vk::BufferUsageFlags::TRANSFER_DST) {
            return Err(VkError::InvalidArgument(format!(
                "buffer '{}' lacks TRANSFER_DST usage",
                dst.name()
            )));
        }
        self.stats.writes += 1;
        let mut done = 0usize;
        while done < bytes.len() {
            if self.cursor >= self.capacity {
                self.flush(ctx)?;
            }
            let room = (self.capacity - self.cursor) as usize;
            let n = room.min(bytes.len() - done);
            let src_offset = self.stage(&bytes[done..done + n])?;
            let dst_at = dst_offset + done as u64;
            match self.buffers.last_mut() {
                Some(last)
                    if last.dst == dst.raw()
                        && last.src_offset + last.size == src_offset
                        && last.dst_offset + last.size == dst_at =>
                {
                    last.size += n as u64;
                }
                _ => self.buffers.push(PendingBufferCopy {
                    dst: dst.raw(),
                    src_offset,
                    dst_offset: dst_at,
                    size: n as u64,
                }),
            }
            done += n;
        }
        Ok(())
    }

    /// Queue a write of plain-old-data values.
    pub fn write_pod<T: bytemuck::Pod>(
        &mut self,
        ctx: &Context,
        dst: &Buffer,
        dst_offset: u64,
        data: &[T],
    ) -> VkResult<()> {
        self.write(ctx, dst, dst_offset, bytemuck::cast_slice(data))
    }

    /// Queue an upload of tightly packed texels into one mip level of `image`; after the flush
    /// the mip is in `final_layout`. Previous contents of that mip are discarded.
    pub fn write_image(
        &mut self,
        ctx: &Context,
        image: &Image,
        mip_level: u32,
        bytes: &[u8],
        final_layout: vk::ImageLayout,
    ) -> VkResult<()> {
        let (w, h, texel) = image.copy_extent(mip_level, vk::ImageUsageFlags::TRANSFER_DST)?;
        let row_bytes = w as u64 * texel;
        if bytes.len() as u64 != row_bytes * h as u64 {
            return Err(VkError::InvalidArgument(format!(
                "image '{}' mip {mip_level} ({w}x{h}, {texel} B/texel) needs {} bytes, got {}",
                image.name(),
                row_bytes * h as u64,
                bytes.len()
            )));
        }
        // Buffer offsets of image copies must be multiples of the texel size and of 4.
        let align = lcm(texel, 4);
        if align > self.capacity || row_bytes + align > self.capacity {
            return Err(VkError::InvalidArgument(format!(
                "staging capacity {} is smaller than one row ({row_bytes} B) of image '{}'",
                self.capacity,
                image.name()
            )));
        }
        self.stats.writes += 1;
        let mut row = 0u32;
        while row < h {
            let aligned = self.cursor.div_ceil(align) * align;
            let room = self.capacity.saturating_sub(aligned);
            if room < row_bytes {
                self.flush(ctx)?;
                continue;
            }
            let rows = ((room / row_bytes) as u32).min(h - row);
            self.cursor = aligned;
            let start = (row as u64 * row_bytes) as usize;
            let end = ((row + rows) as u64 * row_bytes) as usize;
            let src_offset = self.stage(&bytes[start..end])?;
            self.images.push(PendingImageCopy {
                image: image.raw(),
                aspect: image.aspect(),
                mip: mip_level,
                region: vk::BufferImageCopy {
                    buffer_offset: src_offset,
                    buffer_row_length: 0,
                    buffer_image_height: 0,
                    image_subresource: vk::ImageSubresourceLayers {
                        aspect_mask: image.aspect(),
                        mip_level,
                        base_array_layer: 0,
                        layer_count: 1,
                    },
                    image_offset: vk::Offset3D {
                        x: 0,
                        y: row as i32,
                        z: 0,
                    },
                    image_extent: vk::Extent3D {
                        width: w,
                        height: rows,
                        depth: 1,
                    },
                },
                discard: row == 0,
                final_layout,
            });
            row += rows;
        }
        Ok(())
    }

    /// Record every pending copy and submit them; waits for completion. Afterwards all written
    /// data is visible to any later GPU command.
    pub fn flush(&mut self, ctx: &Context) -> VkResult<()> {
        if self.buffers.is_empty() && self.images.is_empty() {
            // Nothing to copy: no submission, no wait.
            self.cursor = 0;
            return Ok(());
        }
        self.flush_then(ctx, |_| ())
    }

    /// As [`StagingUploader::flush`], with the commands `after` records in the same
    /// submission, after the copies and a barrier that makes them visible: one submission
    /// and one wait instead of two (the wait dominates small syncs on a real GPU).
    pub fn flush_then<R>(
        &mut self,
        ctx: &Context,
        after: impl FnOnce(vk::CommandBuffer) -> R,
    ) -> VkResult<R> {
        if self.buffers.is_empty() && self.images.is_empty() {
            self.cursor = 0;
            return ctx.submit_and_wait(after);
        }
        let plan = plan_buffer_copies(&self.buffers);
        let image_groups = group_images(&self.images);
        let staging = self.staging.raw();
        let mut regions = 0u64;
        let mut commands = 0u64;
        let mut image_regions = 0u64;
        let out = ctx.submit_and_wait(|cmd| {
            let d = ctx.device();
            for (i, batch) in plan.iter().enumerate() {
                if i > 0 {
                    // Overlapping rewrite of an earlier region: order the copies.
                    cmd_memory_barrier(ctx, cmd, Access::TRANSFER_WRITE, Access::TRANSFER_WRITE);
                }
                for (dst, list) in batch {
                    // SAFETY: `cmd` is recording; the staging and destination buffers are live
                    // (caller contract) and every region lies inside both (checked at write).
                    unsafe { d.cmd_copy_buffer(cmd, staging, *dst, list) };
                    regions += list.len() as u64;
                    commands += 1;
                }
            }
            if !image_groups.is_empty() {
                let to_dst: Vec<ImageTransition> = image_groups
                    .iter()
                    .map(|g| ImageTransition {
                        image: g.image,
                        range: g.range(),
                        old_layout: if g.discard {
                            vk::ImageLayout::UNDEFINED
                        } else {
                            g.final_layout
                        },
                        new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        src: if g.discard { Access::NONE } else { Access::ALL },
                        dst: Access::TRANSFER_WRITE,
                    })
                    .collect();
                cmd_image_transitions(ctx, cmd, &to_dst);
                for g in &image_groups {
                    // SAFETY: the image is live and in TRANSFER_DST_OPTIMAL; regions were
                    // validated against its extent when queued.
                    unsafe {
                        d.cmd_copy_buffer_to_image(
                            cmd,
                            staging,
                            g.image,
                            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                            &g.regions,
                        )
                    };
                    image_regions += g.regions.len() as u64;
                }
                let to_final: Vec<ImageTransition> = image_groups
                    .iter()
                    .map(|g| ImageTransition {
                        image: g.image,
                        range: g.range(),
                        old_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        new_layout: g.final_layout,
                        src: Access::TRANSFER_WRITE,
                        dst: Access::ALL,
                    })
                    .collect();
                cmd_image_transitions(ctx, cmd, &to_final);
            }
            cmd_memory_barrier(ctx, cmd, Access::TRANSFER_WRITE, Access::ALL);
            after(cmd)
        })?;
        self.stats.buffer_regions += regions;
        self.stats.copy_commands += commands;
        self.stats.image_regions += image_regions;
        self.stats.submissions += 1;
        self.buffers.clear();
        self.images.clear();
        self.cursor = 0;
        Ok(out)
    }

    /// Drop every pending copy without submitting it: after a failure, a queued write may name
    /// a destination that was destroyed on the error path, so it must never be recorded.
    pub fn discard_pending(&mut self) {
        self.buffers.clear();
        self.images.clear();
        self.cursor = 0;
    }

    /// Flush what is pending, then destroy the staging buffer.
    pub fn finish(mut self, ctx: &Context) -> VkResult<UploadStats> {
        let r = self.flush(ctx);
        let stats = self.stats;
        self.destroy(ctx);
        r.map(|()| stats)
    }

    /// Destroy the staging buffer, dropping anything not flushed.
    pub fn destroy(self, ctx: &Context) {
        if !self.buffers.is_empty() || !self.images.is_empty() {
            tracing::warn!("StagingUploader destroyed with unflushed copies");
        }
        self.staging.destroy(ctx);
    }
}

fn lcm(a: u64, b: u64) -> u64 {
    fn gcd(a: u64, b: u64) -> u64 {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    a / gcd(a, b) * b
}

/// Split pending copies into ordered batches; inside a batch, destination ranges of one buffer
/// never overlap, so one `vkCmdCopyBuffer` per destination buffer is valid. Contiguous regions
/// are merged.
type Batch = Vec<(vk::Buffer, Vec<vk::BufferCopy>)>;

fn plan_buffer_copies(pending: &[PendingBufferCopy]) -> Vec<Batch> {
    // Per destination buffer, the batch index each region goes to, respecting write order.
    let mut per_dst: BTreeMap<u64, Vec<BTreeMap<u64, u64>>> = BTreeMap::new();
    let mut assigned: Vec<(usize, PendingBufferCopy)> = Vec::with_capacity(pending.len());
    let mut last_batch_of_dst: BTreeMap<u64, usize> = BTreeMap::new();
    for p in pending {
        use ash::vk::Handle;
        let key = p.dst.as_raw();
        let batches = per_dst.entry(key).or_default();
        // A write must come after every earlier write it overlaps: use the batch after the last
        // batch holding an overlap, but never an earlier batch than needed.
        let mut batch = 0usize;
        for (i, intervals) in batches.iter().enumerate().rev() {
            let end = p.dst_offset + p.size;
            let overlaps = intervals
                .range(..end)
                .next_back()
                .is_some_and(|(_, e)| *e > p.dst_offset);
            if overlaps {
                batch = i + 1;
                break;
            }
        }
        if batch == batches.len() {
            batches.push(BTreeMap::new());
        }
        batches[batch].insert(p.dst_offset, p.dst_offset + p.size);
        let lb = last_batch_of_dst.entry(key).or_insert(0);
        *lb = (*lb).max(batch);
        assigned.push((batch, *p));
    }
    let n_batches = last_batch_of_dst.values().map(|b| b + 1).max().unwrap_or(0);
    let mut out: Vec<Batch> = (0..n_batches).map(|_| Vec::new()).collect();
    for (b, batch) in out.iter_mut().enumerate() {
        let mut by_dst: BTreeMap<u64, (vk::Buffer, Vec<vk::BufferCopy>)> = BTreeMap::new();
        for (_, p) in assigned.iter().filter(|(ab, _)| *ab == b) {
            use ash::vk::Handle;
            let entry = by_dst
                .entry(p.dst.as_raw())
                .or_insert_with(|| (p.dst, Vec::new()));
            entry.1.push(vk::BufferCopy {
                src_offset: p.src_offset,
                dst_offset: p.dst_offset,
                size: p.size,
            });
        }
        for (_, (dst, mut list)) in by_dst {
            list.sort_by_key(|r| r.dst_offset);
            let mut merged: Vec<vk::BufferCopy> = Vec::with_capacity(list.len());
            for r in list {
                match merged.last_mut() {
                    Some(m)
                        if m.dst_offset + m.size == r.dst_offset
                            && m.src_offset + m.size == r.src_offset =>
                    {
                        m.size += r.size
                    }
                    _ => merged.push(r),
                }
            }
            batch.push((dst, merged));
        }
    }
    out
}

struct ImageGroup {
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    mip: u32,
    discard: bool,
    final_layout: vk::ImageLayout,
    regions: Vec<vk::BufferImageCopy>,
}

impl ImageGroup {
    fn range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.aspect,
            base_mip_level: self.mip,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        }
    }
}

fn group_images(pending: &[PendingImageCopy]) -> Vec<ImageGroup> {
    let mut groups: Vec<ImageGroup> = Vec::new();
    for p in pending {
        match groups
            .iter_mut()
            .find(|g| g.image == p.image && g.mip == p.mip)
        {
            Some(g) => {
                g.discard |= p.discard;
                g.final_layout = p.final_layout;
                g.regions.push(p.region);
            }
            None => groups.push(ImageGroup {
                image: p.image,
                aspect: p.aspect,
                mip: p.mip,
                discard: p.discard,
                final_layout: p.final_layout,
                regions: vec![p.region],
            }),
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use ash::vk::Handle;

    fn p(dst: u64, src: u64, off: u64, size: u64) -> PendingBufferCopy {
        PendingBufferCopy {
            dst: vk::Buffer::from_raw(dst),
            src_offset: src,
            dst_offset: off,
            size,
        }
    }

    #[test]
    fn merges_contiguous_and_groups_by_destination() {
        let plan = plan_buffer_copies(&[
            p(1, 0, 100, 10),
            p(2, 10, 0, 4),
            p(1, 14, 0, 8),
            p(1, 22, 8, 8),
            p(1, 30, 110, 5),
        ]);
        assert_eq!(plan.len(), 1);
        let b = &plan[0];
        assert_eq!(b.len(), 2);
        let one = &b.iter().find(|(d, _)| d.as_raw() == 1).unwrap().1;
        // [0,8)+[8,16) merge (src 14..22, 22..30), [100,110) is not src-contiguous with [110,115).
        assert_eq!(one.len(), 3);
        assert_eq!(one[0].size, 16);
    }

    #[test]
    fn overlapping_writes_go_to_later_batches() {
        let plan = plan_buffer_copies(&[p(1, 0, 0, 16), p(1, 16, 8, 4), p(1, 20, 32, 4)]);
        assert_eq!(plan.len(), 2);
        assert_eq!(plan[0][0].1.len(), 2);
        assert_eq!(plan[1][0].1[0].dst_offset, 8);
    }
}
