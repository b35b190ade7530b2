//! The `.glb` container: every buffer merged into the one BIN chunk (buffer views re-based),
//! and images that had URIs moved into buffer views of that chunk.

use crate::doc::{self, Index};
use serde_json::Value;

use super::{document, images, Prepared, SaveError};
use crate::codecs::meshopt;
use crate::model::ImageBytes;

const MAGIC: &[u8; 4] = b"glTF";
const VERSION: u32 = 2;
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;
const HEADER_LEN: usize = 12;
const CHUNK_HEADER_LEN: usize = 8;
/// Each merged buffer starts on this boundary. Offsets inside a buffer keep their alignment
/// modulo 16 — enough for every accessor (4 bytes) and for data that wants 16.
const BUFFER_ALIGN: usize = 16;
/// Embedded images start on this boundary (the spec asks 4 of every chunk and view start
/// that accessors may read; images get it too so that later data stays aligned).
const IMAGE_ALIGN: usize = 4;
const MESHOPT: &str = "EXT_meshopt_compression";

pub(super) struct Encoded {
    pub bytes: Vec<u8>,
    pub warnings: Vec<String>,
}

/// Builds the whole `.glb` file.
pub(super) fn encode(
    mut prepared: Prepared<'_>,
    images: &[ImageBytes],
) -> Result<Encoded, SaveError> {
    // An unavailable buffer is written as it was read; without a URI it would claim to be
    // the BIN chunk, which holds other data (or none) — except a meshopt fallback
    // placeholder, which has no data by design and is written after the BIN chunk.
    if let Some(b) = (0..prepared.doc.buffers.len()).find(|&b| {
        let buffer = &prepared.doc.buffers[b];
        prepared.unavailable.get(b) == Some(&true)
            && buffer.uri.is_none()
            && !meshopt::is_fallback(buffer)
    }) {
        return Err(SaveError::NotInGlb(b));
    }
    let (mut bin, kept_views) = merge_buffers(&mut prepared)?;
    embed_images(&mut prepared, images, &mut bin);
    set_buffers(&mut prepared, bin.len(), &kept_views);
    let json = document::to_bytes(&mut prepared.doc, prepared.loaded_extensions, false)?;
    Ok(Encoded {
        bytes: container(json, (!bin.is_empty()).then_some(bin))?,
        warnings: prepared.warnings,
    })
}

/// A buffer view of an unavailable buffer: (view, rank among the unavailable buffers).
type KeptView = (usize, usize);

/// Concatenates the buffers into one and points every buffer view into it — except views of
/// unavailable buffers, returned as (view, rank among the unavailable buffers): those buffers
/// stay separate, written as read.
fn merge_buffers(prepared: &mut Prepared<'_>) -> Result<(Vec<u8>, Vec<KeptView>), SaveError> {
    let total: usize = prepared
        .buffers
        .iter()
        .map(|b| b.len() + BUFFER_ALIGN)
        .sum();
    let mut bin = Vec::with_capacity(total);
    let mut starts = Vec::with_capacity(prepared.buffers.len());
    let mut padded = Vec::new();
    for (b, data) in prepared.buffers.iter().enumerate() {
        if prepared.unavailable.get(b) == Some(&true) {
            starts.push(0); // stays a buffer of its own: nothing is merged, nothing padded
            continue;
        }
        pad(&mut bin, BUFFER_ALIGN, 0);
        let start = bin.len();
        starts.push(start as u64);
        bin.extend_from_slice(data);
        // A buffer shorter than its byteLength (an error of the input, loaded with a
        // warning) is padded to it, so that views within it stay inside the BIN chunk. No
        // accessor reads those bytes: loading checked that.
        let declared = prepared.doc.buffers.get(b).map_or(0, |d| d.byte_length) as usize;
        if declared > data.len() {
            bin.resize(start + declared, 0);
            padded.push(format!(
                "buffer {b}: {} bytes beyond its data were written as zeros to reach its byteLength",
                declared - data.len()
            ));
        }
    }
    prepared.warnings.extend(padded);
    let unavailable = &prepared.unavailable;
    let rank = |b: usize| unavailable[..b].iter().filter(|u| **u).count();
    let mut kept_views = Vec::new();
    for (index, view) in prepared.doc.buffer_views.iter_mut().enumerate() {
        let start = *starts.get(view.buffer.value()).ok_or_else(|| {
            SaveError::Inconsistent(format!(
                "buffer view {index} refers to missing buffer {}",
                view.buffer.value()
            ))
        })?;
        if unavailable.get(view.buffer.value()) == Some(&true) {
            kept_views.push((index, rank(view.buffer.value())));
            continue;
        }
        let offset = view.offset().saturating_add(start);
        view.buffer = Index::new(0);
        view.byte_offset = (offset > 0).then_some(offset);
        if let Some(ext) = view.extensions.as_mut() {
            rebase_meshopt(ext.get_mut(MESHOPT), &starts);
        }
    }
    Ok((bin, kept_views))
}

