//! The display pass's per-frame copies (GPU to GPU): the renderer's radiance blitted into
//! the display image, its id AOV copied into the display's id image.

use lucent_vk::{cmd_image_transitions, vk, Access, Context, Image, ImageTransition};

use crate::display::{AFTER_ALL, FRAGMENT_READ};

/// Blit `src` into `dst` (same size: a format conversion), `dst` left ready for sampling and
/// `src` back in its layout.
pub(crate) fn record_blit(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: &Image,
    layout: vk::ImageLayout,
    dst: &Image,
) {
    let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
    let mut before = vec![ImageTransition::whole(
        dst,
        vk::ImageLayout::UNDEFINED,
        dst_layout,
        AFTER_ALL,
        Access::TRANSFER_WRITE,
    )];
    before.push(ImageTransition::whole(
        src,
        layout,
        src_layout,
        Access::ALL,
        Access::TRANSFER_READ,
    ));
    cmd_image_transitions(ctx, cmd, &before);
    let full = |i: &Image| {
        [
            vk::Offset3D::default(),
            vk::Offset3D {
                x: i.width() as i32,
                y: i.height() as i32,
                z: 1,
            },
        ]
    };
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let region = vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets(full(src))
        .dst_subresource(layers)
        .dst_offsets(full(dst));
    // SAFETY: `cmd` is recording; both images are live, colour, single-mip, in the layouts
    // the transitions above put them in; float formats blit on every Vulkan device.
    unsafe {
        ctx.device().cmd_blit_image(
            cmd,
            src.raw(),
            src_layout,
            dst.raw(),
            dst_layout,
            &[region],
            vk::Filter::NEAREST,
        )
    };
    let mut after = vec![ImageTransition::whole(
        dst,
        dst_layout,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        Access::TRANSFER_WRITE,
        FRAGMENT_READ,
    )];
    if layout != src_layout {
        after.push(ImageTransition::whole(
            src,
            src_layout,
            layout,
            Access::TRANSFER_READ,
            Access::ALL,
        ));
    }
    cmd_image_transitions(ctx, cmd, &after);
}

/// Copies the id AOV image `src` (R32_UINT, in `layout`) into `dst` (same size), `dst` left
/// ready for sampling and `src` back in its layout.
pub(crate) fn record_id_image_copy(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: &Image,
    layout: vk::ImageLayout,
    dst: &Image,
) {
    let src_layout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    let dst_layout = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
    // (Also when `layout` is already the copy's: the renderer's writes become visible.)
    let before = [
        to_copy_target(dst),
        ImageTransition::whole(src, layout, src_layout, Access::ALL, Access::TRANSFER_READ),
    ];
    cmd_image_transitions(ctx, cmd, &before);
    let region = vk::ImageCopy::default()
        .src_subresource(colour_layers())
        .dst_subresource(colour_layers())
        .extent(vk::Extent3D {
            width: dst.width(),
            height: dst.height(),
            depth: 1,
        });
    // SAFETY: `cmd` is recording; both images are live, single-mip R32_UINT colour images of
    // the same size, in the layouts the transitions above put them in.
    unsafe {
        ctx.device()
            .cmd_copy_image(cmd, src.raw(), src_layout, dst.raw(), dst_layout, &[region])
    };
    let mut after = vec![to_sampled(dst)];
    if layout != src_layout {
        after.push(ImageTransition::whole(
            src,
            src_layout,
            layout,
            Access::TRANSFER_READ,
            Access::ALL,
        ));
    }
    cmd_image_transitions(ctx, cmd, &after);
}

/// Copies the path tracer's AOV buffer into `dst` (RGBA32_UINT, one row of texels per image
/// row: each pixel's record is `dst.width() / width` texels, the id first), left ready for
/// sampling.
pub(crate) fn record_id_buffer_copy(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: &lucent_vk::Buffer,
    dst: &Image,
) {
    lucent_vk::cmd_buffer_barrier(
        ctx,
        cmd,
        src.raw(),
        0,
        vk::WHOLE_SIZE,
        Access::ALL,
        Access::TRANSFER_READ,
    );
    cmd_image_transitions(ctx, cmd, &[to_copy_target(dst)]);
    let region = vk::BufferImageCopy::default()
        .image_subresource(colour_layers())
        .image_extent(vk::Extent3D {
            width: dst.width(),
            height: dst.height(),
            depth: 1,
        });
    // SAFETY: `cmd` is recording; the buffer holds width × height records of the image's
    // texel size times its stride (the caller sized the image from it); the image is in
    // TRANSFER_DST_OPTIMAL after the transition above.
    unsafe {
        ctx.device().cmd_copy_buffer_to_image(
            cmd,
            src.raw(),
            dst.raw(),
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        )
    };
    cmd_image_transitions(ctx, cmd, &[to_sampled(dst)]);
}

fn colour_layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// Old contents discarded, ready to be copied into.
fn to_copy_target(dst: &Image) -> ImageTransition {
    ImageTransition::whole(
        dst,
        vk::ImageLayout::UNDEFINED,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        AFTER_ALL,
        Access::TRANSFER_WRITE,
    )
}

fn to_sampled(dst: &Image) -> ImageTransition {
    ImageTransition::whole(
        dst,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        Access::TRANSFER_WRITE,
        FRAGMENT_READ,
    )
}
