//! Materials, textures, images and samplers.

use serde::{Deserialize, Serialize};

use super::{number, BufferView, Extensions, Index, Map, Value};

/// How alpha is interpreted (`alphaMode`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum AlphaMode {
    #[default]
    Opaque,
    Mask,
    Blend,
}

/// A metallic-roughness material.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Material {
    pub name: Option<String>,
    pub pbr_metallic_roughness: Option<PbrMetallicRoughness>,
    pub normal_texture: Option<TextureInfo>,
    pub occlusion_texture: Option<TextureInfo>,
    pub emissive_texture: Option<TextureInfo>,
    pub emissive_factor: Option<[f64; 3]>,
    pub alpha_mode: Option<AlphaMode>,
    pub alpha_cutoff: Option<f64>,
    pub double_sided: Option<bool>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl Material {
    pub fn alpha_mode(&self) -> AlphaMode {
        self.alpha_mode.unwrap_or_default()
    }
    pub fn alpha_cutoff(&self) -> f64 {
        self.alpha_cutoff.unwrap_or(0.5)
    }
    pub fn double_sided(&self) -> bool {
        self.double_sided.unwrap_or(false)
    }
    pub fn emissive_factor(&self) -> [f64; 3] {
        self.emissive_factor.unwrap_or([0.0; 3])
    }
    /// `pbrMetallicRoughness`, or its defaults when absent.
    pub fn pbr(&self) -> PbrMetallicRoughness {
        self.pbr_metallic_roughness.clone().unwrap_or_default()
    }
    /// Every core texture slot with its name, in schema order.
    pub fn core_textures(&self) -> [(&'static str, Option<&TextureInfo>); 5] {
        let pbr = self.pbr_metallic_roughness.as_ref();
        [
            (
                "baseColorTexture",
                pbr.and_then(|p| p.base_color_texture.as_ref()),
            ),
            (
                "metallicRoughnessTexture",
                pbr.and_then(|p| p.metallic_roughness_texture.as_ref()),
            ),
            ("normalTexture", self.normal_texture.as_ref()),
            ("occlusionTexture", self.occlusion_texture.as_ref()),
            ("emissiveTexture", self.emissive_texture.as_ref()),
        ]
    }
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct PbrMetallicRoughness {
    pub base_color_factor: Option<[f64; 4]>,
    pub base_color_texture: Option<TextureInfo>,
    pub metallic_factor: Option<f64>,
    pub roughness_factor: Option<f64>,
    pub metallic_roughness_texture: Option<TextureInfo>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl PbrMetallicRoughness {
    pub fn base_color_factor(&self) -> [f64; 4] {
        self.base_color_factor.unwrap_or([1.0; 4])
    }
    pub fn metallic_factor(&self) -> f64 {
        self.metallic_factor.unwrap_or(1.0)
    }
    pub fn roughness_factor(&self) -> f64 {
        self.roughness_factor.unwrap_or(1.0)
    }
}

/// A reference to a texture: `textureInfo`, and the normal (`scale`) and occlusion
/// (`strength`) variants, which differ only by that one property.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TextureInfo {
    pub index: Index<Texture>,
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub tex_coord: Option<u32>,
    /// `normalTextureInfo.scale`.
    pub scale: Option<f64>,
    /// `occlusionTextureInfo.strength`.
    pub strength: Option<f64>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl TextureInfo {
    pub fn new(index: u32) -> TextureInfo {
        TextureInfo {
            index: Index::new(index),
            ..Default::default()
        }
    }
    pub fn tex_coord(&self) -> u32 {
        self.tex_coord.unwrap_or(0)
    }
    pub fn scale(&self) -> f64 {
        self.scale.unwrap_or(1.0)
    }
    pub fn strength(&self) -> f64 {
        self.strength.unwrap_or(1.0)
    }
}

/// A texture: an image and a sampler. `source` is optional: an extension such as
/// `EXT_texture_webp` may supply the image instead.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Texture {
    pub sampler: Option<Index<Sampler>>,
    pub source: Option<Index<Image>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// An image, from a URI or a buffer view.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Image {
    pub uri: Option<String>,
    pub mime_type: Option<String>,
    pub buffer_view: Option<Index<BufferView>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// Texture filtering and wrapping, as the GL enum values glTF uses.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Sampler {
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub mag_filter: Option<u32>,
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub min_filter: Option<u32>,
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub wrap_s: Option<u32>,
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub wrap_t: Option<u32>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

pub const NEAREST: u32 = 9728;
pub const LINEAR: u32 = 9729;
pub const REPEAT: u32 = 10497;
pub const CLAMP_TO_EDGE: u32 = 33071;
pub const MIRRORED_REPEAT: u32 = 33648;
