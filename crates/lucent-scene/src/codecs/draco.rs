//! `KHR_draco_mesh_compression`: primitives whose attributes and indices are stored as one
//! Draco bitstream in a buffer view. Decoded at load with the pure-Rust `draco-core` decoder
//! ([`decode_all`]) into bytes per accessor — the accessors the primitive names, laid out
//! tightly in their own component type — which `accessor.rs` reads instead of the accessors'
//! (absent or fallback) buffer views. The document and buffers keep the bitstream, so saving
//! writes it unchanged. As for meshopt, the cache is keyed by what the document says (the
//! bitstream's bytes and the accessor's place in it), and a read it misses decodes anew.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};

use serde::Deserialize;

use crate::doc::{self, Accessor, ComponentType, Primitive, Root};
use crate::Model;

pub const KHR_DRACO_MESH_COMPRESSION: &str = "KHR_draco_mesh_compression";

/// The extension object of a primitive.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct DracoPrimitive {
    #[serde(deserialize_with = "doc::number::u32")]
    pub buffer_view: u32,
    /// glTF attribute name → Draco attribute unique id.
    pub attributes: BTreeMap<String, u32>,
}

/// The primitive's `KHR_draco_mesh_compression` object, if any (and whether well formed).
pub fn payload(prim: &Primitive) -> Option<Result<DracoPrimitive, serde_json::Error>> {
    crate::extensions::decode(&prim.extensions, KHR_DRACO_MESH_COMPRESSION)
}

/// What of a decoded Draco mesh an accessor holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    Indices,
    /// The attribute with this unique id.
    Attribute(u32),
}

/// Where in a Draco bitstream accessor `index` lies: the primitive's payload and the part,
/// from the first primitive that names the accessor in its Draco extension.
pub fn target(doc: &Root, index: usize) -> Option<(DracoPrimitive, Part)> {
    for prim in doc.meshes.iter().flat_map(|m| &m.primitives) {
        let Some(Ok(payload)) = payload(prim) else {
            continue;
        };
        if prim.indices.is_some_and(|i| i.value() == index) {
            return Some((payload, Part::Indices));
        }
        let named = prim.attributes.iter().find_map(|(name, a)| {
            (a.value() == index).then(|| payload.attributes.get(name).copied())?
        });
        if let Some(id) = named {
            return Some((payload, Part::Attribute(id)));
        }
    }
    None
}

/// The cache key of one accessor's decoded bytes: the bitstream's place, the part, and the
/// layout the accessor asks for.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct Key {
    buffer: usize,
    start: u64,
    len: u64,
    part: Part,
    component: ComponentType,
    components: usize,
}

/// Decoded bytes of the accessors Draco primitives name.
#[derive(Debug, Clone, Default)]
pub struct Decoded(HashMap<Key, Vec<u8>>);

/// The bitstream a payload names: its buffer, start and length, checked.
fn bitstream<'m>(model: &'m Model, payload: &DracoPrimitive) -> Result<(Key, &'m [u8]), String> {
    let v = payload.buffer_view as usize;
    let view = model
        .doc
        .buffer_views
        .get(v)
        .ok_or_else(|| format!("buffer view {v} does not exist"))?;
    let buffer = view.buffer.value();
    if let Some(why) = model.buffer_missing(buffer) {
        return Err(format!(
            "its data is in buffer {buffer}, which is unavailable: {why}"
        ));
    }
    let (start, len) = (view.offset(), view.byte_length);
    let bytes = model
        .buffers
        .get(buffer)
        .and_then(|b| b.get(start as usize..start.checked_add(len)? as usize))
        .ok_or_else(|| format!("buffer view {v} exceeds buffer {buffer}"))?;
    let key = Key {
        buffer,
        start,
        len,
        part: Part::Indices,
        component: ComponentType::U8,
        components: 0,
    };
    Ok((key, bytes))
}

/// Decodes a Draco bitstream into a mesh.
fn decode_mesh(bytes: &[u8]) -> Result<draco_core::Mesh, String> {
    let mut buffer = draco_core::DecoderBuffer::new(bytes);
    let mut mesh = draco_core::Mesh::new();
    draco_core::MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| format!("the Draco data does not decode ({e:?})"))?;
    Ok(mesh)
}

