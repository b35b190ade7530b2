//! Reading the frame back: resolved colour (RGBA16F) and the AOV attachments, decoded into a
//! `lucent_render::view::Frame`.

use lucent_render::view::Frame;
use lucent_vk::{vk, Context};

use crate::error::Result;
use crate::targets::Targets;

const LAYOUT: vk::ImageLayout = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;

fn f32s(bytes: &[u8]) -> impl Iterator<Item = f32> + '_ {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn rgb(bytes: &[u8]) -> Vec<[f32; 3]> {
    let v: Vec<f32> = f32s(bytes).collect();
    v.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect()
}

/// Read the frame the targets hold (they must be in `TRANSFER_SRC_OPTIMAL`, as
/// `Targets::cmd_end_frame` leaves them).
pub(crate) fn read_frame(ctx: &Context, t: &Targets) -> Result<Frame> {
    let color_bytes = ctx.read_image_raw(&t.color, 0, LAYOUT)?;
    let color = color_bytes
        .chunks_exact(8)
        .map(|c| {
            let h = |i: usize| half::f16::from_le_bytes([c[2 * i], c[2 * i + 1]]).to_f32();
            [h(0), h(1), h(2), h(3)]
        })
        .collect();
    let read = |i: usize| ctx.read_image_raw(&t.aovs[i], 0, LAYOUT);
    Ok(Frame {
        width: t.width,
        height: t.height,
        color,
        id: u32s(&read(0)?),
        material: u32s(&read(1)?),
        primitive: u32s(&read(2)?),
        normal: rgb(&read(3)?),
        albedo: rgb(&read(4)?),
        depth: f32s(&read(5)?).collect(),
    })
}