/// `EXT_meshopt_compression` names its compressed source by buffer and offset of its own.
fn rebase_meshopt(ext: Option<&mut Value>, starts: &[u64]) {
    let Some(Value::Object(ext)) = ext else {
        return;
    };
    let Some(start) = ext
        .get("buffer")
        .and_then(Value::as_u64)
        .and_then(|b| starts.get(usize::try_from(b).ok()?))
    else {
        return;
    };
    let offset = ext
        .get("byteOffset")
        .and_then(Value::as_u64)
        .unwrap_or(0)
        .saturating_add(*start);
    ext.insert("buffer".into(), Value::from(0));
    ext.insert("byteOffset".into(), Value::from(offset));
}

/// Moves every image that has a URI and loaded bytes into a new buffer view.
fn embed_images(prepared: &mut Prepared<'_>, images: &[ImageBytes], bin: &mut Vec<u8>) {
    let none = ImageBytes::default();
    for (index, image) in prepared.doc.images.iter_mut().enumerate() {
        if image.buffer_view.is_some() || image.uri.is_none() {
            continue;
        }
        let loaded = images.get(index).unwrap_or(&none);
        let (Some(bytes), Some(mime)) = (&loaded.bytes, images::mime_type(image, loaded)) else {
            // Keeping the URI loses nothing: the image was never loaded (or its type is
            // unknown, and a buffer view needs one).
            prepared.warnings.push(format!(
                "image {index}: kept its URI (no loaded bytes or unknown type)"
            ));
            continue;
        };
        pad(bin, IMAGE_ALIGN, 0);
        let view = Index::push(
            &mut prepared.doc.buffer_views,
            doc::BufferView {
                buffer: Index::new(0),
                byte_length: bytes.len() as u64,
                byte_offset: (!bin.is_empty()).then_some(bin.len() as u64),
                ..Default::default()
            },
        );
        bin.extend_from_slice(bytes);
        image.buffer_view = Some(view);
        image.mime_type = Some(mime);
        image.uri = None;
    }
}

/// Leaves the BIN chunk as buffer 0 (keeping the first buffer's other properties), then the
/// unavailable buffers as they were read, with their views pointed at them.
fn set_buffers(prepared: &mut Prepared<'_>, len: usize, kept_views: &[KeptView]) {
    let doc = &mut prepared.doc;
    let buffers: Vec<doc::Buffer> = doc.buffers.drain(..).collect();
    let (unavailable, available): (Vec<_>, Vec<_>) = buffers
        .into_iter()
        .zip(prepared.unavailable.iter().chain(std::iter::repeat(&false)))
        .partition(|(_, u)| **u);
    if len > 0 {
        let mut first = available.into_iter().next().map(|(b, _)| b);
        // The BIN chunk holds the compressed data too: it cannot keep a fallback mark.
        if let Some(b) = first.as_mut() {
            if let Some(extensions) = b.extensions.as_mut() {
                extensions.remove(MESHOPT);
            }
            b.extensions.take_if(|e| e.is_empty());
        }
        doc.buffers.push(doc::Buffer {
            byte_length: len as u64,
            uri: None,
            ..first.unwrap_or_default()
        });
    }
    let base = doc.buffers.len();
    doc.buffers.extend(unavailable.into_iter().map(|(b, _)| b));
    for &(view, rank) in kept_views {
        doc.buffer_views[view].buffer = Index::new((base + rank) as u32);
    }
}

