//! The `.gltf` container: the JSON document plus resource files beside it. What came from
//! a file keeps its relative name; what was a data URI stays a data URI; a buffer that had
//! no URI (a GLB's binary chunk) becomes `<stem>.bin` (or `<stem>_<i>.bin`); images in
//! buffer views stay there. No two outputs share a name.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use percent_encoding::{utf8_percent_encode, AsciiSet, NON_ALPHANUMERIC};

use super::{document, images, Prepared, SaveError, SaveOptions};
use crate::model::ImageBytes;

/// Characters percent-encoded in a URI path segment: all but RFC 3986's unreserved ones.
/// Non-ASCII characters are encoded as their UTF-8 bytes.
const SEGMENT: &AsciiSet = &NON_ALPHANUMERIC
    .remove(b'-')
    .remove(b'.')
    .remove(b'_')
    .remove(b'~');

/// A `.gltf` document and the files it refers to.
#[derive(Debug, Clone)]
pub struct GltfFiles<'a> {
    /// The JSON document.
    pub json: Vec<u8>,
    /// The buffer and image files, by path relative to the document.
    pub resources: Vec<Resource<'a>>,
    /// See [`super::Saved::warnings`].
    pub warnings: Vec<String>,
}

/// One file beside a `.gltf` document.
#[derive(Debug, Clone)]
pub struct Resource<'a> {
    /// The path relative to the document, `/`-separated and not percent-encoded.
    pub path: String,
    pub bytes: Cow<'a, [u8]>,
}

impl Resource<'_> {
    /// [`Resource::path`] as a relative file-system path.
    pub fn relative_path(&self) -> PathBuf {
        self.path.split('/').collect()
    }
}

/// Builds the document and its resources. `model_name` is the document's own file name,
/// which no resource may take.
pub(super) fn encode<'a>(
    mut prepared: Prepared<'a>,
    images: &'a [ImageBytes],
    stem: &str,
    model_name: &str,
    options: &SaveOptions,
) -> Result<GltfFiles<'a>, SaveError> {
    let mut names = Names::default();
    names.claim(model_name, None);
    let mut resources = buffer_files(&mut prepared, stem, &mut names);
    resources.extend(image_files(&mut prepared, images, stem, &mut names));
    // A file a buffer and an image share is written once.
    let mut seen = std::collections::HashSet::new();
    resources.retain(|r| seen.insert(r.path.clone()));
    let json = document::to_bytes(
        &mut prepared.doc,
        prepared.loaded_extensions,
        options.pretty_json,
    )?;
    Ok(GltfFiles {
        json,
        resources,
        warnings: prepared.warnings,
    })
}

/// One file per buffer that came from a file or from no URI; data URIs are written back as
/// data URIs of the same media type.
fn buffer_files<'a>(
    prepared: &mut Prepared<'a>,
    stem: &str,
    names: &mut Names<'a>,
) -> Vec<Resource<'a>> {
    let several = prepared.buffers.len() > 1;
    let buffers = std::mem::take(&mut prepared.buffers);
    let mut out = Vec::with_capacity(buffers.len());
    for (index, (buffer, bytes)) in prepared.doc.buffers.iter_mut().zip(buffers).enumerate() {
        if prepared.unavailable.get(index) == Some(&true) {
            prepared.warnings.push(format!(
                "buffer {index}: its bytes were never loaded, so it is written as it was read"
            ));
            continue;
        }
        // A byteLength beyond the bytes there are (an error of the input, which loads with
        // a warning) is kept, so that buffer views within it stay valid on reload.
        buffer.byte_length = buffer.byte_length.max(bytes.len() as u64);
        if let Some(media) = buffer.uri.as_deref().and_then(data_uri_media_type) {
            buffer.uri = Some(crate::uri::data_uri(media, &bytes));
            continue;
        }
        let wanted = buffer
            .uri
            .as_deref()
            .and_then(kept_name)
            .unwrap_or_else(|| {
                if several {
                    format!("{stem}_{index}.bin")
                } else {
                    format!("{stem}.bin")
                }
            });
        // A buffer and an image may be one file (the same bytes): they keep sharing it.
        let shared = match &bytes {
            Cow::Borrowed(b) => Some(*b),
            Cow::Owned(_) => None,
        };
        let name = names.claim(&wanted, shared);
        buffer.uri = Some(encode_uri(&name));
        if !out.iter().any(|r: &Resource<'_>| r.path == name) {
            out.push(Resource { path: name, bytes });
        }
    }
    out
}

/// The media type of a `data:` URI (`application/octet-stream` when it names none).
fn data_uri_media_type(uri: &str) -> Option<&str> {
    let rest = uri.strip_prefix("data:")?;
    let header = rest.split(',').next()?;
    let media = header.split(';').next().unwrap_or("");
    Some(if media.is_empty() {
        "application/octet-stream"
    } else {
        media
    })
}

