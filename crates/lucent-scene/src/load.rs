//! Loading `.gltf` and `.glb` files into a [`Model`], without the `gltf` crate's validating
//! loader (it refuses files that require KHR_mesh_quantization): we parse the JSON document
//! ourselves and run our own checks.

use std::path::{Path, PathBuf};

use crate::codecs::{draco, meshopt};
use crate::doc;

use crate::error::{Result, SceneError};
use crate::extensions::SUPPORTED_EXTENSIONS;
use crate::model::{Container, ImageBytes, Model};
use crate::uri::{self, UriTarget};
use crate::validate;

/// Options of [`load`].
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Permit buffer and image URIs that resolve outside the model's folder.
    pub allow_outside_uris: bool,
}

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Loads and validates a model from a file.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Model> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|error| SceneError::Io {
        path: path.to_owned(),
        error,
    })?;
    let base_dir = path
        .parent()
        .map(Path::to_path_buf)
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    let mut model = load_from_slice(&bytes, &base_dir, options)?;
    model.source = Some(path.to_owned());
    Ok(model)
}

/// Loads and validates a model from bytes (`.gltf` JSON or `.glb`); relative URIs resolve
/// against `base_dir`.
pub fn load_from_slice(bytes: &[u8], base_dir: &Path, options: &LoadOptions) -> Result<Model> {
    let (json_bytes, bin, container) = if bytes.starts_with(GLB_MAGIC) {
        let (json_bytes, bin) = split_glb(bytes)?;
        (json_bytes, bin, Container::Glb)
    } else {
        (bytes, None, Container::Gltf)
    };
    let doc = parse_document(json_bytes)?;
    validate::check_asset(&doc)?;
    check_required_extensions(&doc)?;
    let mut warnings = Vec::new();
    let (buffers, missing_buffers) = load_buffers(&doc, bin, base_dir, options, &mut warnings)?;
    let decoded_views = meshopt::decode_all(&doc, &buffers, &missing_buffers)?;
    let images = load_images(&doc, base_dir, options, &mut warnings)?;
    let loaded_extensions = if doc.extensions_used.is_empty() {
        Default::default()
    } else {
        crate::save::extension_names(&doc)?
    };
    let mut model = Model {
        doc,
        buffers,
        images,
        source: None,
        base_dir: base_dir.to_owned(),
        container,
        warnings,
        missing_buffers,
        loaded_extensions,
        decoded_views,
        decoded_draco: Default::default(),
    };
    model.decoded_draco = draco::decode_all(&model)?;
    validate::validate_model(&model)?;
    Ok(model)
}

/// Parses the JSON document; a schema error names the JSON path of the offending value.
fn parse_document(json: &[u8]) -> Result<doc::Root> {
    let mut de = serde_json::Deserializer::from_slice(json);
    let doc: doc::Root = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if inner.is_syntax() || inner.is_eof() || path == "." {
            return SceneError::Json(inner);
        }
        // serde_json appends "at line L column C"; the path says where more usefully.
        let problem = inner.to_string();
        let problem = match problem.rfind(" at line ") {
            Some(at) => problem[..at].to_owned(),
            None => problem,
        };
        SceneError::Schema { path, problem }
    })?;
    de.end()?;
    Ok(doc)
}

fn check_required_extensions(doc: &doc::Root) -> Result<()> {
    for ext in &doc.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(SceneError::UnsupportedExtension { name: ext.clone() });
        }
    }
    Ok(())
}

/// Splits a GLB container into its JSON chunk and optional BIN chunk.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>)> {
    let u32_at = |at: usize| -> Result<u32> {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .ok_or_else(|| SceneError::Glb(format!("truncated at byte {at}")))
    };
    let version = u32_at(4)?;
    if version != 2 {
        return Err(SceneError::Glb(format!("version {version} is not 2")));
    }
    let total = u32_at(8)? as usize;
    if total > bytes.len() {
        return Err(SceneError::Glb(format!(
            "header says {total} bytes, file has {}",
            bytes.len()
        )));
    }
    let mut at = 12;
    let mut json_chunk = None;
    let mut bin_chunk = None;
    while at + 8 <= total {
        let len = u32_at(at)? as usize;
        let kind = u32_at(at + 4)?;
        let start = at + 8;
        let end = start
            .checked_add(len)
            .filter(|&e| e <= total)
            .ok_or_else(|| SceneError::Glb(format!("chunk at byte {at} runs past the end")))?;
        if !len.is_multiple_of(4) {
            return Err(SceneError::Glb(format!(
                "chunk at byte {at} has length {len}, not a multiple of 4"
            )));
        }
        match kind {
            CHUNK_JSON if at != 12 => {
                return Err(SceneError::Glb(format!(
                "a second JSON chunk at byte {at} (the JSON chunk must be the first and only one)"
            )))
            }
            CHUNK_JSON => json_chunk = Some(&bytes[start..end]),
            CHUNK_BIN if bin_chunk.is_some() => {
                return Err(SceneError::Glb(format!("a second BIN chunk at byte {at}")))
            }
            CHUNK_BIN
                if json_chunk.is_none() || at != 12 + 8 + json_chunk.map_or(0, <[u8]>::len) =>
            {
                return Err(SceneError::Glb(format!(
                    "the BIN chunk at byte {at} is not the second chunk"
                )))
            }
            CHUNK_BIN => bin_chunk = Some(&bytes[start..end]),
            _ => {} // unknown chunks are skipped, as the spec asks
        }
        at = end;
    }
    let json_chunk = json_chunk.ok_or_else(|| SceneError::Glb("no JSON chunk".into()))?;
    Ok((json_chunk, bin_chunk))
}