/// The header, the JSON chunk (padded with spaces) and the BIN chunk (padded with zeros).
fn container(mut json: Vec<u8>, bin: Option<Vec<u8>>) -> Result<Vec<u8>, SaveError> {
    pad(&mut json, 4, b' ');
    let mut bin = bin;
    if let Some(bin) = bin.as_mut() {
        pad(bin, 4, 0);
    }
    let bin_len = bin.as_ref().map_or(0, |b| CHUNK_HEADER_LEN + b.len());
    let total = HEADER_LEN + CHUNK_HEADER_LEN + json.len() + bin_len;
    let total32 = u32::try_from(total).map_err(|_| SaveError::TooLarge(total as u64))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    // Both chunk lengths are below `total`, which fits in u32.
    chunk(&mut out, CHUNK_JSON, &json);
    if let Some(bin) = &bin {
        chunk(&mut out, CHUNK_BIN, bin);
    }
    Ok(out)
}

fn chunk(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(data);
}

fn pad(bytes: &mut Vec<u8>, align: usize, fill: u8) {
    let len = bytes.len().div_ceil(align) * align;
    bytes.resize(len, fill);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn container_pads_chunks_and_records_the_total() {
        let glb = container(b"{}".to_vec(), Some(vec![1, 2, 3, 4, 5])).expect("small");
        assert_eq!(&glb[..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes([glb[8], glb[9], glb[10], glb[11]]) as usize,
            glb.len()
        );
        assert_eq!(&glb[12..16], &4u32.to_le_bytes());
        assert_eq!(&glb[20..24], b"{}  ");
        assert_eq!(&glb[24..28], &8u32.to_le_bytes());
        assert_eq!(&glb[32..], &[1, 2, 3, 4, 5, 0, 0, 0]);
    }

    #[test]
    fn merged_buffers_start_16_byte_aligned() {
        let doc: doc::Root = serde_json::from_str(
            r#"{"asset":{"version":"2.0"},
                "buffers":[{"byteLength":5},{"byteLength":8}],
                "bufferViews":[{"buffer":0,"byteLength":5},
                               {"buffer":1,"byteOffset":4,"byteLength":4}]}"#,
        )
        .expect("parses");
        let data: [&[u8]; 2] = [&[9; 5], &[1, 2, 3, 4, 5, 6, 7, 8]];
        let loaded = Default::default();
        let mut prepared = Prepared {
            doc,
            loaded_extensions: &loaded,
            unavailable: vec![false; 2],
            buffers: data
                .iter()
                .map(|d| std::borrow::Cow::Borrowed(*d))
                .collect(),
            warnings: Vec::new(),
        };
        let (bin, _) = merge_buffers(&mut prepared).expect("consistent");
        let view = &prepared.doc.buffer_views[1];
        assert_eq!((view.buffer.value(), view.byte_offset), (0, Some(20)));
        assert_eq!(&bin[20..24], &[5, 6, 7, 8]);
    }

    #[test]
    fn meshopt_sources_are_rebased() {
        let mut ext = serde_json::json!({"buffer": 1, "byteOffset": 8, "byteLength": 4});
        rebase_meshopt(Some(&mut ext), &[0, 32]);
        assert_eq!(ext["buffer"], 0);
        assert_eq!(ext["byteOffset"], 40);
    }
}
