//! Buffers, buffer views and accessors.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{number, Extensions, Index, Map, Value};

/// A buffer: `byteLength` bytes, from `uri` or (buffer 0 of a GLB) the binary chunk.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Buffer {
    #[serde(deserialize_with = "number::u64")]
    pub byte_length: u64,
    pub uri: Option<String>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// A range of a buffer.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct BufferView {
    pub buffer: Index<Buffer>,
    #[serde(deserialize_with = "number::u64")]
    pub byte_length: u64,
    #[serde(default, deserialize_with = "number::opt_u64")]
    pub byte_offset: Option<u64>,
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub byte_stride: Option<u32>,
    /// 34962 (ARRAY_BUFFER) or 34963 (ELEMENT_ARRAY_BUFFER), a hint only.
    #[serde(default, deserialize_with = "number::opt_u32")]
    pub target: Option<u32>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl BufferView {
    pub fn offset(&self) -> u64 {
        self.byte_offset.unwrap_or(0)
    }
}

/// The component type of an accessor (`componentType`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum ComponentType {
    I8,
    U8,
    I16,
    U16,
    U32,
    #[default]
    F32,
}

impl ComponentType {
    pub fn from_gl(code: u64) -> Option<ComponentType> {
        Some(match code {
            5120 => ComponentType::I8,
            5121 => ComponentType::U8,
            5122 => ComponentType::I16,
            5123 => ComponentType::U16,
            5125 => ComponentType::U32,
            5126 => ComponentType::F32,
            _ => return None,
        })
    }

    pub fn gl(self) -> u32 {
        match self {
            ComponentType::I8 => 5120,
            ComponentType::U8 => 5121,
            ComponentType::I16 => 5122,
            ComponentType::U16 => 5123,
            ComponentType::U32 => 5125,
            ComponentType::F32 => 5126,
        }
    }

    /// Bytes of one component.
    pub fn size(self) -> usize {
        match self {
            ComponentType::I8 | ComponentType::U8 => 1,
            ComponentType::I16 | ComponentType::U16 => 2,
            ComponentType::U32 | ComponentType::F32 => 4,
        }
    }
}

impl Serialize for ComponentType {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.gl())
    }
}

impl<'de> Deserialize<'de> for ComponentType {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let code = number::u64(d)?;
        ComponentType::from_gl(code).ok_or_else(|| {
            serde::de::Error::custom(format!("componentType {code} is not a glTF component type"))
        })
    }
}

/// The element type of an accessor (`type`). The schema allows any string; a type this
/// crate does not know is kept as written ([`AccessorType::Other`]) and refused only where
/// the accessor is read.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub enum AccessorType {
    #[default]
    Scalar,
    Vec2,
    Vec3,
    Vec4,
    Mat2,
    Mat3,
    Mat4,
    Other(Box<str>),
}

impl AccessorType {
    const KNOWN: [(AccessorType, &'static str); 7] = [
        (AccessorType::Scalar, "SCALAR"),
        (AccessorType::Vec2, "VEC2"),
        (AccessorType::Vec3, "VEC3"),
        (AccessorType::Vec4, "VEC4"),
        (AccessorType::Mat2, "MAT2"),
        (AccessorType::Mat3, "MAT3"),
        (AccessorType::Mat4, "MAT4"),
    ];

    /// Components per element and rows per matrix column (equal for non-matrices); `None`
    /// for a type this crate does not know.
    pub fn dims(&self) -> Option<(usize, usize)> {
        Some(match self {
            AccessorType::Scalar => (1, 1),
            AccessorType::Vec2 => (2, 2),
            AccessorType::Vec3 => (3, 3),
            AccessorType::Vec4 => (4, 4),
            AccessorType::Mat2 => (4, 2),
            AccessorType::Mat3 => (9, 3),
            AccessorType::Mat4 => (16, 4),
            AccessorType::Other(_) => return None,
        })
    }

    pub fn name(&self) -> &str {
        match self {
            AccessorType::Other(name) => name,
            known => Self::KNOWN
                .iter()
                .find(|(t, _)| t == known)
                .map_or("?", |(_, n)| n),
        }
    }
}

impl Serialize for AccessorType {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for AccessorType {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Ok(Self::KNOWN
            .iter()
            .find(|(_, n)| *n == name)
            .map_or_else(|| AccessorType::Other(name.into()), |(t, _)| t.clone()))
    }
}

/// A typed view of a buffer view's bytes.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Accessor {
    pub buffer_view: Option<Index<BufferView>>,
    #[serde(default, deserialize_with = "number::opt_u64")]
    pub byte_offset: Option<u64>,
    pub component_type: ComponentType,
    pub normalized: Option<bool>,
    #[serde(deserialize_with = "number::u64")]
    pub count: u64,
    #[serde(rename = "type")]
    pub type_: AccessorType,
    pub max: Option<Vec<f64>>,
    pub min: Option<Vec<f64>>,
    pub sparse: Option<Sparse>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl Accessor {
    pub fn is_normalized(&self) -> bool {
        self.normalized.unwrap_or(false)
    }
}

/// Sparse substitutions of an accessor's elements.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Sparse {
    #[serde(deserialize_with = "number::u64")]
    pub count: u64,
    pub indices: SparseIndices,
    pub values: SparseValues,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SparseIndices {
    pub buffer_view: Index<BufferView>,
    #[serde(default, deserialize_with = "number::opt_u64")]
    pub byte_offset: Option<u64>,
    pub component_type: ComponentType,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SparseValues {
    pub buffer_view: Index<BufferView>,
    #[serde(default, deserialize_with = "number::opt_u64")]
    pub byte_offset: Option<u64>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}
