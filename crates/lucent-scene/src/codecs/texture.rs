//! The image a texture shows, decoded to RGBA8. A texture may name several images: the
//! sources of its image-format extensions and the core `source` (their fallback). They are
//! tried in Lucent's order of preference — WebP, KTX2 (Basis Universal), then the core
//! source — and the first that decodes wins. Every candidate that was passed over is
//! reported, so a viewer can say why it shows the fallback.

use crate::doc::Texture;
use crate::Model;

use super::{basisu, webp};

/// A decoded image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgba8 {
    /// The glTF image the pixels came from.
    pub image: usize,
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA, 8 bits a channel, top row first.
    pub pixels: Vec<u8>,
}

/// One image a texture may show, and what names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Candidate {
    pub image: usize,
    /// `"EXT_texture_webp"`, `"KHR_texture_basisu"` or `"source"`.
    pub via: &'static str,
}

/// The images a texture names, in the order they are tried.
pub fn candidates(texture: &Texture) -> Vec<Candidate> {
    let named = [
        (webp::source(texture), webp::EXT_TEXTURE_WEBP),
        (basisu::source(texture), basisu::KHR_TEXTURE_BASISU),
        (texture.source.map(|s| s.value()), "source"),
    ];
    named
        .into_iter()
        .filter_map(|(image, via)| Some(Candidate { image: image?, via }))
        .collect()
}

/// The image the texture shows (the first candidate that decodes) and what was passed
/// over, one message per candidate; `Err` with every reason when none decodes.
pub fn decode_texture(model: &Model, texture: &Texture) -> Result<(Rgba8, Vec<String>), String> {
    let mut passed = Vec::new();
    for c in candidates(texture) {
        let decoded = match c.via {
            basisu::KHR_TEXTURE_BASISU => image_bytes(model, c.image).and_then(basisu::decode_rgba),
            _ => image_bytes(model, c.image).and_then(decode_rgba),
        };
        match decoded {
            Ok((width, height, pixels)) => {
                let image = c.image;
                return Ok((
                    Rgba8 {
                        image,
                        width,
                        height,
                        pixels,
                    },
                    passed,
                ));
            }
            Err(e) => passed.push(format!("image {} ({}): {e}", c.image, c.via)),
        }
    }
    match passed.is_empty() {
        true => Err("the texture names no image".to_owned()),
        false => Err(passed.join("; ")),
    }
}

/// The encoded bytes of an image: from its buffer view, or as read from its URI at load.
pub fn image_bytes(model: &Model, index: usize) -> Result<&[u8], String> {
    let image = model
        .doc
        .images
        .get(index)
        .ok_or_else(|| format!("image {index} does not exist"))?;
    if let Some(view) = image.buffer_view {
        let v = model
            .doc
            .buffer_views
            .get(view.value())
            .ok_or_else(|| format!("buffer view {} does not exist", view.value()))?;
        let start = v.offset() as usize;
        let end = start.saturating_add(v.byte_length as usize);
        return model
            .buffers
            .get(v.buffer.value())
            .and_then(|b| b.get(start..end))
            .ok_or_else(|| format!("buffer view {} is out of range", view.value()));
    }
    model
        .images
        .get(index)
        .and_then(|i| i.bytes.as_deref())
        .ok_or_else(|| "no bytes (file missing or unsupported URI)".to_owned())
}

/// Width and height from an image's header, without decoding it: PNG, JPEG, WebP or KTX2
/// (`None` for anything else, a header that does not parse, or a KTX2 container that fails
/// the checks made before transcoding).
pub fn dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let known = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .ok()
        .and_then(|reader| reader.into_dimensions().ok());
    known.or_else(|| basisu::checked_dimensions(bytes))
}

/// Decodes PNG, JPEG or WebP (told apart by their bytes) into RGBA8.
pub fn decode_rgba(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let img = image::load_from_memory(bytes).map_err(|e| e.to_string())?;
    let rgba = img.to_rgba8();
    let (w, h) = rgba.dimensions();
    if w == 0 || h == 0 {
        return Err("empty image".into());
    }
    Ok((w, h, rgba.into_raw()))
}
