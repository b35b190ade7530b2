//! `KHR_texture_basisu`: a texture whose image is a KTX2 file with Basis Universal
//! supercompression. Lucent does not transcode it (see [`WHY_NOT`]): the `ktx2` crate only
//! parses the container, and the `basis-universal` crate (which builds here) binds only the
//! C++ transcoder of `.basis` files, not its KTX2 transcoder, with Zstd (UASTC in KTX2) off;
//! binding that would mean new `unsafe` FFI. A file that requires the extension is refused
//! with that reason, and a texture that also has a core `source` (PNG or JPEG) shows it.

use serde::Deserialize;

use crate::doc::{self, Texture};

pub const KHR_TEXTURE_BASISU: &str = "KHR_texture_basisu";

/// Why a file that requires the extension is refused.
pub const WHY_NOT: &str = "Lucent cannot transcode KTX2 / Basis Universal textures; a file that lists it only in extensionsUsed loads and shows each texture's PNG or JPEG fallback";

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
