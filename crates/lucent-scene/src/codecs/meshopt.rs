//! `EXT_meshopt_compression`: buffer views whose bytes are stored compressed with
//! meshoptimizer's codecs in another buffer. The document keeps the compressed form (saving
//! writes it unchanged); every reader asks [`view_bytes`], which hands out the decoded bytes.
//!
//! Decoding happens once at load ([`decode_all`]) into a cache keyed by the extension's
//! payload, so a read never depends on the cache being current: a payload it lacks (one an
//! edit brought in) is decoded on the spot.

use std::borrow::Cow;
use std::collections::HashMap;

use serde::Deserialize;

use crate::doc::{self, BufferView, Root};

pub const EXT_MESHOPT_COMPRESSION: &str = "EXT_meshopt_compression";

/// The largest element the attribute codec takes (the extension's limit).
const MAX_ATTRIBUTE_STRIDE: u32 = 256;

/// Which codec produced the bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Mode {
    Attributes,
    Triangles,
    Indices,
}

/// The transform applied after the attribute codec.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Filter {
    #[default]
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

/// The extension object of a compressed buffer view.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Compressed {
    #[serde(deserialize_with = "doc::number::u32")]
    pub buffer: u32,
    #[serde(default, deserialize_with = "doc::number::u64")]
    pub byte_offset: u64,
    #[serde(deserialize_with = "doc::number::u64")]
    pub byte_length: u64,
    #[serde(deserialize_with = "doc::number::u32")]
    pub byte_stride: u32,
    #[serde(deserialize_with = "doc::number::u64")]
    pub count: u64,
    pub mode: Mode,
    #[serde(default)]
    pub filter: Filter,
}

/// The view's `EXT_meshopt_compression` object, if it has one (and whether well formed).
pub fn compressed(view: &BufferView) -> Option<Result<Compressed, serde_json::Error>> {
    crate::extensions::decode(&view.extensions, EXT_MESHOPT_COMPRESSION)
}

/// Whether the view's bytes are compressed (its readers take [`view_bytes`]).
pub fn is_compressed(view: &BufferView) -> bool {
    doc::extension(&view.extensions, EXT_MESHOPT_COMPRESSION).is_some()
}

/// Whether a buffer is marked as a fallback: only compressed views reference it, so its
/// bytes (often absent) are never read.
pub fn is_fallback(buffer: &doc::Buffer) -> bool {
    doc::extension(&buffer.extensions, EXT_MESHOPT_COMPRESSION)
        .and_then(|e| e.get("fallback"))
        .and_then(doc::Value::as_bool)
        .unwrap_or(false)
}

/// Whether any buffer view of the document is compressed.
pub fn in_use(doc: &Root) -> bool {
    doc.buffer_views.iter().any(is_compressed)
}

/// The extension's rules on the payload and its parent view.
pub fn check(c: &Compressed, view: &BufferView) -> Result<(), String> {
    check_mode(c)?;
    let stride = c.byte_stride;
    if u64::from(stride).checked_mul(c.count) != Some(view.byte_length) {
        return Err(format!(
            "{} elements of {stride} bytes do not fill the view's {} bytes",
            c.count, view.byte_length
        ));
    }
    match view.byte_stride {
        Some(s) if s != stride => Err(format!(
            "byteStride {stride} differs from the view's byteStride {s}"
        )),
        _ => Ok(()),
    }
}

/// What each mode and filter allows of the stride and count.
fn check_mode(c: &Compressed) -> Result<(), String> {
    let stride = c.byte_stride;
    match c.mode {
        Mode::Attributes
            if stride == 0 || !stride.is_multiple_of(4) || stride > MAX_ATTRIBUTE_STRIDE =>
        {
            return Err(format!(
                "ATTRIBUTES byteStride {stride} is not a multiple of 4 in 4..=256"
            ))
        }
        Mode::Triangles if !c.count.is_multiple_of(3) => {
            return Err(format!(
                "TRIANGLES count {} is not a multiple of 3",
                c.count
            ))
        }
        Mode::Triangles | Mode::Indices if stride != 2 && stride != 4 => {
            return Err(format!("index byteStride {stride} is neither 2 nor 4"))
        }
        Mode::Triangles | Mode::Indices if c.filter != Filter::None => {
            return Err(format!("index data has filter {:?}", c.filter))
        }
        _ => {}
    }
    match c.filter {
        Filter::Octahedral if stride != 4 && stride != 8 => {
            Err(format!("OCTAHEDRAL byteStride {stride} is neither 4 nor 8"))
        }
        Filter::Quaternion if stride != 8 => {
            Err(format!("QUATERNION byteStride {stride} is not 8"))
        }
        _ => Ok(()),
    }
}

