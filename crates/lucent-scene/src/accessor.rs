//! Accessor decoding: float, normalized and integer components (KHR_mesh_quantization),
//! interleaved strides, matrix column padding, sparse substitution — with bounds checks
//! that turn a malformed file into an error instead of a panic. A view compressed with
//! `EXT_meshopt_compression`, and an accessor of a `KHR_draco_mesh_compression` primitive,
//! are read from their decoded bytes (`crate::codecs`).

use std::borrow::Cow;

use crate::codecs::{draco, meshopt};
use crate::doc::{self, ComponentType};

use crate::error::{Result, SceneError};
use crate::model::Model;

/// Elements an accessor without a buffer view may declare before we refuse to allocate them.
const MAX_SYNTHETIC_ELEMENTS: u64 = 1 << 28;

/// Where an accessor's elements lie and how they are encoded.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    pub component: ComponentType,
    pub normalized: bool,
    /// Components per element (1 for SCALAR … 16 for MAT4).
    pub components: usize,
    /// Rows of a matrix column (equals `components` for non-matrix types).
    pub rows: usize,
    pub count: usize,
    /// Where element 0 lies, when there is a buffer view.
    pub source: Option<Source>,
    pub stride: usize,
    /// Bytes between matrix columns (padding for 1- and 2-byte matrices).
    pub column_stride: usize,
}

/// The bytes an accessor's elements are read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bytes {
    /// Buffer `n` as loaded.
    Buffer(usize),
    /// The decoded bytes of compressed buffer view `n` (`EXT_meshopt_compression`).
    DecodedView(usize),
    /// Accessor `n`'s elements decoded from a Draco primitive (`KHR_draco_mesh_compression`),
    /// tightly packed.
    DecodedAccessor(usize),
}

/// Where element 0 of an accessor lies: its bytes, and the offset of the element in them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Source {
    pub bytes: Bytes,
    pub start: usize,
}

fn err(index: usize, problem: impl Into<String>) -> SceneError {
    SceneError::Accessor {
        index,
        problem: problem.into(),
    }
}

pub fn component_size(c: ComponentType) -> usize {
    c.size()
}

/// Checks an accessor's bounds against its buffer view and buffer, and returns its layout.
pub fn layout(model: &Model, index: usize) -> Result<Layout> {
    let acc = model
        .doc
        .accessors
        .get(index)
        .ok_or_else(|| err(index, "does not exist"))?;
    let component = acc.component_type;
    if acc.is_normalized() && matches!(component, ComponentType::F32 | ComponentType::U32) {
        return Err(err(
            index,
            "normalized is set on a float or 32-bit accessor",
        ));
    }
    let (components, rows) = acc.type_.dims().ok_or_else(|| {
        err(
            index,
            format!("type {:?} is not a glTF accessor type", acc.type_.name()),
        )
    })?;
    let cs = component_size(component);
    let columns = components / rows;
    let column_stride = if columns > 1 {
        (rows * cs).div_ceil(4) * 4
    } else {
        rows * cs
    };
    let element_size = column_stride * columns;
    // The last column's padding need not exist: the last element may end at its last byte.
    let read_size = column_stride * (columns - 1) + rows * cs;
    let count = acc.count as usize;
    let mut layout = Layout {
        component,
        normalized: acc.is_normalized(),
        components,
        rows,
        count,
        source: None,
        stride: element_size,
        column_stride,
    };
    // A Draco primitive's accessor reads the decoded bitstream, not its (fallback) view.
    let from_draco = draco::target(&model.doc, index).is_some();
    match acc.buffer_view {
        _ if from_draco => {
            layout.source = Some(Source {
                bytes: Bytes::DecodedAccessor(index),
                start: 0,
            });
        }
        None => {
            if acc.count > MAX_SYNTHETIC_ELEMENTS {
                return Err(err(index, format!("count {} is too large", acc.count)));
            }
        }
        Some(view_index) => {
            let (bytes, view_start, view_len, stride) = view_bounds(model, view_index.value())?;
            let stride = stride.unwrap_or(element_size);
            if stride < element_size {
                return Err(err(
                    index,
                    format!("byteStride {stride} is smaller than the element size {element_size}"),
                ));
            }
            let offset = acc.byte_offset.unwrap_or(0);
            if count > 0 {
                let end = offset
                    .checked_add((stride as u64).saturating_mul(count as u64 - 1))
                    .and_then(|v| v.checked_add(read_size as u64));
                if end.is_none_or(|e| e > view_len) {
                    return Err(err(
                        index,
                        format!(
                            "{count} elements of {element_size} bytes (stride {stride}) at offset {offset} exceed buffer view {} of {view_len} bytes",
                            view_index.value()
                        ),
                    ));
                }
            }
            layout.stride = stride;
            layout.source = Some(Source {
                bytes,
                start: (view_start + offset) as usize,
            });
        }
    }
    if let Some(sparse) = &acc.sparse {
        check_sparse(model, index, sparse, count, element_size)?;
    }
    Ok(layout)
}

