//! `KHR_draco_mesh_compression`: primitives whose attributes and indices are stored as one
//! Draco bitstream. Lucent does not decode Draco yet (see [`WHY_NOT`]; the pure-Rust
//! `draco-core` crate is the candidate decoder): a file that requires the extension is
//! refused with that reason; a file that only uses it must give each compressed primitive
//! uncompressed accessors (the extension's fallback), which Lucent reads, keeping the Draco
//! data unchanged for saving. A primitive without that fallback is refused at load
//! ([`check_fallback`]) rather than drawn from accessors that have no data.

use crate::doc::{self, Primitive, Root};

pub const KHR_DRACO_MESH_COMPRESSION: &str = "KHR_draco_mesh_compression";

/// Why a file that requires the extension is refused.
pub const WHY_NOT: &str = "Lucent has no Draco decoder; a file that lists it only in extensionsUsed loads from each primitive's uncompressed fallback accessors";

/// Whether a primitive carries Draco-compressed geometry.
pub fn is_compressed(prim: &Primitive) -> bool {
    doc::extension(&prim.extensions, KHR_DRACO_MESH_COMPRESSION).is_some()
}

/// A Draco primitive's fallback: every attribute accessor (and the index accessor, when
/// there is one) must have a buffer view, since Lucent reads those and not the bitstream.
pub fn check_fallback(doc: &Root, prim: &Primitive) -> Result<(), String> {
    if !is_compressed(prim) {
        return Ok(());
    }
    let accessors = prim
        .attributes
        .iter()
        .map(|(name, a)| (name.as_str(), a.value()))
        .chain(prim.indices.map(|i| ("indices", i.value())));
    for (name, a) in accessors {
        let has_data = doc
            .accessors
            .get(a)
            .is_none_or(|acc| acc.buffer_view.is_some());
        if !has_data {
            return Err(format!(
                "{KHR_DRACO_MESH_COMPRESSION}: accessor {a} ({name}) has no uncompressed data, and {WHY_NOT}"
            ));
        }
    }
    Ok(())
}