/// One file per image that has a URI and loaded bytes; images sharing a file and its bytes
/// keep sharing it.
fn image_files<'a>(
    prepared: &mut Prepared<'a>,
    images: &'a [ImageBytes],
    stem: &str,
    names: &mut Names<'a>,
) -> Vec<Resource<'a>> {
    let mut out = Vec::new();
    for (index, image) in prepared.doc.images.iter_mut().enumerate() {
        let Some(uri) = image.uri.as_deref() else {
            continue; // in a buffer view: it stays there
        };
        if uri.starts_with("data:") {
            continue; // embedded: images are never edited, so the URI is written as read
        }
        let loaded = images.get(index);
        let Some(bytes) = loaded.and_then(|l| l.bytes.as_deref()) else {
            prepared.warnings.push(format!(
                "image {index}: its bytes were never loaded, so it keeps the URI {uri:?}"
            ));
            continue;
        };
        let wanted = kept_name(uri).unwrap_or_else(|| {
            let mime = loaded.and_then(|l| images::mime_type(image, l));
            format!("{stem}_image{index}.{}", images::extension(mime.as_deref()))
        });
        let name = names.claim(&wanted, Some(bytes));
        image.uri = Some(encode_uri(&name));
        if !out.iter().any(|r: &Resource<'_>| r.path == name) {
            out.push(Resource {
                path: name,
                bytes: Cow::Borrowed(bytes),
            });
        }
    }
    out
}

/// The relative file name a file URI names, normalized (`./a.png` → `a.png`). A URI that
/// climbs out of the folder (allowed only with `allow_outside_uris`) keeps just its file
/// name, so saving never writes outside the output folder. `None` for data URIs.
fn kept_name(uri: &str) -> Option<String> {
    if uri.starts_with("data:") {
        return None;
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .ok()?;
    let path = Path::new(decoded.as_ref());
    let file_name = || path.file_name()?.to_str().map(str::to_owned);
    if decoded.contains("://") {
        return file_name(); // `file://` URLs: absolute, so only the name is kept
    }
    let mut parts = Vec::new();
    for component in path.components() {
        match component {
            Component::Normal(part) => parts.push(part.to_str()?),
            Component::CurDir => {}
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return file_name();
            }
        }
    }
    (!parts.is_empty()).then(|| parts.join("/"))
}

/// A relative path as a URI: each segment percent-encoded.
fn encode_uri(path: &str) -> String {
    path.split('/')
        .map(|segment| utf8_percent_encode(segment, SEGMENT).to_string())
        .collect::<Vec<_>>()
        .join("/")
}

/// The output names taken so far. Names compare case-insensitively, since the folder may
/// live on a file system that does.
#[derive(Default)]
struct Names<'b> {
    /// Lower-cased name → the name as written, and the image bytes written there (`None`
    /// for other files).
    taken: HashMap<String, (String, Option<&'b [u8]>)>,
}

impl<'b> Names<'b> {
    /// Takes `wanted`, or `wanted` with `_2`, `_3`… before its extension when another
    /// output has it. An image whose bytes equal those already written under the name
    /// shares that file.
    fn claim(&mut self, wanted: &str, bytes: Option<&'b [u8]>) -> String {
        let (base, ext) = split_extension(wanted);
        let mut candidate = wanted.to_owned();
        let mut n = 1;
        loop {
            match self.taken.get(&candidate.to_lowercase()) {
                None => {
                    self.taken
                        .insert(candidate.to_lowercase(), (candidate.clone(), bytes));
                    return candidate;
                }
                Some((existing, Some(written))) if bytes == Some(*written) => {
                    return existing.clone();
                }
                Some(_) => {
                    n += 1;
                    candidate = format!("{base}_{n}{ext}");
                }
            }
        }
    }
}

/// `dir/name.ext` → (`dir/name`, `.ext`); the extension is only looked for in the last
/// segment.
fn split_extension(name: &str) -> (&str, &str) {
    let last = name.rfind('/').map_or(0, |i| i + 1);
    match name[last..].rfind('.') {
        Some(dot) if dot > 0 => name.split_at(last + dot),
        _ => (name, ""),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_are_percent_encoded_per_segment() {
        assert_eq!(
            encode_uri("textures/my file é.png"),
            "textures/my%20file%20%C3%A9.png"
        );
        assert_eq!(encode_uri("a#b%c.bin"), "a%23b%25c.bin");
        assert_eq!(encode_uri("süß_ü~-.png"), "s%C3%BC%C3%9F_%C3%BC~-.png");
    }

    #[test]
    fn kept_names_are_normalized_and_stay_inside() {
        assert_eq!(kept_name("./a%20b.png").as_deref(), Some("a b.png"));
        assert_eq!(kept_name("tex/%C3%A9.png").as_deref(), Some("tex/é.png"));
        assert_eq!(kept_name("../shared/x.png").as_deref(), Some("x.png"));
        assert_eq!(kept_name("file:///abs/y.png").as_deref(), Some("y.png"));
        assert_eq!(kept_name("data:image/png;base64,AAAA"), None);
    }

    #[test]
    fn names_never_collide() {
        let mut names = Names::default();
        assert_eq!(names.claim("m.gltf", None), "m.gltf");
        assert_eq!(names.claim("m.bin", None), "m.bin");
        assert_eq!(names.claim("M.bin", Some(b"x")), "M_2.bin");
        assert_eq!(names.claim("t/a.png", Some(b"x")), "t/a.png");
        assert_eq!(
            names.claim("T/A.png", Some(b"x")),
            "t/a.png",
            "same bytes share"
        );
        assert_eq!(names.claim("t/a.png", Some(b"y")), "t/a_2.png");
        assert_eq!(names.claim("noext", None), "noext");
        assert_eq!(names.claim("noext", None), "noext_2");
    }
}