/// The compressed bytes a payload names, from the document's buffers.
fn source<'a>(
    c: &Compressed,
    buffers: &'a [Vec<u8>],
    why_missing: Option<&str>,
) -> Result<&'a [u8], String> {
    let b = c.buffer as usize;
    if let Some(why) = why_missing {
        return Err(format!(
            "its compressed data is in buffer {b}, which is unavailable: {why}"
        ));
    }
    let data = buffers
        .get(b)
        .ok_or_else(|| format!("its compressed data is in buffer {b}, which does not exist"))?;
    let end = c.byte_offset.checked_add(c.byte_length);
    end.filter(|&e| e <= data.len() as u64)
        .map(|e| &data[c.byte_offset as usize..e as usize])
        .ok_or_else(|| {
            format!(
                "compressed bytes {}..{} exceed buffer {b} of {} bytes",
                c.byte_offset,
                c.byte_offset.saturating_add(c.byte_length),
                data.len()
            )
        })
}

/// Decodes one payload's compressed bytes into `count × byteStride` bytes. The payload must
/// have passed [`check`]: meshoptimizer asserts on strides outside its limits.
pub fn decode(c: &Compressed, encoded: &[u8]) -> Result<Vec<u8>, String> {
    let count = usize::try_from(c.count).map_err(|_| "count is too large".to_owned())?;
    let stride = c.byte_stride as usize;
    let bytes = match (c.mode, stride) {
        (Mode::Attributes, _) => {
            let mut bytes = attributes(encoded, count, stride)?;
            filter(c.filter, stride, &mut bytes);
            bytes
        }
        (Mode::Triangles, 2) => to_bytes(
            meshopt::decode_index_buffer::<u16>(encoded, count),
            u16::to_le_bytes,
        )?,
        (Mode::Triangles, _) => to_bytes(
            meshopt::decode_index_buffer::<u32>(encoded, count),
            u32::to_le_bytes,
        )?,
        (Mode::Indices, 2) => to_bytes(
            meshopt::decode_index_sequence::<u16>(encoded, count),
            u16::to_le_bytes,
        )?,
        (Mode::Indices, _) => to_bytes(
            meshopt::decode_index_sequence::<u32>(encoded, count),
            u32::to_le_bytes,
        )?,
    };
    Ok(bytes)
}

fn to_bytes<T: Copy, const N: usize>(
    decoded: meshopt::Result<Vec<T>>,
    le: fn(T) -> [u8; N],
) -> Result<Vec<u8>, String> {
    let values = decoded.map_err(|e| format!("the compressed indices do not decode ({e})"))?;
    Ok(values.into_iter().flat_map(le).collect())
}

/// One element of `N` bytes, the unit the attribute codec decodes into.
#[derive(Clone, Copy)]
struct Element<const N: usize>([u8; N]);

impl<const N: usize> Default for Element<N> {
    fn default() -> Self {
        Element([0; N])
    }
}

fn attributes_of<const N: usize>(encoded: &[u8], count: usize) -> Result<Vec<u8>, String> {
    let elements = meshopt::decode_vertex_buffer::<Element<N>>(encoded, count)
        .map_err(|e| format!("the compressed attributes do not decode ({e})"))?;
    Ok(elements.into_iter().flat_map(|e| e.0).collect())
}

/// The attribute codec for each stride it allows (multiples of 4 up to 256): the safe
/// wrapper takes the element size from a type.
fn attributes(encoded: &[u8], count: usize, stride: usize) -> Result<Vec<u8>, String> {
    macro_rules! strides {
        ($($n:literal)*) => {
            match stride {
                $($n => attributes_of::<$n>(encoded, count),)*
                _ => Err(format!("byteStride {stride} is not a multiple of 4 in 4..=256")),
            }
        };
    }
    strides!(4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108
        112 116 120 124 128 132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192 196
        200 204 208 212 216 220 224 228 232 236 240 244 248 252 256)
}

