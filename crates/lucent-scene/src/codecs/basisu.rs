//! `KHR_texture_basisu`: a texture whose image is a KTX2 file holding Basis Universal data
//! (ETC1S with BasisLZ, or UASTC, raw or with Zstandard). The container's header and level
//! index are checked here first (a 2D image, sizes a GPU can hold, levels whose stated lengths
//! fit their size: the transcoder allocates what the header says before it reads; the `ktx2`
//! crate is not used, its parser overflows on damaged descriptors), then the pure-Rust
//! `basisu` crate transcodes mip 0 to RGBA8. The GPU crate then builds the mip
//! chain as for every texture. The core `source` (a PNG or JPEG) is the fallback when the
//! KTX2 does not decode.

use serde::Deserialize;

use crate::doc::{self, Texture};

pub const KHR_TEXTURE_BASISU: &str = "KHR_texture_basisu";

/// The largest width or height accepted: what Vulkan devices commonly allow for 2D images.
pub const MAX_DIMENSION: u32 = 16384;

/// The most texels accepted (8192², 256 MiB of RGBA8): a tiny file must not be able to ask
/// for more, and the `image` crate's own limit for PNG and JPEG is of that order.
pub const MAX_TEXELS: u64 = 8192 * 8192;

/// The largest a Basis block (4×4 texels, or 6×6 for UASTC HDR) decompresses to.
const MAX_BLOCK_BYTES: u64 = 16;

/// The extension object of a texture.
#[derive(Debug, Clone, Default, Deserialize, PartialEq, Eq)]
pub struct TextureBasisu {
    #[serde(default, deserialize_with = "doc::number::opt_u32")]
    pub source: Option<u32>,
}

/// The texture's `KHR_texture_basisu` object, if it has one (and whether well formed).
pub fn payload(texture: &Texture) -> Option<Result<TextureBasisu, serde_json::Error>> {
    crate::extensions::decode(&texture.extensions, KHR_TEXTURE_BASISU)
}

/// The KTX2 image the texture names, if any.
pub fn source(texture: &Texture) -> Option<usize> {
    payload(texture)?.ok()?.source.map(|s| s as usize)
}

/// Width, height and RGBA8 pixels (top row first) of mip 0 of a Basis Universal KTX2 file.
pub fn decode_rgba(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let (width, height) = check_container(bytes)?;
    // The container is checked above; the transcoder is still a port of C++ that indexes
    // its input directly, so a panic it raises on a file we did not foresee becomes an error
    // naming the file's problem, never a crash of the program that loaded it.
    let transcoded = std::panic::catch_unwind(|| -> Result<Vec<u8>, String> {
        let transcoder = basisu::Transcoder::new(bytes)
            .map_err(|e| format!("not a Basis Universal KTX2 file ({e:?})"))?;
        if transcoder.base_dimensions() != (width, height) {
            return Err("the Basis data and the KTX2 header disagree on the size".into());
        }
        transcoder
            .transcode(0, basisu::TargetFormat::Rgba32, basisu::DecodeFlags::NONE)
            .map_err(|e| format!("Basis Universal data does not transcode ({e:?})"))
    });
    let pixels = transcoded
        .map_err(|_| "the Basis Universal transcoder failed on this file".to_owned())??;
    if pixels.len() != width as usize * height as usize * 4 {
        return Err("the transcoded image has the wrong size".into());
    }
    Ok((width, height, pixels))
}

/// The first bytes of every KTX2 file.
const IDENTIFIER: &[u8; 12] = b"\xABKTX 20\xBB\r\n\x1A\n";

/// What the fixed-size KTX2 header says (the fields Lucent checks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Ktx2Header {
    width: u32,
    height: u32,
    depth: u32,
    layers: u32,
    faces: u32,
    levels: u32,
}

/// Bytes of the header before the level index, and of one level-index entry.
const HEADER_BYTES: usize = 80;
const LEVEL_ENTRY_BYTES: usize = 24;

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
}