/// One accessor's elements from a decoded mesh, in the accessor's component type.
fn accessor_bytes(mesh: &draco_core::Mesh, part: Part, acc: &Accessor) -> Result<Vec<u8>, String> {
    let (components, rows) = acc.type_.dims().unwrap_or((1, 1));
    if rows != components {
        // Matrix columns may be padded; Draco data never is a matrix.
        return Err(format!(
            "a matrix accessor ({}) cannot hold Draco data",
            acc.type_.name()
        ));
    }
    let values: Vec<f64> = match part {
        Part::Indices => mesh
            .faces()
            .iter()
            .flat_map(|f| f.map(|p| f64::from(p.0)))
            .collect(),
        Part::Attribute(id) => {
            let att = mesh
                .attribute_by_unique_id(id)
                .ok_or_else(|| format!("the Draco data has no attribute {id}"))?;
            let n = att.num_components() as usize;
            if n != components {
                return Err(format!(
                    "Draco attribute {id} has {n} components, the accessor {components}"
                ));
            }
            let points = mesh.num_points();
            att.read_f32s(points, n)
                .into_iter()
                .map(f64::from)
                .collect()
        }
    };
    let count = values.len() / components.max(1);
    if count as u64 != acc.count {
        return Err(format!(
            "the Draco data has {count} elements, the accessor {}",
            acc.count
        ));
    }
    Ok(encode(&values, acc.component_type))
}

/// Values as little-endian components of type `c` (integers as they are: Draco keeps a
/// normalized attribute's integer values, which the accessor's `normalized` then maps).
fn encode(values: &[f64], c: ComponentType) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * c.size());
    for &v in values {
        match c {
            ComponentType::F32 => out.extend((v as f32).to_le_bytes()),
            ComponentType::U32 => out.extend((v as u32).to_le_bytes()),
            ComponentType::U16 => out.extend((v as u16).to_le_bytes()),
            ComponentType::I16 => out.extend((v as i16).to_le_bytes()),
            ComponentType::U8 => out.push(v as u8),
            ComponentType::I8 => out.push(v as i8 as u8),
        }
    }
    out
}

/// The key and bytes of accessor `index` of a Draco primitive, decoding `mesh` if needed.
fn decode_accessor(
    model: &Model,
    index: usize,
    payload: &DracoPrimitive,
    part: Part,
    mesh: &mut Option<draco_core::Mesh>,
) -> Result<(Key, Vec<u8>), String> {
    let acc = &model.doc.accessors[index];
    let (mut key, bytes) = bitstream(model, payload)?;
    key.part = part;
    key.component = acc.component_type;
    key.components = acc.type_.dims().map_or(1, |(c, _)| c);
    if mesh.is_none() {
        *mesh = Some(decode_mesh(bytes)?);
    }
    let mesh = mesh.as_ref().expect("decoded above");
    Ok((key, accessor_bytes(mesh, part, acc)?))
}

/// Decodes every Draco primitive of a loaded model (each bitstream once). Errors name the
/// primitive.
pub fn decode_all(model: &Model) -> crate::Result<Decoded> {
    let mut out = HashMap::new();
    for (m, mesh) in model.doc.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let err = |problem: String| crate::SceneError::Primitive {
                mesh: m,
                primitive: p,
                problem: format!("{KHR_DRACO_MESH_COMPRESSION}: {problem}"),
            };
            let payload = match payload(prim) {
                None => continue,
                Some(payload) => payload.map_err(|e| err(format!("malformed ({e})")))?,
            };
            let parts = prim
                .indices
                .map(|i| (i.value(), Part::Indices))
                .into_iter()
                .chain(prim.attributes.iter().filter_map(|(name, a)| {
                    Some((a.value(), Part::Attribute(*payload.attributes.get(name)?)))
                }));
            let mut decoded = None;
            for (a, part) in parts {
                if a >= model.doc.accessors.len() {
                    continue; // validation names the missing accessor
                }
                let (key, bytes) = decode_accessor(model, a, &payload, part, &mut decoded)
                    .map_err(|e| err(format!("accessor {a}: {e}")))?;
                out.insert(key, bytes);
            }
        }
    }
    Ok(Decoded(out))
}

/// The bytes of accessor `index` as its readers see them: `Some` (decoded, tightly packed)
/// when a Draco primitive names it, `None` otherwise.
pub fn bytes(model: &Model, index: usize) -> Option<Result<Cow<'_, [u8]>, String>> {
    let (payload, part) = target(&model.doc, index)?;
    let acc = model.doc.accessors.get(index)?;
    let key = bitstream(model, &payload).map(|(mut key, _)| {
        key.part = part;
        key.component = acc.component_type;
        key.components = acc.type_.dims().map_or(1, |(c, _)| c);
        key
    });
    if let Some(bytes) = key.as_ref().ok().and_then(|k| model.decoded_draco.0.get(k)) {
        return Some(Ok(Cow::Borrowed(bytes)));
    }
    let decoded = decode_accessor(model, index, &payload, part, &mut None).map(|(_, b)| b);
    Some(
        decoded
            .map(Cow::Owned)
            .map_err(|e| format!("{KHR_DRACO_MESH_COMPRESSION}: {e}")),
    )
}

/// Why a Draco primitive's data cannot be read (its bitstream's buffer is unavailable).
pub fn unavailable(model: &Model, index: usize) -> Option<&str> {
    let (payload, _) = target(&model.doc, index)?;
    let view = model.doc.buffer_views.get(payload.buffer_view as usize)?;
    model.buffer_missing(view.buffer.value())
}