/// Applies a filter in place to decoded attribute bytes (`stride` already checked). The
/// filters work on native-endian integers, as meshoptimizer writes them.
fn filter(filter: Filter, stride: usize, bytes: &mut [u8]) {
    match (filter, stride) {
        (Filter::None, _) => {}
        (Filter::Octahedral, 4) => in_place::<[i8; 4]>(bytes, meshopt::decode_filter_oct),
        (Filter::Octahedral, _) => in_place::<[i16; 4]>(bytes, meshopt::decode_filter_oct),
        (Filter::Quaternion, _) => in_place::<[i16; 4]>(bytes, meshopt::decode_filter_quat),
        // Each 32-bit component decodes alone, so one-word elements serve every stride.
        (Filter::Exponential, _) => in_place::<[u32; 1]>(bytes, meshopt::decode_filter_exp),
    }
}

/// Runs a filter over `bytes` seen as elements of type `E` (copied out, so alignment does
/// not matter, and back).
fn in_place<E: bytemuck::Pod>(bytes: &mut [u8], f: impl FnOnce(&mut [E])) {
    let mut elements: Vec<E> = bytemuck::pod_collect_to_vec(bytes);
    f(&mut elements);
    bytes.copy_from_slice(bytemuck::cast_slice(&elements));
}

/// Decoded bytes of compressed buffer views, keyed by their payload.
#[derive(Debug, Clone, Default)]
pub struct Decoded(HashMap<Compressed, Vec<u8>>);

/// Checks and decodes every compressed view of the document. Errors name the view.
pub fn decode_all(
    doc: &Root,
    buffers: &[Vec<u8>],
    missing: &[Option<String>],
) -> crate::Result<Decoded> {
    let mut out = HashMap::new();
    for (index, view) in doc.buffer_views.iter().enumerate() {
        let Some(c) = compressed(view) else { continue };
        let (c, bytes) = decode_one(doc, view, c, buffers, missing).map_err(|problem| {
            crate::SceneError::BufferView {
                index,
                problem: format!("{EXT_MESHOPT_COMPRESSION}: {problem}"),
            }
        })?;
        out.insert(c, bytes);
    }
    Ok(Decoded(out))
}

fn decode_one(
    doc: &Root,
    view: &BufferView,
    c: Result<Compressed, serde_json::Error>,
    buffers: &[Vec<u8>],
    missing: &[Option<String>],
) -> Result<(Compressed, Vec<u8>), String> {
    let c = c.map_err(|e| format!("malformed ({e})"))?;
    check(&c, view)?;
    if doc.buffers.get(c.buffer as usize).is_some_and(is_fallback) {
        return Err(format!(
            "its compressed data is in buffer {}, a fallback buffer",
            c.buffer
        ));
    }
    let why = missing.get(c.buffer as usize).and_then(Option::as_deref);
    let bytes = decode(&c, source(&c, buffers, why)?)?;
    Ok((c, bytes))
}

impl Decoded {
    fn get(&self, c: &Compressed) -> Option<&[u8]> {
        self.0.get(c).map(Vec::as_slice)
    }
}

/// The bytes of buffer view `index` as its readers see them: `Some` (decoded) when the view
/// is compressed, `None` when it is not (the reader takes the view's range of its buffer).
pub fn view_bytes(model: &crate::Model, index: usize) -> Option<Result<Cow<'_, [u8]>, String>> {
    let view = model.doc.buffer_views.get(index)?;
    let decoded = compressed(view)?
        .map_err(|e| format!("malformed ({e})"))
        .and_then(|c| {
            check(&c, view)?;
            if let Some(bytes) = model.decoded_views.get(&c) {
                return Ok(Cow::Borrowed(bytes));
            }
            let why = model.buffer_missing(c.buffer as usize);
            Ok(Cow::Owned(decode(&c, source(&c, &model.buffers, why)?)?))
        })
        .map_err(|problem| format!("{EXT_MESHOPT_COMPRESSION}: {problem}"));
    Some(decoded)
}
