//! MIME types and file extensions of image bytes.

use crate::doc;

use crate::model::ImageBytes;

/// (MIME type, file extension, leading magic bytes) of the image formats glTF and its
/// extensions use.
const FORMATS: &[(&str, &str, &[u8])] = &[
    ("image/png", "png", b"\x89PNG\r\n\x1a\n"),
    ("image/jpeg", "jpg", b"\xFF\xD8\xFF"),
    ("image/ktx2", "ktx2", b"\xABKTX 20\xBB"),
    ("image/webp", "webp", b"RIFF"),
    ("image/vnd-ms.dds", "dds", b"DDS "),
];

/// The MIME type of image `index`: the document's, else the one that came with the data
/// URI, else one recognized from the bytes.
pub(super) fn mime_type(image: &doc::Image, bytes: &ImageBytes) -> Option<String> {
    image
        .mime_type
        .as_ref()
        .cloned()
        .or_else(|| bytes.mime.clone().filter(|m| m.starts_with("image/")))
        .or_else(|| sniff(bytes.bytes.as_deref()?).map(str::to_owned))
}

/// The MIME type the bytes' signature shows.
fn sniff(bytes: &[u8]) -> Option<&'static str> {
    FORMATS.iter().find_map(|&(mime, _, magic)| {
        let webp_ok = mime != "image/webp" || bytes.get(8..12) == Some(b"WEBP");
        (bytes.starts_with(magic) && webp_ok).then_some(mime)
    })
}

/// The file extension for a MIME type; `bin` for one we do not know.
pub(super) fn extension(mime: Option<&str>) -> &'static str {
    let mime = mime.map(str::to_ascii_lowercase);
    FORMATS
        .iter()
        .find(|(m, _, _)| Some(*m) == mime.as_deref())
        .map_or("bin", |&(_, ext, _)| ext)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_png_and_jpeg_and_names_extensions() {
        assert_eq!(sniff(b"\x89PNG\r\n\x1a\n...."), Some("image/png"));
        assert_eq!(sniff(b"\xFF\xD8\xFF\xE0"), Some("image/jpeg"));
        assert_eq!(sniff(b"RIFF\0\0\0\0WEBPVP8 "), Some("image/webp"));
        assert_eq!(sniff(b"RIFF\0\0\0\0WAVE"), None);
        assert_eq!(extension(Some("image/jpeg")), "jpg");
        assert_eq!(extension(Some("image/PNG")), "png");
        assert_eq!(extension(None), "bin");
    }
}
