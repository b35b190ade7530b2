//! The glTF model: the one source of truth. The JSON document stays mutable; buffer and
//! image bytes are kept as loaded, so that a later save loses nothing.

use std::collections::BTreeSet;
use std::path::PathBuf;

use crate::doc;

/// How the model was stored when it was loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// A `.gltf` JSON file with external or embedded resources.
    Gltf,
    /// A binary `.glb` container.
    Glb,
    /// Built in memory (the demo scene, synthetic scenes, tests).
    Memory,
}

/// The bytes behind one image of the document.
#[derive(Debug, Clone, Default)]
pub struct ImageBytes {
    /// The encoded image (PNG, JPEG, …) when it came from a URI; `None` when the image lives
    /// in a buffer view (its bytes are in the buffer) or its file could not be read.
    pub bytes: Option<Vec<u8>>,
    /// MIME type from the document or from the data URI.
    pub mime: Option<String>,
}

/// A loaded glTF model.
#[derive(Debug, Clone)]
pub struct Model {
    /// The document itself; every edit changes this.
    pub doc: doc::Root,
    /// One byte vector per `doc.buffers` entry.
    pub buffers: Vec<Vec<u8>>,
    /// One entry per `doc.images` entry.
    pub images: Vec<ImageBytes>,
    /// The file the model came from, if any.
    pub source: Option<PathBuf>,
    /// The folder relative URIs resolve against.
    pub base_dir: PathBuf,
    pub container: Container,
    /// Problems that did not stop the load (an image file that could not be read, say).
    pub warnings: Vec<String>,
    /// Per buffer: why its bytes are unavailable (a file absent on purpose, say), for the
    /// error when something reads it. Empty or `None` when loaded.
    pub missing_buffers: Vec<Option<String>>,
    /// The extensions whose objects appeared in the document when it was loaded: saving
    /// drops a listed extension only when edits removed its last use.
    pub loaded_extensions: BTreeSet<String>,
    /// Decoded bytes of the buffer views compressed with `EXT_meshopt_compression`, decoded
    /// at load; read through [`crate::codecs::meshopt::view_bytes`]. Saving never writes them.
    pub decoded_views: crate::codecs::meshopt::Decoded,
    /// Decoded bytes of the accessors `KHR_draco_mesh_compression` primitives name, decoded
    /// at load; read through [`crate::codecs::draco::bytes`]. Saving never writes them.
    pub decoded_draco: crate::codecs::draco::Decoded,
}

impl Model {
    /// Wraps a document built in memory; `buffers` must match `doc.buffers`.
    pub fn from_parts(doc: doc::Root, buffers: Vec<Vec<u8>>) -> Self {
        let images = vec![ImageBytes::default(); doc.images.len()];
        Model {
            doc,
            buffers,
            images,
            source: None,
            base_dir: PathBuf::from("."),
            container: Container::Memory,
            warnings: Vec::new(),
            missing_buffers: Vec::new(),
            loaded_extensions: BTreeSet::new(),
            decoded_views: Default::default(),
            decoded_draco: Default::default(),
        }
    }

    /// The index of the scene that flattening uses by default: `scene`, else 0.
    pub fn default_scene(&self) -> Option<usize> {
        match self.doc.scene {
            Some(s) => Some(s.value()),
            None if !self.doc.scenes.is_empty() => Some(0),
            None => None,
        }
    }

    /// A short human name for messages: the file name, or "<memory>".
    pub fn display_name(&self) -> String {
        self.source
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "<memory>".to_owned())
    }
}

impl Model {
    /// Why buffer `index`'s bytes are unavailable, if they are.
    pub fn buffer_missing(&self, index: usize) -> Option<&str> {
        self.missing_buffers.get(index)?.as_deref()
    }
}
