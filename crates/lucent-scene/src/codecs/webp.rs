//! `EXT_texture_webp`: a texture whose image is a WebP file, named by the extension's
//! `source`. The core `source`, when present, is a fallback for viewers without WebP;
//! Lucent decodes WebP (the `image` crate's decoder) and prefers it when it decodes.

use serde::Deserialize;

use crate::doc::{self, Texture};

pub const EXT_TEXTURE_WEBP: &str = "EXT_texture_webp";

/// The extension object of a texture (`source` is optional in its schema).
#[derive(Debug, Clone, Default, Deserialize, PartialEq, Eq)]
pub struct TextureWebp {
    #[serde(default, deserialize_with = "doc::number::opt_u32")]
    pub source: Option<u32>,
}

/// The texture's `EXT_texture_webp` object, if it has one (and whether well formed).
pub fn payload(texture: &Texture) -> Option<Result<TextureWebp, serde_json::Error>> {
    crate::extensions::decode(&texture.extensions, EXT_TEXTURE_WEBP)
}

/// The WebP image the texture names, if any (a malformed payload names none).
pub fn source(texture: &Texture) -> Option<usize> {
    payload(texture)?.ok()?.source.map(|s| s as usize)
}
