//! Saving a [`Model`] back to `.gltf` (JSON plus external `.bin` and image files) or `.glb`
//! (one binary container).
//!
//! Saving writes what the file holds, never what Lucent derived from it: generated
//! tangents are written only when [`SaveOptions::write_generated_tangents`] asks for them.
//! Everything else of the document — unknown extensions, extras, animations — is written
//! back as loaded, and `extensionsUsed` / `extensionsRequired` are brought in line with the
//! extensions the written document actually contains.
//!
//! Files are written atomically: every output goes to a temporary file beside its target
//! first and is renamed into place only once all of them were written, so a failed save
//! leaves no half-written file behind.

mod atomic;
mod document;
mod extension_lists;
mod external;
mod glb;
mod images;
mod tangents;

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::doc;

use crate::model::Model;

pub use extension_lists::{extension_names, update_extension_lists};
pub use external::{GltfFiles, Resource};

/// Tangents supplied by the caller, per `(mesh, primitive)`: one `[x, y, z, w]` per vertex.
pub type GeneratedTangents = HashMap<(usize, usize), Vec<[f32; 4]>>;

/// Anything that can stop a save.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error("cannot write {path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("cannot save {path}: the file name must end in .gltf or .glb")]
    UnknownFormat { path: PathBuf },
    #[error("cannot save {path}: the file name is not valid UTF-8")]
    NonUtf8Path { path: PathBuf },
    #[error("the model is inconsistent: {0}")]
    Inconsistent(String),
    #[error("buffer {0} has neither bytes nor a URI: a GLB cannot hold it (save as .gltf)")]
    NotInGlb(usize),
    #[error("the GLB would be {0} bytes; a GLB holds at most 4 GiB")]
    TooLarge(u64),
    #[error("cannot serialize the glTF document: {0}")]
    Json(#[from] serde_json::Error),
}

/// The two containers a model can be saved as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// JSON with external `.bin` and image files beside it.
    Gltf,
    /// One binary file.
    Glb,
}

impl Format {
    /// The format named by a path's extension (`.gltf` or `.glb`, any case).
    pub fn from_path(path: &Path) -> Result<Format, SaveError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("gltf") => Ok(Format::Gltf),
            Some("glb") => Ok(Format::Glb),
            _ => Err(SaveError::UnknownFormat {
                path: path.to_owned(),
            }),
        }
    }
}

/// Options of [`save`] and the functions that return bytes.
#[derive(Debug, Clone)]
pub struct SaveOptions {
    /// Indent the JSON of `.gltf` files (GLB JSON is always compact).
    pub pretty_json: bool,
    /// Append [`SaveOptions::generated_tangents`] as TANGENT attributes. Off by default:
    /// derived data does not belong in the user's file unless asked for.
    pub write_generated_tangents: bool,
    /// The tangents to write when `write_generated_tangents` is set. A primitive gets them
    /// only when it has no TANGENT yet and the vertex count matches its POSITION accessor.
    pub generated_tangents: GeneratedTangents,
}

impl Default for SaveOptions {
    fn default() -> Self {
        SaveOptions {
            pretty_json: true,
            write_generated_tangents: false,
            generated_tangents: GeneratedTangents::new(),
        }
    }
}

/// What a successful [`save`] wrote.
#[derive(Debug, Clone, Default)]
pub struct Saved {
    /// Every file written, the model file last.
    pub files: Vec<PathBuf>,
    /// Things that did not stop the save (an image whose bytes were never loaded keeps its
    /// URI; a supplied tangent set that did not fit its primitive was left out).
    pub warnings: Vec<String>,
}

/// Saves `model` to `path`; the extension (`.gltf` or `.glb`) chooses the container.
pub fn save(
    model: &Model,
    path: impl AsRef<Path>,
    options: &SaveOptions,
) -> Result<Saved, SaveError> {
    let path = path.as_ref();
    match Format::from_path(path)? {
        Format::Glb => save_glb(model, path, options),
        Format::Gltf => save_gltf(model, path, options),
    }
}

/// The `.glb` container of `model`, in memory.
pub fn to_glb_bytes(model: &Model, options: &SaveOptions) -> Result<Vec<u8>, SaveError> {
    Ok(glb::encode(prepare(model, options)?, &model.images)?.bytes)
}