/// The bytes a buffer view reads, where it starts in them, its length and stride, checked
/// against its buffer. A compressed view starts at 0 of its decoded bytes; its own range
/// still has to fit its (often placeholder) buffer, as the extension asks.
fn view_bounds(model: &Model, view_index: usize) -> Result<(Bytes, u64, u64, Option<usize>)> {
    let view_err = |problem: String| SceneError::BufferView {
        index: view_index,
        problem,
    };
    let view = model
        .doc
        .buffer_views
        .get(view_index)
        .ok_or_else(|| view_err("does not exist".into()))?;
    let buffer = view.buffer.value();
    let data = model
        .buffers
        .get(buffer)
        .ok_or_else(|| view_err(format!("refers to missing buffer {buffer}")))?;
    // A buffer whose bytes are unavailable is checked against its declared length here,
    // and refused where its bytes are read ([`require_bytes`]).
    let available = match model.buffer_missing(buffer) {
        Some(_) => model.doc.buffers.get(buffer).map_or(0, |b| b.byte_length),
        None => data.len() as u64,
    };
    let start = view.byte_offset.unwrap_or(0);
    let len = view.byte_length;
    if start.checked_add(len).is_none_or(|end| end > available) {
        return Err(view_err(format!(
            "bytes {start}..{} exceed buffer {buffer} of {available} bytes",
            start.saturating_add(len),
        )));
    }
    let stride = view.byte_stride.map(|s| s as usize);
    if let Some(s) = stride {
        if !(4..=252).contains(&s) || s % 4 != 0 {
            return Err(view_err(format!(
                "byteStride {s} is not a multiple of 4 in 4..=252"
            )));
        }
    }
    if meshopt::is_compressed(view) {
        return Ok((Bytes::DecodedView(view_index), 0, len, stride));
    }
    Ok((Bytes::Buffer(buffer), start, len, stride))
}

fn check_sparse(
    model: &Model,
    index: usize,
    sparse: &doc::Sparse,
    count: usize,
    element_size: usize,
) -> Result<()> {
    let n = sparse.count;
    if n > count as u64 {
        return Err(err(
            index,
            format!("sparse count {n} exceeds the accessor count {count}"),
        ));
    }
    let index_type = sparse.indices.component_type;
    let fits = |view: usize, offset: u64, bytes: u64, what: &str| -> Result<()> {
        let (_, _, len, _) = view_bounds(model, view)?;
        if offset.checked_add(bytes).is_none_or(|e| e > len) {
            return Err(err(
                index,
                format!("sparse {what} exceed buffer view {view}"),
            ));
        }
        Ok(())
    };
    fits(
        sparse.indices.buffer_view.value(),
        sparse.indices.byte_offset.unwrap_or(0),
        n * component_size(index_type) as u64,
        "indices",
    )?;
    fits(
        sparse.values.buffer_view.value(),
        sparse.values.byte_offset.unwrap_or(0),
        n * element_size as u64,
        "values",
    )?;
    Ok(())
}

