//! Animations: channels that drive node properties (or, with `KHR_animation_pointer`, any
//! JSON pointer) from keyframe samplers.

use serde::{Deserialize, Serialize};

use super::{Accessor, Extensions, Index, Map, Node, Value};

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Animation {
    pub channels: Vec<Channel>,
    pub samplers: Vec<AnimationSampler>,
    pub name: Option<String>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    pub sampler: Index<AnimationSampler>,
    pub target: Target,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// What a channel animates. `node` is absent for `KHR_animation_pointer` channels, whose
/// target is the extension's `pointer`.
#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Target {
    pub node: Option<Index<Node>>,
    pub path: String,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}

/// The property paths of the core specification (and `pointer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetPath {
    Translation,
    Rotation,
    Scale,
    Weights,
    Pointer,
}

impl Target {
    pub fn path(&self) -> Option<TargetPath> {
        Some(match self.path.as_str() {
            "translation" => TargetPath::Translation,
            "rotation" => TargetPath::Rotation,
            "scale" => TargetPath::Scale,
            "weights" => TargetPath::Weights,
            "pointer" => TargetPath::Pointer,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Interpolation {
    #[default]
    Linear,
    Step,
    Cubicspline,
}

#[serde_with::skip_serializing_none]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AnimationSampler {
    pub input: Index<Accessor>,
    pub interpolation: Option<Interpolation>,
    pub output: Index<Accessor>,
    pub extensions: Option<Extensions>,
    #[serde(default, deserialize_with = "crate::doc::present")]
    pub extras: Option<Value>,
    #[serde(flatten)]
    pub unknown: Map<String, Value>,
}
