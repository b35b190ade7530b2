//! `lucent convert IN OUT`: rewrite a glTF file in the container OUT's extension names
//! (`.gltf` with its files beside it, or one `.glb`), changing nothing else — except where
//! `--embed` or `--extract` ask to move buffers and images into or out of the `.gltf`.

use std::path::PathBuf;

use anyhow::{bail, Result};
use lucent_scene::save::{self, SaveOptions};
use lucent_scene::Model;

use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// The glTF file to read (.gltf or .glb).
    pub input: PathBuf,
    /// Where to write it (.gltf or .glb; the folder must exist).
    pub output: PathBuf,
    /// .gltf output: put every buffer and image into the JSON as a data URI (one file).
    #[arg(long, conflicts_with = "extract")]
    pub embed: bool,
    /// .gltf output: write every buffer and image as a file beside the JSON, also those
    /// that were data URIs or (in a .glb) inside the binary buffer.
    #[arg(long)]
    pub extract: bool,
    /// Allow buffer and image URIs that point outside the input's folder.
    #[arg(long)]
    pub allow_outside_uris: bool,
}

pub fn run(args: &ConvertArgs) -> Result<()> {
    crate::edit::check_output(&args.output)?;
    let glb = save::Format::from_path(&args.output)? == save::Format::Glb;
    if glb && (args.embed || args.extract) {
        bail!(
            "{}: --embed and --extract are for .gltf output (a .glb holds its buffers and \
             images itself)",
            args.output.display()
        );
    }
    let source = SceneArgs {
        file: Some(args.input.clone()),
        scene: None,
        variant: None,
        allow_outside_uris: args.allow_outside_uris,
    };
    // Saving needs the model only: a file whose scene cannot be flattened still converts.
    let mut model = source.load_model()?;
    for w in &model.warnings {
        eprintln!("lucent: warning: {}: {w}", source.label());
    }
    if args.embed {
        embed(&mut model);
    } else if args.extract {
        extract(&mut model);
    }
    let saved = save::save(&model, &args.output, &SaveOptions::default())?;
    for w in saved.warnings {
        eprintln!("lucent: warning: {w}");
    }
    Ok(())
}

/// The media type of image `i`: as the document or its data URI says, else from its bytes.
fn image_mime(model: &Model, i: usize, bytes: &[u8]) -> String {
    let declared = model.doc.images[i].mime_type.clone();
    declared
        .or_else(|| model.images.get(i)?.mime.clone())
        .or_else(|| {
            let format = image::guess_format(bytes).ok()?;
            Some(format.to_mime_type().to_owned())
        })
        .unwrap_or_else(|| "application/octet-stream".to_owned())
}

/// Buffers and image files become data URIs. The saver re-encodes a buffer's data URI
/// from its bytes, so only the scheme needs setting; an image's URI is written as it is.
/// What was never loaded (a missing file) keeps its URI, and the saver warns.
fn embed(model: &mut Model) {
    for i in 0..model.doc.buffers.len() {
        if model.buffer_missing(i).is_some() {
            continue;
        }
        model.doc.buffers[i].uri = Some("data:application/octet-stream;base64,".to_owned());
    }
    for i in 0..model.doc.images.len() {
        let Some(bytes) = model.images.get(i).and_then(|im| im.bytes.clone()) else {
            continue; // in a buffer view (which is now in a data URI), or never loaded
        };
        let mime = image_mime(model, i, &bytes);
        model.doc.images[i].uri = Some(lucent_scene::uri::data_uri(&mime, &bytes));
    }
}

/// Data-URI buffers become `.bin` files, and images in data URIs or buffer views become
/// image files. A buffer view that held an image stays (unreferenced) in its buffer.
fn extract(model: &mut Model) {
    for buffer in &mut model.doc.buffers {
        if buffer
            .uri
            .as_deref()
            .is_some_and(|u| u.starts_with("data:"))
        {
            buffer.uri = None; // the saver names it after the output
        }
    }
    for i in 0..model.doc.images.len() {
        let bytes = match model.doc.images[i].buffer_view {
            Some(view) => view_bytes(model, view.value()),
            None if model.doc.images[i]
                .uri
                .as_deref()
                .is_some_and(|u| u.starts_with("data:")) =>
            {
                model.images.get(i).and_then(|im| im.bytes.clone())
            }
            None => continue, // already a file
        };
        let Some(bytes) = bytes else { continue };
        let mime = image_mime(model, i, &bytes);
        let image = &mut model.doc.images[i];
        image.uri = Some(format!("image{i}.{}", file_extension(&mime)));
        image.buffer_view = None;
        image.mime_type = Some(mime);
        if let Some(loaded) = model.images.get_mut(i) {
            loaded.bytes = Some(bytes);
        }
    }
}

fn view_bytes(model: &Model, view: usize) -> Option<Vec<u8>> {
    let v = model.doc.buffer_views.get(view)?;
    let start = v.offset() as usize;
    let end = start.checked_add(v.byte_length as usize)?;
    Some(
        model
            .buffers
            .get(v.buffer.value())?
            .get(start..end)?
            .to_vec(),
    )
}

fn file_extension(mime: &str) -> &'static str {
    match mime {
        "image/png" => "png",
        "image/jpeg" => "jpg",
        "image/webp" => "webp",
        "image/ktx2" => "ktx2",
        _ => "bin",
    }
}