/// The header of a KTX2 file (`None` when the bytes are not one).
fn header(bytes: &[u8]) -> Option<Ktx2Header> {
    if !bytes.starts_with(IDENTIFIER) || bytes.len() < HEADER_BYTES {
        return None;
    }
    Some(Ktx2Header {
        width: u32_at(bytes, 20)?,
        height: u32_at(bytes, 24)?,
        depth: u32_at(bytes, 28)?,
        layers: u32_at(bytes, 32)?,
        faces: u32_at(bytes, 36)?,
        levels: u32_at(bytes, 40)?.max(1),
    })
}

/// The data-format descriptor, key/value data and supercompression global data must lie in
/// the file, and the key/value data be a whole number of 4-byte words (the `basisu` crate
/// indexes them without checking).
fn check_sections(bytes: &[u8]) -> Result<(), String> {
    let len = bytes.len() as u64;
    let sections = [
        (
            "data-format descriptor",
            u32_at(bytes, 48).map(u64::from),
            u32_at(bytes, 52).map(u64::from),
        ),
        (
            "key/value data",
            u32_at(bytes, 56).map(u64::from),
            u32_at(bytes, 60).map(u64::from),
        ),
        (
            "supercompression data",
            u64_at(bytes, 64),
            u64_at(bytes, 72),
        ),
    ];
    for (name, offset, length) in sections {
        let (Some(offset), Some(length)) = (offset, length) else {
            return Err("the KTX2 header is cut short".into());
        };
        if offset.checked_add(length).is_none_or(|end| end > len) {
            return Err(format!("the KTX2 {name} lies outside the file"));
        }
    }
    if u32_at(bytes, 60).is_some_and(|kvd| kvd % 4 != 0) {
        return Err("the KTX2 key/value data is not a whole number of 4-byte words".into());
    }
    Ok(())
}

/// Width and height of a KTX2 file whose container passes Lucent's checks (the transcoder
/// may still refuse its data).
pub fn checked_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    check_container(bytes).ok()
}

/// Checks what the transcoder trusts: the container's shape and the lengths its levels
/// claim. Returns the base size.
fn check_container(bytes: &[u8]) -> Result<(u32, u32), String> {
    let h = header(bytes).ok_or("not a KTX2 file")?;
    let (width, height) = (h.width, h.height);
    if width == 0 || height == 0 || h.depth != 0 || h.layers > 1 || h.faces != 1 {
        return Err("the KTX2 image is not a single 2D image".into());
    }
    if width > MAX_DIMENSION
        || height > MAX_DIMENSION
        || u64::from(width) * u64::from(height) > MAX_TEXELS
    {
        return Err(format!(
            "the KTX2 image is {width}×{height}, over the limit ({MAX_DIMENSION} a side, {MAX_TEXELS} texels)"
        ));
    }
    check_sections(bytes)?;
    for level in 0..h.levels {
        let entry = HEADER_BYTES + level as usize * LEVEL_ENTRY_BYTES;
        let (offset, length, uncompressed) = (
            u64_at(bytes, entry),
            u64_at(bytes, entry + 8),
            u64_at(bytes, entry + 16),
        );
        let (Some(offset), Some(length), Some(uncompressed)) = (offset, length, uncompressed)
        else {
            return Err(format!("the KTX2 level index ends before level {level}"));
        };
        if offset
            .checked_add(length)
            .is_none_or(|end| end > bytes.len() as u64)
        {
            return Err(format!("KTX2 level {level} lies outside the file"));
        }
        let blocks = |size: u32| u64::from(size.checked_shr(level).unwrap_or(0).max(1)).div_ceil(4);
        if uncompressed > blocks(width) * blocks(height) * MAX_BLOCK_BYTES {
            return Err(format!(
                "KTX2 level {level} claims {uncompressed} bytes, more than its size can hold"
            ));
        }
    }
    Ok((width, height))
}
