//! The JSON text of the document being saved.

use std::collections::BTreeSet;

use crate::doc;

use super::{update_extension_lists, SaveError};

/// Brings the extension lists up to date and serializes the document. The document types
/// write exactly what they hold, so no clean-up of the JSON is needed.
pub(super) fn to_bytes(
    doc: &mut doc::Root,
    loaded_extensions: &BTreeSet<String>,
    pretty: bool,
) -> Result<Vec<u8>, SaveError> {
    update_extension_lists(doc, loaded_extensions)?;
    Ok(if pretty {
        serde_json::to_vec_pretty(&*doc)?
    } else {
        serde_json::to_vec(&*doc)?
    })
}
