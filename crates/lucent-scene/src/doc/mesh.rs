//! Meshes and their primitives.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{is_empty, number, Accessor, Extensions, Index, Map, Material, Value};

/// Attribute semantic (`POSITION`, `TEXCOORD_0`, `_CUSTOM`, …) → accessor.
pub type Attributes = BTreeMap<String, Index<Accessor>>;

/// A mesh: primitives drawn together, with default morph weights.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    pub primitives: Vec<Primitive>,
    pub weights: Option<Vec<f64>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// One draw of geometry with one material.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    pub attributes: Attributes,
    pub indices: Option<Index<Accessor>>,
    pub material: Option<Index<Material>>,
    pub mode: Option<Mode>,
    /// Morph targets: semantic → displacement accessor.
    #[serde(default, skip_serializing_if = "is_empty")]
    pub targets: Vec<Attributes>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl Primitive {
    /// The topology (`mode`, default TRIANGLES).
    pub fn mode(&self) -> Mode {
        self.mode.unwrap_or_default()
    }

    pub fn attribute(&self, semantic: &str) -> Option<Index<Accessor>> {
        self.attributes.get(semantic).copied()
    }
}

/// Primitive topology.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Mode {
    Points,
    Lines,
    LineLoop,
    LineStrip,
    #[default]
    Triangles,
    TriangleStrip,
    TriangleFan,
}

impl Mode {
    pub fn from_gl(code: u64) -> Option<Mode> {
        Some(match code {
            0 => Mode::Points,
            1 => Mode::Lines,
            2 => Mode::LineLoop,
            3 => Mode::LineStrip,
            4 => Mode::Triangles,
            5 => Mode::TriangleStrip,
            6 => Mode::TriangleFan,
            _ => return None,
        })
    }

    pub fn gl(self) -> u32 {
        self as u32
    }
}

impl Serialize for Mode {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.gl())
    }
}

impl<'de> Deserialize<'de> for Mode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let code = number::u64(d)?;
        Mode::from_gl(code).ok_or_else(|| {
            serde::de::Error::custom(format!("mode {code} is not a glTF primitive mode"))
        })
    }
}
