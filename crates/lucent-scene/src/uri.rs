//! Resolving the URIs of buffers and images: `data:` URIs, percent-encoded and non-ASCII
//! relative paths, and the rule that a URI may not escape the model's folder.

use std::path::{Component, Path, PathBuf};

use base64::Engine as _;

use crate::error::{Result, SceneError};

/// Where the bytes of a URI come from.
pub enum UriTarget {
    /// Inline data, already decoded, with its declared MIME type.
    Data { mime: String, bytes: Vec<u8> },
    /// A file next to the model.
    File(PathBuf),
}

/// Parses `uri` relative to `base_dir`. Relative paths that leave `base_dir` (through `..`,
/// an absolute path or a symbolic link) are refused unless `allow_outside` is set.
/// A base64 `data:` URI of `bytes` with the given media type.
pub fn data_uri(media_type: &str, bytes: &[u8]) -> String {
    format!(
        "data:{media_type};base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

pub fn resolve(uri: &str, base_dir: &Path, allow_outside: bool) -> Result<UriTarget> {
    if let Some(rest) = uri.strip_prefix("data:") {
        return decode_data_uri(uri, rest);
    }
    if let Some((scheme, _)) = uri.split_once("://") {
        if !scheme.eq_ignore_ascii_case("file") {
            return Err(SceneError::RemoteUri {
                uri: uri.to_owned(),
            });
        }
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| SceneError::UriOutsideFolder {
            uri: uri.to_owned(),
        })?;
    let relative = Path::new(decoded.as_ref());
    let joined = base_dir.join(relative);
    if !allow_outside && !stays_inside(base_dir, relative, &joined) {
        return Err(SceneError::UriOutsideFolder {
            uri: uri.to_owned(),
        });
    }
    Ok(UriTarget::File(joined))
}

fn stays_inside(base_dir: &Path, relative: &Path, joined: &Path) -> bool {
    // Lexical check first: no absolute path, and `..` never climbs above the base.
    let mut depth: i64 = 0;
    for component in relative.components() {
        match component {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return false;
                }
            }
            Component::RootDir | Component::Prefix(_) => return false,
        }
    }
    // Then through symbolic links, where the file exists.
    match (base_dir.canonicalize(), joined.canonicalize()) {
        (Ok(base), Ok(target)) => target.starts_with(base),
        _ => true,
    }
}

fn decode_data_uri(uri: &str, rest: &str) -> Result<UriTarget> {
    let bad = |why: &str| SceneError::Buffer {
        index: usize::MAX,
        problem: format!("malformed data URI ({why}): {}", truncate(uri)),
    };
    let (header, payload) = rest.split_once(',').ok_or_else(|| bad("no comma"))?;
    let mut parts = header.split(';');
    let mime = parts.next().unwrap_or("").to_owned();
    let is_base64 = parts.any(|p| p.eq_ignore_ascii_case("base64"));
    let bytes = if is_base64 {
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim())
            .map_err(|_| bad("invalid base64"))?
    } else {
        percent_encoding::percent_decode_str(payload).collect()
    };
    Ok(UriTarget::Data { mime, bytes })
}

fn truncate(s: &str) -> String {
    if s.len() <= 48 {
        s.to_owned()
    } else {
        let cut = (0..=48).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
        format!("{}…", &s[..cut])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_uri_base64_and_plain() {
        let UriTarget::Data { mime, bytes } = resolve(
            "data:application/octet-stream;base64,AAEC",
            Path::new("."),
            false,
        )
        .unwrap() else {
            panic!("expected data")
        };
        assert_eq!(mime, "application/octet-stream");
        assert_eq!(bytes, vec![0, 1, 2]);
        let UriTarget::Data { bytes, .. } = resolve("data:,a%20b", Path::new("."), false).unwrap()
        else {
            panic!("expected data")
        };
        assert_eq!(bytes, b"a b");
    }

    #[test]
    fn percent_encoded_and_unicode_paths() {
        let base = Path::new("/models/x");
        let UriTarget::File(p) = resolve("my%20file%C3%A9.bin", base, false).unwrap() else {
            panic!()
        };
        assert_eq!(p, base.join("my fileé.bin"));
        let UriTarget::File(p) = resolve("süß/ü.png", base, false).unwrap() else {
            panic!()
        };
        assert_eq!(p, base.join("süß/ü.png"));
    }

    #[test]
    fn escaping_uris_are_refused_unless_allowed() {
        let base = Path::new("/models/x");
        for uri in [
            "../secret.bin",
            "/etc/passwd",
            "a/../../b.bin",
            "%2E%2E/b.bin",
        ] {
            assert!(
                matches!(
                    resolve(uri, base, false),
                    Err(SceneError::UriOutsideFolder { .. })
                ),
                "{uri} should be refused"
            );
        }
        // A remote URI is never fetched, allowed or not.
        for allow in [false, true] {
            assert!(matches!(
                resolve("http://example.invalid/a.bin", base, allow),
                Err(SceneError::RemoteUri { .. })
            ));
        }
        assert!(resolve("a/../b.bin", base, false).is_ok());
        assert!(resolve("../shared.bin", base, true).is_ok());
    }
}
