//! Writing caller-supplied (generated) tangents as new TANGENT attributes. They go into one
//! new buffer of their own, so no existing byte offset moves.

use std::borrow::Cow;

use crate::doc::{self, AccessorType, ComponentType, Index};

use super::{GeneratedTangents, Prepared};

/// `bufferView.target` of vertex data.
const ARRAY_BUFFER: u32 = 34962;

/// Adds a TANGENT accessor to every primitive of `tangents` that has none and whose vertex
/// count matches; the others are reported in `prepared.warnings`.
pub(super) fn append(prepared: &mut Prepared<'_>, tangents: &GeneratedTangents) {
    // Sorted, so that the same input always produces the same file.
    let mut keys: Vec<&(usize, usize)> = tangents.keys().collect();
    keys.sort_unstable();
    let buffer_index = prepared.doc.buffers.len();
    let mut bytes = Vec::new();
    for &(mesh, primitive) in keys {
        let Some(values) = tangents.get(&(mesh, primitive)) else {
            continue;
        };
        match fits(&prepared.doc, mesh, primitive, values) {
            Ok(()) => add_accessor(
                &mut prepared.doc,
                &mut bytes,
                buffer_index,
                (mesh, primitive),
                values,
            ),
            Err(why) => prepared.warnings.push(format!(
                "mesh {mesh} primitive {primitive}: generated tangents not written: {why}"
            )),
        }
    }
    if bytes.is_empty() {
        return;
    }
    prepared.doc.buffers.push(doc::Buffer {
        byte_length: bytes.len() as u64,
        ..Default::default()
    });
    prepared.buffers.push(Cow::Owned(bytes));
}

/// Why `values` cannot become the primitive's TANGENT attribute, if it cannot.
fn fits(doc: &doc::Root, mesh: usize, primitive: usize, values: &[[f32; 4]]) -> Result<(), String> {
    let prim = doc
        .meshes
        .get(mesh)
        .and_then(|m| m.primitives.get(primitive))
        .ok_or("no such primitive")?;
    if prim.attributes.contains_key("TANGENT") {
        return Err("it already has a TANGENT attribute".into());
    }
    let vertices = prim
        .attributes
        .get("POSITION")
        .and_then(|a| doc.accessors.get(a.value()))
        .map(|a| a.count)
        .ok_or("it has no POSITION accessor")?;
    if values.is_empty() || values.len() as u64 != vertices {
        return Err(format!(
            "{} tangents for {vertices} vertices (generation may have unwelded them)",
            values.len()
        ));
    }
    if values.iter().flatten().any(|c| !c.is_finite()) {
        return Err("a tangent is not finite".into());
    }
    Ok(())
}

fn add_accessor(
    doc: &mut doc::Root,
    bytes: &mut Vec<u8>,
    buffer: usize,
    (mesh, primitive): (usize, usize),
    values: &[[f32; 4]],
) {
    let offset = bytes.len();
    bytes.extend(values.iter().flatten().flat_map(|c| c.to_le_bytes()));
    let view = Index::push(
        &mut doc.buffer_views,
        doc::BufferView {
            buffer: Index::new(buffer as u32),
            byte_length: (bytes.len() - offset) as u64,
            byte_offset: (offset > 0).then_some(offset as u64),
            target: Some(ARRAY_BUFFER),
            ..Default::default()
        },
    );
    let accessor = Index::push(
        &mut doc.accessors,
        doc::Accessor {
            buffer_view: Some(view),
            count: values.len() as u64,
            component_type: ComponentType::F32,
            type_: AccessorType::Vec4,
            ..Default::default()
        },
    );
    // `fits` checked that the primitive exists.
    if let Some(prim) = doc
        .meshes
        .get_mut(mesh)
        .and_then(|m| m.primitives.get_mut(primitive))
    {
        prim.attributes.insert("TANGENT".to_owned(), accessor);
    }
}