/// Each buffer's bytes, and per buffer why they are unavailable (if they are).
type LoadedBuffers = (Vec<Vec<u8>>, Vec<Option<String>>);

/// Each buffer's bytes. A buffer whose bytes cannot be had (a file absent on purpose, a
/// buffer without URI outside a GLB) is not an error until something reads it: it gets no
/// bytes, a warning, and an entry in the returned reasons.
fn load_buffers(
    doc: &doc::Root,
    bin: Option<&[u8]>,
    base_dir: &Path,
    options: &LoadOptions,
    warnings: &mut Vec<String>,
) -> Result<LoadedBuffers> {
    let mut out = Vec::with_capacity(doc.buffers.len());
    let mut missing = Vec::with_capacity(doc.buffers.len());
    for (index, buffer) in doc.buffers.iter().enumerate() {
        let data = match (&buffer.uri, index, bin) {
            (None, 0, Some(bin)) => Ok(bin.to_vec()),
            (None, _, _) => Err("has no uri and is not the GLB binary chunk".to_owned()),
            (Some(u), _, _) => match uri::resolve(u, base_dir, options.allow_outside_uris) {
                Ok(UriTarget::Data { bytes, .. }) => Ok(bytes),
                Ok(UriTarget::File(path)) => {
                    std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
                }
                Err(e @ SceneError::UriOutsideFolder { .. }) => return Err(e),
                Err(e @ SceneError::RemoteUri { .. }) => Err(e.to_string()),
                Err(e) => Err(e.to_string()),
            },
        };
        match data {
            Ok(data) => {
                let declared = buffer.byte_length;
                if (data.len() as u64) < declared {
                    warnings.push(format!(
                        "buffer {index}: byteLength is {declared} but only {} bytes exist",
                        data.len()
                    ));
                }
                out.push(data);
                missing.push(None);
            }
            Err(why) => {
                // A meshopt fallback buffer is never read: its absence is no problem.
                if !meshopt::is_fallback(buffer) {
                    warnings.push(format!("buffer {index}: {why}"));
                }
                out.push(Vec::new());
                missing.push(Some(why));
            }
        }
    }
    Ok((out, missing))
}

fn load_images(
    doc: &doc::Root,
    base_dir: &Path,
    options: &LoadOptions,
    warnings: &mut Vec<String>,
) -> Result<Vec<ImageBytes>> {
    let mut out = Vec::with_capacity(doc.images.len());
    for (index, image) in doc.images.iter().enumerate() {
        let mime = image.mime_type.clone();
        let Some(u) = &image.uri else {
            out.push(ImageBytes { bytes: None, mime });
            continue;
        };
        let entry = match uri::resolve(u, base_dir, options.allow_outside_uris) {
            Ok(UriTarget::Data {
                mime: data_mime,
                bytes,
            }) => ImageBytes {
                bytes: Some(bytes),
                mime: mime.or(Some(data_mime).filter(|m| !m.is_empty())),
            },
            Ok(UriTarget::File(path)) => match std::fs::read(&path) {
                Ok(bytes) => ImageBytes {
                    bytes: Some(bytes),
                    mime,
                },
                Err(e) => {
                    warnings.push(format!(
                        "image {index}: cannot read {}: {e}",
                        path.display()
                    ));
                    ImageBytes { bytes: None, mime }
                }
            },
            Err(e @ SceneError::UriOutsideFolder { .. }) => return Err(e),
            // Images are decoded only to render: a bad or remote URI is not a load error.
            Err(e) => {
                warnings.push(format!("image {index}: {e}"));
                ImageBytes { bytes: None, mime }
            }
        };
        out.push(entry);
    }
    Ok(out)
}