#[inline]
fn decode_component(bytes: &[u8], c: ComponentType, normalized: bool) -> f32 {
    match c {
        ComponentType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        ComponentType::U8 => {
            let v = bytes[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I8 => {
            let v = bytes[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U32 => {
            let v = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            if normalized {
                (v as f64 / u32::MAX as f64) as f32
            } else {
                v as f32
            }
        }
    }
}

#[inline]
fn decode_integer(bytes: &[u8], c: ComponentType) -> u32 {
    match c {
        ComponentType::U8 => bytes[0] as u32,
        ComponentType::I8 => bytes[0] as i8 as u32,
        ComponentType::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        ComponentType::I16 => i16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        ComponentType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        ComponentType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as u32,
    }
}

/// Reads element `i` of an accessor whose elements start at `base` into `out`.
fn read_element<T>(
    data: &[u8],
    base: usize,
    l: &Layout,
    out: &mut Vec<T>,
    decode: impl Fn(&[u8]) -> T,
) {
    let cs = component_size(l.component);
    let columns = l.components / l.rows;
    for col in 0..columns {
        let col_start = base + col * l.column_stride;
        for row in 0..l.rows {
            let at = col_start + row * cs;
            out.push(decode(&data[at..at + cs]));
        }
    }
}

/// Why accessor `index`'s data cannot be read (it lies in a buffer whose bytes are
/// unavailable), if that is so.
pub fn unavailable(model: &Model, index: usize) -> Option<&str> {
    let acc = model.doc.accessors.get(index)?;
    if draco::target(&model.doc, index).is_some() {
        return draco::unavailable(model, index);
    }
    let sparse = acc
        .sparse
        .iter()
        .flat_map(|s| [s.indices.buffer_view, s.values.buffer_view]);
    acc.buffer_view
        .into_iter()
        .chain(sparse)
        .filter_map(|v| model.doc.buffer_views.get(v.value()))
        .find_map(|v| match meshopt::compressed(v) {
            // A compressed view reads the buffer its payload names, not its own.
            Some(Ok(c)) => model.buffer_missing(c.buffer as usize),
            _ => model.buffer_missing(v.buffer.value()),
        })
}

/// The bytes accessor `index` reads, or why they cannot be read.
fn require_bytes(model: &Model, index: usize, bytes: Bytes) -> Result<Cow<'_, [u8]>> {
    match bytes {
        Bytes::Buffer(buffer) => match model.buffer_missing(buffer) {
            Some(why) => Err(err(
                index,
                format!("reads buffer {buffer}, which is unavailable: {why}"),
            )),
            None => Ok(Cow::Borrowed(&model.buffers[buffer])),
        },
        Bytes::DecodedView(view) => match meshopt::view_bytes(model, view) {
            Some(Ok(bytes)) => Ok(bytes),
            Some(Err(why)) => Err(err(index, format!("reads buffer view {view}: {why}"))),
            None => Err(err(index, format!("buffer view {view} is not compressed"))),
        },
        Bytes::DecodedAccessor(a) => match draco::bytes(model, a) {
            Some(Ok(bytes)) => Ok(bytes),
            Some(Err(why)) => Err(err(index, why)),
            None => Err(err(index, "is not in a Draco primitive")),
        },
    }
}

fn read_with<T: Copy + Default>(
    model: &Model,
    index: usize,
    decode: impl Fn(&[u8], ComponentType) -> T + Copy,
) -> Result<(Vec<T>, usize)> {
    let l = layout(model, index)?;
    let mut out = Vec::with_capacity(l.count * l.components);
    match l.source {
        Some(Source { bytes, start }) => {
            let data = require_bytes(model, index, bytes)?;
            for i in 0..l.count {
                read_element(&data, start + i * l.stride, &l, &mut out, |b| {
                    decode(b, l.component)
                });
            }
        }
        None => out.resize(l.count * l.components, T::default()),
    }
    if let Some(sparse) = &model.doc.accessors[index].sparse {
        apply_sparse(model, index, sparse, &l, &mut out, decode)?;
    }
    Ok((out, l.components))
}

fn apply_sparse<T: Copy>(
    model: &Model,
    index: usize,
    sparse: &doc::Sparse,
    l: &Layout,
    out: &mut [T],
    decode: impl Fn(&[u8], ComponentType) -> T + Copy,
) -> Result<()> {
    let n = sparse.count as usize;
    let index_type = sparse.indices.component_type;
    let (ib, istart, _, _) = view_bounds(model, sparse.indices.buffer_view.value())?;
    let (vb, vstart, _, _) = view_bounds(model, sparse.values.buffer_view.value())?;
    let (ib, vb) = (
        require_bytes(model, index, ib)?,
        require_bytes(model, index, vb)?,
    );
    let istart = (istart + sparse.indices.byte_offset.unwrap_or(0)) as usize;
    let vstart = (vstart + sparse.values.byte_offset.unwrap_or(0)) as usize;
    let ics = component_size(index_type);
    let packed = Layout {
        stride: l.column_stride * (l.components / l.rows),
        ..*l
    };
    let mut element = Vec::with_capacity(l.components);
    for k in 0..n {
        let at = istart + k * ics;
        let target = decode_integer(&ib[at..at + ics], index_type) as usize;
        if target >= l.count {
            return Err(err(
                index,
                format!("sparse index {target} is out of range (count {})", l.count),
            ));
        }
        element.clear();
        read_element(
            &vb,
            vstart + k * packed.stride,
            &packed,
            &mut element,
            |b| decode(b, l.component),
        );
        out[target * l.components..(target + 1) * l.components].copy_from_slice(&element);
    }
    Ok(())
}

/// All components of an accessor as f32 (normalized integers mapped to [0,1] or [-1,1],
/// other integers converted as values), with the number of components per element.
pub fn read_f32(model: &Model, index: usize) -> Result<(Vec<f32>, usize)> {
    let normalized = is_normalized(model, index);
    read_with(model, index, move |b, c| decode_component(b, c, normalized))
}

fn is_normalized(model: &Model, index: usize) -> bool {
    model
        .doc
        .accessors
        .get(index)
        .is_some_and(|a| a.is_normalized())
}

/// All components of an accessor as u32 (for indices and joints).
pub fn read_u32(model: &Model, index: usize) -> Result<Vec<u32>> {
    read_with(model, index, decode_integer).map(|(v, _)| v)
}

/// Reads an accessor as fixed-size vectors, refusing one with another component count.
pub fn read_vecs<const N: usize>(model: &Model, index: usize) -> Result<Vec<[f32; N]>> {
    let (flat, comps) = read_f32(model, index)?;
    if comps != N {
        return Err(err(
            index,
            format!("has {comps} components per element, expected {N}"),
        ));
    }
    Ok(flat
        .chunks_exact(N)
        .map(|c| {
            let mut a = [0.0; N];
            a.copy_from_slice(c);
            a
        })
        .collect())
}

/// The element count of an accessor (0 when it does not exist).
pub fn count(model: &Model, index: usize) -> usize {
    model
        .doc
        .accessors
        .get(index)
        .map_or(0, |a| a.count as usize)
}
