//! Nodes, skins and cameras.

use serde::{Deserialize, Serialize};

use super::{is_empty, Accessor, Extensions, Index, Map, Mesh, Value};

/// A node of the hierarchy: a local transform (TRS or a matrix) and what it carries.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Node {
    pub camera: Option<Index<Camera>>,
    #[serde(default, skip_serializing_if = "is_empty")]
    pub children: Vec<Index<Node>>,
    pub skin: Option<Index<Skin>>,
    /// Column-major; boxed because most nodes have none.
    pub matrix: Option<Box<[f64; 16]>>,
    pub mesh: Option<Index<Mesh>>,
    /// Unit quaternion `[x, y, z, w]`.
    pub rotation: Option<[f64; 4]>,
    pub scale: Option<[f64; 3]>,
    pub translation: Option<[f64; 3]>,
    pub weights: Option<Vec<f64>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

impl Node {
    /// A node with only a name.
    pub fn named(name: Option<String>) -> Node {
        Node {
            name,
            ..Default::default()
        }
    }
}

/// Joints and inverse bind matrices of a skinned mesh.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Skin {
    pub inverse_bind_matrices: Option<Index<Accessor>>,
    pub skeleton: Option<Index<Node>>,
    pub joints: Vec<Index<Node>>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// The projection kind of a camera.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraType {
    #[default]
    Perspective,
    Orthographic,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    #[serde(rename = "type")]
    pub type_: CameraType,
    pub perspective: Option<Perspective>,
    pub orthographic: Option<Orthographic>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Perspective {
    pub aspect_ratio: Option<f64>,
    pub yfov: f64,
    /// Absent: an infinite projection.
    pub zfar: Option<f64>,
    pub znear: f64,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Orthographic {
    pub xmag: f64,
    pub ymag: f64,
    pub zfar: f64,
    pub znear: f64,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}
