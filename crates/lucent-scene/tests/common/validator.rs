//! Running the Khronos glTF-Validator (`tools/validator/validate.mjs`, npm package
//! `gltf-validator`) from tests. The validator is optional on a developer machine: when node
//! or the package is missing, [`validate`] returns `None` and the test says "skipped".
//! Setting `LUCENT_REQUIRE_VALIDATOR=1` (CI) turns that into a failure instead, and makes the
//! corpus the validator tests read required too ([`requirement`]); one validator test reads
//! only the repository's own models, so a required validator always runs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The validator's summary of one file (one JSON line of `validate.mjs`).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct Report {
    pub file: PathBuf,
    pub errors: u64,
    pub warnings: u64,
    /// `"E:CODE"` / `"W:CODE"` → how often it was reported.
    pub codes: BTreeMap<String, u64>,
    /// Set when the file could not be validated at all (unreadable, not glTF).
    #[serde(default)]
    pub fatal: Option<String>,
}

impl Report {
    /// The error codes, without their `E:` prefix.
    pub fn error_codes(&self) -> BTreeSet<String> {
        codes_with_prefix(self.codes.keys(), "E:")
    }

    /// The warning codes, without their `W:` prefix.
    pub fn warning_codes(&self) -> BTreeSet<String> {
        codes_with_prefix(self.codes.keys(), "W:")
    }
}

/// The codes of `keys` that start with `prefix`, prefix removed.
pub fn codes_with_prefix<'a>(
    keys: impl IntoIterator<Item = &'a String>,
    prefix: &str,
) -> BTreeSet<String> {
    keys.into_iter()
        .filter_map(|k| k.strip_prefix(prefix).map(str::to_owned))
        .collect()
}

fn tool_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/validator")
}

/// `LUCENT_REQUIRE_VALIDATOR=1`: the validator must run (CI).
pub fn required() -> bool {
    std::env::var("LUCENT_REQUIRE_VALIDATOR").is_ok_and(|v| v == "1")
}

/// Why a test that feeds the validator data from outside the repository may not skip for
/// want of that data: `Some` when the validator is required (see
/// `lucent_testdata::corpus_needed_by`), so that `LUCENT_REQUIRE_VALIDATOR=1` can never pass
/// with the validator tests skipped.
pub fn requirement() -> Option<&'static str> {
    required().then_some("LUCENT_REQUIRE_VALIDATOR=1 and this test runs the glTF-Validator on it")
}

/// Why the validator cannot run here, if it cannot.
fn missing() -> Option<String> {
    let dir = tool_dir();
    if !dir
        .join("node_modules/gltf-validator/package.json")
        .exists()
    {
        return Some(format!(
            "the gltf-validator package is not installed (run `npm ci` in {})",
            dir.display()
        ));
    }
    match Command::new("node").arg("--version").output() {
        Ok(out) if out.status.success() => None,
        Ok(out) => Some(format!("`node --version` failed: {}", out.status)),
        Err(e) => Some(format!("node is not available: {e}")),
    }
}

/// Validates every file; one report per path, in order. `None` when the validator is not
/// installed (panics instead when `LUCENT_REQUIRE_VALIDATOR=1`).
pub fn validate<P: AsRef<Path>>(paths: &[P]) -> Option<Vec<Report>> {
    if let Some(why) = missing() {
        if required() {
            panic!("LUCENT_REQUIRE_VALIDATOR=1 but the glTF-Validator cannot run: {why}");
        }
        eprintln!("validator unavailable: {why}");
        return None;
    }
    if paths.is_empty() {
        return Some(Vec::new());
    }
    let out = Command::new("node")
        .arg(tool_dir().join("validate.mjs"))
        .args(paths.iter().map(|p| p.as_ref()))
        .output()
        .expect("node ran a moment ago");
    // Exit status 1 only means a file was fatal; that file's line says so.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let reports: Vec<Report> = stdout
        .lines()
        .map(|line| {
            serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("validate.mjs printed {line:?}: {e}"))
        })
        .collect();
    assert_eq!(
        reports.len(),
        paths.len(),
        "validate.mjs reported {} of {} files; stderr:\n{}",
        reports.len(),
        paths.len(),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(reports)
}
