//! Writing caller-supplied (generated) tangents as new TANGENT attributes. They go into one
//! new buffer of their own, so no existing byte offset moves.

use std::borrow::Cow;

use gltf::json::{
    self,
    accessor::{ComponentType, GenericComponentType, Type},
    buffer::Target,
    mesh::Semantic,
    validation::{Checked, USize64},
    Index,
};

use super::{GeneratedTangents, Prepared};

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
    prepared.doc.buffers.push(json::Buffer {
        byte_length: USize64::from(bytes.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    prepared.buffers.push(Cow::Owned(bytes));
}

/// Why `values` cannot become the primitive's TANGENT attribute, if it cannot.
fn fits(
    doc: &json::Root,
    mesh: usize,
    primitive: usize,
    values: &[[f32; 4]],
) -> Result<(), String> {
    let prim = doc
        .meshes
        .get(mesh)
        .and_then(|m| m.primitives.get(primitive))
        .ok_or("no such primitive")?;
    if prim
        .attributes
        .contains_key(&Checked::Valid(Semantic::Tangents))
    {
        return Err("it already has a TANGENT attribute".into());
    }
    let vertices = prim
        .attributes
        .get(&Checked::Valid(Semantic::Positions))
        .and_then(|a| doc.accessors.get(a.value()))
        .map(|a| a.count.0)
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
    doc: &mut json::Root,
    bytes: &mut Vec<u8>,
    buffer: usize,
    (mesh, primitive): (usize, usize),
    values: &[[f32; 4]],
) {
    let offset = bytes.len();
    bytes.extend(values.iter().flatten().flat_map(|c| c.to_le_bytes()));
    let view = Index::push(
        &mut doc.buffer_views,
        json::buffer::View {
            buffer: Index::new(buffer as u32),
            byte_length: USize64::from(bytes.len() - offset),
            byte_offset: (offset > 0).then(|| USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Checked::Valid(Target::ArrayBuffer)),
            extensions: None,
            extras: None,
        },
    );
    let accessor = Index::push(
        &mut doc.accessors,
        json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(values.len()),
            component_type: Checked::Valid(GenericComponentType(ComponentType::F32)),
            extensions: None,
            extras: None,
            type_: Checked::Valid(Type::Vec4),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        },
    );
    // `fits` checked that the primitive exists.
    if let Some(prim) = doc
        .meshes
        .get_mut(mesh)
        .and_then(|m| m.primitives.get_mut(primitive))
    {
        prim.attributes
            .insert(Checked::Valid(Semantic::Tangents), accessor);
    }
}