/// The `.gltf` JSON of `model` and the resource files it refers to, in memory. `stem` names
/// the buffer files (`<stem>.bin`, or `<stem>_<i>.bin` when there are several) and the
/// images that were data URIs (`<stem>_image<i>.png`).
pub fn to_gltf_files<'a>(
    model: &'a Model,
    stem: &str,
    options: &SaveOptions,
) -> Result<GltfFiles<'a>, SaveError> {
    let model_name = format!("{stem}.gltf");
    external::encode(
        prepare(model, options)?,
        &model.images,
        stem,
        &model_name,
        options,
    )
}

fn save_glb(model: &Model, path: &Path, options: &SaveOptions) -> Result<Saved, SaveError> {
    let encoded = glb::encode(prepare(model, options)?, &model.images)?;
    atomic::write_all(&[(path.to_owned(), &encoded.bytes)])?;
    Ok(Saved {
        files: vec![path.to_owned()],
        warnings: encoded.warnings,
    })
}

fn save_gltf(model: &Model, path: &Path, options: &SaveOptions) -> Result<Saved, SaveError> {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| SaveError::NonUtf8Path {
            path: path.to_owned(),
        })?;
    let model_name = path.file_name().and_then(|s| s.to_str()).unwrap_or(stem);
    let prepared = prepare(model, options)?;
    let files = external::encode(prepared, &model.images, stem, model_name, options)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    // Resources first and the model file last, so a reader never sees a new .gltf that
    // points at files not yet renamed into place.
    let mut outputs: Vec<(PathBuf, &[u8])> = files
        .resources
        .iter()
        .map(|r| (dir.join(r.relative_path()), r.bytes.as_ref()))
        .collect();
    outputs.push((path.to_owned(), &files.json));
    atomic::write_all(&outputs)?;
    Ok(Saved {
        files: outputs.into_iter().map(|(p, _)| p).collect(),
        warnings: files.warnings,
    })
}

/// The document and buffers both containers start from: checked, cloned, with the
/// generated tangents appended when asked.
struct Prepared<'a> {
    doc: doc::Root,
    /// The extensions present when the model was loaded (see [`update_extension_lists`]).
    loaded_extensions: &'a std::collections::BTreeSet<String>,
    /// Per buffer: its bytes were never loaded (a file absent on purpose). Such a buffer is
    /// written as it was read — its URI and byteLength — since its bytes are not at hand.
    unavailable: Vec<bool>,
    /// One entry per `doc.buffers`, cut to the bytes the document can reference.
    buffers: Vec<Cow<'a, [u8]>>,
    warnings: Vec<String>,
}

fn prepare<'a>(model: &'a Model, options: &SaveOptions) -> Result<Prepared<'a>, SaveError> {
    if model.buffers.len() != model.doc.buffers.len() {
        return Err(SaveError::Inconsistent(format!(
            "the document lists {} buffers but {} are loaded",
            model.doc.buffers.len(),
            model.buffers.len()
        )));
    }
    let mut prepared = Prepared {
        doc: model.doc.clone(),
        loaded_extensions: &model.loaded_extensions,
        unavailable: (0..model.buffers.len())
            .map(|b| model.buffer_missing(b).is_some())
            .collect(),
        buffers: referenced_buffer_bytes(model)?,
        warnings: Vec::new(),
    };
    if options.write_generated_tangents {
        tangents::append(&mut prepared, &options.generated_tangents);
    }
    Ok(prepared)
}

/// Each buffer's bytes up to `byteLength`, or further when a buffer view reaches past it
/// (so no byte a view can address is lost), never past the loaded data.
fn referenced_buffer_bytes(model: &Model) -> Result<Vec<Cow<'_, [u8]>>, SaveError> {
    let mut ends: Vec<u64> = model.doc.buffers.iter().map(|b| b.byte_length).collect();
    for (index, view) in model.doc.buffer_views.iter().enumerate() {
        let end = view_end(view);
        let slot = ends.get_mut(view.buffer.value()).ok_or_else(|| {
            SaveError::Inconsistent(format!(
                "buffer view {index} refers to missing buffer {}",
                view.buffer.value()
            ))
        })?;
        *slot = (*slot).max(end);
    }
    Ok(model
        .buffers
        .iter()
        .zip(ends)
        .map(|(data, end)| {
            let end = usize::try_from(end).unwrap_or(usize::MAX).min(data.len());
            Cow::Borrowed(&data[..end])
        })
        .collect())
}

fn view_end(view: &doc::BufferView) -> u64 {
    view.offset().saturating_add(view.byte_length)
}
