//! Typed errors of the scene crate.

use std::path::PathBuf;

/// Anything that can go wrong while loading or validating a glTF model.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read {path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("invalid glTF JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The document's JSON does not match the glTF schema at `path` (`meshes[0].primitives[0].mode`).
    #[error("{path}: {problem}")]
    Schema { path: String, problem: String },
    #[error("invalid GLB container: {0}")]
    Glb(String),
    #[error("asset: {0}")]
    Asset(String),
    #[error("{name}: {problem}")]
    Extension { name: &'static str, problem: String },
    /// A required extension Lucent does not render.
    #[error("the file requires extension {name}, which Lucent does not render")]
    UnsupportedExtension { name: String },
    #[error("buffer {index}: {problem}")]
    Buffer { index: usize, problem: String },
    #[error("image {index}: {problem}")]
    Image { index: usize, problem: String },
    #[error(
        "URI {uri:?} resolves outside the model's folder (pass --allow-outside-uris to permit it)"
    )]
    UriOutsideFolder { uri: String },
    #[error("URI {uri:?} names a remote resource, which Lucent does not fetch")]
    RemoteUri { uri: String },
    #[error("accessor {index}: {problem}")]
    Accessor { index: usize, problem: String },
    #[error("buffer view {index}: {problem}")]
    BufferView { index: usize, problem: String },
    #[error("mesh {mesh} primitive {primitive}: {problem}")]
    Primitive {
        mesh: usize,
        primitive: usize,
        problem: String,
    },
    #[error("node {index}: {problem}")]
    Node { index: usize, problem: String },
    #[error("scene {index}: {problem}")]
    Scene { index: usize, problem: String },
    #[error("{what} {index}: {problem}")]
    Reference {
        what: &'static str,
        index: usize,
        problem: String,
    },
    #[error("the model has no scene {0}")]
    NoSuchScene(usize),
    #[error("{0}")]
    Edit(String),
    /// An animation selection names no animation of the model (the message lists them).
    #[error("{0}")]
    Animation(String),
}

pub type Result<T, E = SceneError> = std::result::Result<T, E>;
