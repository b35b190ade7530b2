//! `lucent validate FILE`: Lucent's own checks (what loading and flattening verify) as a
//! report of issues with severities and JSON pointers; exit code 1 when there is an error.
//!
//! Loading stops at the first error, so a report holds at most one error, and every warning
//! that loading gave before it.

use std::path::PathBuf;

use anyhow::{bail, Result};
use lucent_scene::{LoadOptions, Scene, SceneError};
use serde_json::json;

#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// glTF file (.gltf or .glb).
    pub file: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Allow buffer and image URIs that point outside the file's folder.
    #[arg(long)]
    pub allow_outside_uris: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Severity {
    Error,
    Warning,
}

impl Severity {
    fn name(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

struct Issue {
    severity: Severity,
    /// A JSON pointer (RFC 6901) into the document, where the problem has a place.
    pointer: Option<String>,
    message: String,
}

pub fn run(args: &ValidateArgs) -> Result<()> {
    let issues = check(args);
    let errors = issues
        .iter()
        .filter(|i| i.severity == Severity::Error)
        .count();
    let file = args.file.display().to_string();
    if args.json {
        println!("{}", report_json(&file, &issues));
    } else {
        print!("{}", report_text(&file, &issues));
    }
    if errors > 0 {
        bail!("{file}: not valid");
    }
    Ok(())
}

/// Loads and flattens the file, collecting what went wrong.
fn check(args: &ValidateArgs) -> Vec<Issue> {
    let options = LoadOptions {
        allow_outside_uris: args.allow_outside_uris,
    };
    let (warnings, error) = match lucent_scene::load(&args.file, &options) {
        Err(e) => (Vec::new(), Some(e)),
        Ok(model) => {
            let warnings = model.warnings.clone();
            (warnings, Scene::new(model).err())
        }
    };
    let mut issues: Vec<Issue> = warnings
        .into_iter()
        .map(|message| Issue {
            severity: Severity::Warning,
            pointer: pointer_of_message(&message),
            message,
        })
        .collect();
    if let Some(e) = error {
        issues.push(Issue {
            severity: Severity::Error,
            pointer: pointer(&e),
            message: e.to_string(),
        });
    }
    issues
}

/// Where in the document an error lies, from the object its variant names.
fn pointer(e: &SceneError) -> Option<String> {
    use SceneError::*;
    Some(match e {
        Schema { path, .. } => schema_pointer(path),
        Asset(_) => "/asset".into(),
        Extension { name, .. } => format!("/extensions/{name}"),
        UnsupportedExtension { .. } => "/extensionsRequired".into(),
        Buffer { index, .. } => format!("/buffers/{index}"),
        Image { index, .. } => format!("/images/{index}"),
        Accessor { index, .. } => format!("/accessors/{index}"),
        BufferView { index, .. } => format!("/bufferViews/{index}"),
        Primitive {
            mesh, primitive, ..
        } => format!("/meshes/{mesh}/primitives/{primitive}"),
        Node { index, .. } => format!("/nodes/{index}"),
        Scene { index, .. } => format!("/scenes/{index}"),
        NoSuchScene(_) => "/scene".into(),
        Reference { what, index, .. } => format!("/{}/{index}", collection(what)?),
        _ => return None,
    })
}

/// The document array that holds objects called `what` in error messages.
fn collection(what: &str) -> Option<&'static str> {
    Some(match what {
        "sampler" => "samplers",
        "material" => "materials",
        "animation" => "animations",
        "skin" => "skins",
        "texture" => "textures",
        "image" => "images",
        "buffer view" => "bufferViews",
        _ => return None,
    })
}

/// `meshes[0].primitives[0].mode` → `/meshes/0/primitives/0/mode`.
fn schema_pointer(path: &str) -> String {
    let mut out = String::new();
    for part in path.split(['.', '[']) {
        let part = part.trim_end_matches(']');
        if !part.is_empty() {
            out.push('/');
            out.push_str(&part.replace('~', "~0").replace('/', "~1"));
        }
    }
    out
}

/// A loading warning starts with the object it is about (`image 2: ...`).
fn pointer_of_message(message: &str) -> Option<String> {
    let (what, rest) = message.split_once(' ')?;
    let index: usize = rest.split_once(':')?.0.parse().ok()?;
    let array = match what {
        "buffer" => "buffers",
        "image" => "images",
        _ => return None,
    };
    Some(format!("/{array}/{index}"))
}

fn report_text(file: &str, issues: &[Issue]) -> String {
    let count = |s| issues.iter().filter(|i| i.severity == s).count();
    let mut out = format!(
        "{file}: {} error(s), {} warning(s)\n",
        count(Severity::Error),
        count(Severity::Warning)
    );
    for i in issues {
        out.push_str(&format!(
            "{:<7} {} {}\n",
            i.severity.name(),
            i.pointer.as_deref().unwrap_or("-"),
            i.message
        ));
    }
    out
}

fn report_json(file: &str, issues: &[Issue]) -> serde_json::Value {
    let count = |s| issues.iter().filter(|i| i.severity == s).count();
    json!({
        "file": file,
        "valid": count(Severity::Error) == 0,
        "errors": count(Severity::Error),
        "warnings": count(Severity::Warning),
        "issues": issues.iter().map(|i| json!({
            "severity": i.severity.name(),
            "pointer": i.pointer,
            "message": i.message,
        })).collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_paths_become_json_pointers() {
        assert_eq!(
            schema_pointer("meshes[0].primitives[12].mode"),
            "/meshes/0/primitives/12/mode"
        );
        assert_eq!(schema_pointer("asset.version"), "/asset/version");
    }

    #[test]
    fn warnings_name_their_object() {
        assert_eq!(
            pointer_of_message("image 2: cannot read x.png").as_deref(),
            Some("/images/2")
        );
        assert_eq!(pointer_of_message("something else"), None);
    }
}
