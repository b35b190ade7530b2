//! Test-only: where Lucent's tests find the data kept outside the repository, and one policy
//! for what a test does when that data is missing.
//!
//! - The corpus: `../shared/corpus` beside the checkout, or the folder `LUCENT_CORPUS` names.
//!   Its `manifest.json` lists the models ([`Corpus::models`]).
//! - The glTF-Validator's conformance assets: `../shared/validator-tests`, or the folder
//!   `LUCENT_VALIDATOR_TESTS` names ([`ValidatorTests::assets`]).
//!
//! The policy:
//! - A folder that is not there: with `LUCENT_REQUIRE_DATA=1` or `CI=true` the lookup panics,
//!   naming the folder; otherwise it prints `skipped: <why>` and returns `None`, and the test
//!   returns. CI can therefore never pass a test that did not run.
//! - A folder named by its environment variable that is not there always panics: someone
//!   asked for exactly that folder.
//! - A model or file that a test names and the corpus lacks always panics
//!   ([`Corpus::model`], [`Corpus::file`]), as does a manifest that cannot be read.

use std::path::{Path, PathBuf};

use serde_json::Value;

pub mod golden;
mod material_models;
pub use material_models::{relative_change, LEAST_CHANGE, MATERIAL_EXTENSION_MODELS};

/// Names the corpus folder.
pub const CORPUS_ENV: &str = "LUCENT_CORPUS";
/// Names the glTF-Validator assets folder.
pub const VALIDATOR_TESTS_ENV: &str = "LUCENT_VALIDATOR_TESTS";
/// `1` turns every missing-data skip into a failure (`CI=true` does too).
pub const REQUIRE_ENV: &str = "LUCENT_REQUIRE_DATA";

/// Whether missing data must fail the test: `LUCENT_REQUIRE_DATA=1` or `CI=true`.
pub fn data_required() -> bool {
    env_is(REQUIRE_ENV, "1") || env_is("CI", "true")
}

fn env_is(name: &str, value: &str) -> bool {
    std::env::var(name).is_ok_and(|v| v == value)
}

/// What a missing folder means for the test that asked for it.
#[derive(Debug, Clone, Copy)]
struct Policy<'a> {
    /// `LUCENT_REQUIRE_DATA=1` or `CI=true`.
    required: bool,
    /// Another reason this test may not skip (the glTF-Validator is required, say).
    also_required: Option<&'a str>,
}

impl<'a> Policy<'a> {
    fn from_env(also_required: Option<&'a str>) -> Self {
        Policy {
            required: data_required(),
            also_required,
        }
    }

    /// Panics when the data is required; otherwise says the test is skipped.
    fn missing<T>(self, why: &str) -> Option<T> {
        if self.required {
            panic!(
                "{why}; {REQUIRE_ENV}=1 or CI=true is set, so a test that needs it must not skip"
            );
        }
        if let Some(reason) = self.also_required {
            panic!("{why}; and this test must run: {reason}");
        }
        eprintln!("skipped: {why}");
        None
    }
}

/// `<checkout>/../shared/<name>`.
fn beside_checkout(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared")
        .join(name)
}

/// The folder a variable names, else the default beside the checkout; `true` when named.
fn locate(env: &str, default: &str) -> (PathBuf, bool) {
    match std::env::var_os(env) {
        Some(p) if !p.is_empty() => (PathBuf::from(p), true),
        _ => (beside_checkout(default), false),
    }
}

/// Finds a data folder (`ok` says whether `dir` holds it), applying the policy.
fn find(
    env: &str,
    default: &str,
    what: &str,
    ok: impl Fn(&Path) -> bool,
    policy: Policy<'_>,
) -> Option<PathBuf> {
    let (dir, named) = locate(env, default);
    if ok(&dir) {
        return Some(dir.canonicalize().unwrap_or(dir));
    }
    if named {
        panic!("{env}={} does not hold {what}", dir.display());
    }
    policy.missing(&format!(
        "no {what} at {} (set {env} to its folder)",
        dir.display()
    ))
}

/// One model of the corpus manifest.
#[derive(Debug, Clone)]
pub struct CorpusModel {
    /// The manifest's key.
    pub name: String,
    /// The model file.
    pub path: PathBuf,
    /// The manifest expects it to load (`"expect_load": "ok"`); otherwise to be refused.
    pub expect_ok: bool,
    /// Render nodes of its default scene, by the manifest.
    pub render_nodes: usize,
    /// The whole manifest entry (counts, validator codes, …).
    pub entry: Value,
}

/// The shared corpus and its manifest.
#[derive(Debug, Clone)]
pub struct Corpus {
    dir: PathBuf,
    models: Vec<CorpusModel>,
}

/// The corpus, or `None` (after printing `skipped: …`) when it is missing and may be; see the
/// crate documentation for when it panics instead.
pub fn corpus() -> Option<Corpus> {
    corpus_needed_by(None)
}

/// Like [`corpus`], but a missing corpus also fails when `reason` is given — for tests that
/// feed corpus files to something else that must run (the glTF-Validator under
/// `LUCENT_REQUIRE_VALIDATOR=1`).
pub fn corpus_needed_by(reason: Option<&str>) -> Option<Corpus> {
    let dir = find(
        CORPUS_ENV,
        "corpus",
        "the test corpus (manifest.json)",
        |d| d.join("manifest.json").is_file(),
        Policy::from_env(reason),
    )?;
    Some(Corpus::open(dir))
}

impl Corpus {
    /// Reads `dir/manifest.json`; panics when it is not a manifest.
    pub fn open(dir: PathBuf) -> Corpus {
        let path = dir.join("manifest.json");
        let bytes =
            std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let manifest: Value = serde_json::from_slice(&bytes)
            .unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()));
        let entries = manifest["models"]
            .as_object()
            .unwrap_or_else(|| panic!("{}: no \"models\" object", path.display()));
        let models = entries
            .iter()
            .map(|(name, entry)| {
                let field = |key: &str| {
                    entry
                        .get(key)
                        .unwrap_or_else(|| panic!("{}: model {name}: no {key:?}", path.display()))
                };
                let file = field("path")
                    .as_str()
                    .unwrap_or_else(|| panic!("{}: model {name}: path", path.display()));
                CorpusModel {
                    name: name.clone(),
                    path: dir.join(file),
                    expect_ok: field("expect_load") == "ok",
                    render_nodes: field("render_nodes")
                        .as_u64()
                        .unwrap_or_else(|| panic!("{}: model {name}: render_nodes", path.display()))
                        as usize,
                    entry: entry.clone(),
                }
            })
            .collect();
        Corpus { dir, models }
    }

    /// The corpus folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Every model of the manifest, in its order.
    pub fn models(&self) -> &[CorpusModel] {
        &self.models
    }

    /// The models the manifest expects to load.
    pub fn loadable(&self) -> impl Iterator<Item = &CorpusModel> {
        self.models.iter().filter(|m| m.expect_ok)
    }

    /// The model named `name`; panics when the manifest has none or its file is missing.
    pub fn model(&self, name: &str) -> &CorpusModel {
        let model = self
            .models
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| {
                panic!(
                    "model {name:?} is not in the corpus manifest {}",
                    self.dir.join("manifest.json").display()
                )
            });
        assert!(
            model.path.is_file(),
            "corpus model {name:?}: {} is missing",
            model.path.display()
        );
        model
    }

    /// `relative` inside the corpus; panics when that file is missing.
    pub fn file(&self, relative: &str) -> PathBuf {
        let path = self.dir.join(relative);
        assert!(
            path.is_file(),
            "corpus file {relative} is missing from {}",
            self.dir.display()
        );
        path
    }
}

/// The glTF-Validator's conformance assets, each with the validator's report beside it.
#[derive(Debug, Clone)]
pub struct ValidatorTests {
    dir: PathBuf,
}

/// One asset and its report.
#[derive(Debug, Clone)]
pub struct ValidatorAsset {
    /// The `.gltf` or `.glb` file.
    pub path: PathBuf,
    /// `<file>.report.json`.
    pub report: PathBuf,
    /// `path` relative to the folder, with `/` separators.
    pub name: String,
}

/// The validator assets, or `None` (after printing `skipped: …`) when missing and allowed to be.
pub fn validator_tests() -> Option<ValidatorTests> {
    let dir = find(
        VALIDATOR_TESTS_ENV,
        "validator-tests",
        "the glTF-Validator test assets",
        Path::is_dir,
        Policy::from_env(None),
    )?;
    Some(ValidatorTests { dir })
}

impl ValidatorTests {
    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Every `.gltf`/`.glb` below the folder, sorted by name; panics when an asset has no
    /// report, a report has no asset, or there is none at all.
    pub fn assets(&self) -> Vec<ValidatorAsset> {
        let mut files = Vec::new();
        walk(&self.dir, &mut files);
        files.sort();
        let mut assets = Vec::new();
        for path in &files {
            let file = path.to_string_lossy();
            if let Some(asset) = file.strip_suffix(".report.json") {
                assert!(
                    Path::new(asset).is_file(),
                    "{file}: report without its asset"
                );
            } else if file.ends_with(".gltf") || file.ends_with(".glb") {
                let report = PathBuf::from(format!("{file}.report.json"));
                assert!(report.is_file(), "{file}: asset without a report");
                let name = path
                    .strip_prefix(&self.dir)
                    .unwrap_or(path)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join("/");
                assets.push(ValidatorAsset {
                    path: path.clone(),
                    report,
                    name,
                });
            }
        }
        assert!(
            !assets.is_empty(),
            "{}: no .gltf or .glb assets",
            self.dir.display()
        );
        assets
    }
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries =
        std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
            .path();
        if path.is_dir() {
            walk(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("lucent-testdata-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    const MANIFEST: &str = r#"{"models": {
        "A": {"path": "a/A.gltf", "expect_load": "ok", "render_nodes": 3},
        "B": {"path": "b/B.gltf", "expect_load": "fail", "render_nodes": 0}}}"#;

    #[test]
    fn the_manifest_lists_models_with_paths_and_expectations() {
        let dir = scratch("manifest");
        std::fs::write(dir.join("manifest.json"), MANIFEST).unwrap();
        std::fs::create_dir_all(dir.join("a")).unwrap();
        std::fs::write(dir.join("a/A.gltf"), "{}").unwrap();
        let corpus = Corpus::open(dir.clone());
        let names: Vec<_> = corpus.models().iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["A", "B"]);
        let loadable: Vec<_> = corpus.loadable().map(|m| m.name.as_str()).collect();
        assert_eq!(loadable, ["A"]);
        let a = corpus.model("A");
        assert_eq!((a.render_nodes, a.path.clone()), (3, dir.join("a/A.gltf")));
        assert_eq!(corpus.file("a/A.gltf"), dir.join("a/A.gltf"));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    #[should_panic(expected = "model \"Nope\" is not in the corpus manifest")]
    fn a_model_the_manifest_lacks_fails() {
        let dir = scratch("unknown");
        std::fs::write(dir.join("manifest.json"), MANIFEST).unwrap();
        Corpus::open(dir).model("Nope");
    }

    #[test]
    #[should_panic(expected = "is missing")]
    fn a_listed_model_whose_file_is_gone_fails() {
        let dir = scratch("gone");
        std::fs::write(dir.join("manifest.json"), MANIFEST).unwrap();
        Corpus::open(dir).model("B");
    }

    #[test]
    fn missing_data_skips_only_when_nothing_requires_it() {
        let free = Policy {
            required: false,
            also_required: None,
        };
        assert!(free.missing::<()>("no corpus").is_none());
        for policy in [
            Policy {
                required: true,
                also_required: None,
            },
            Policy {
                required: false,
                also_required: Some("the validator is required"),
            },
        ] {
            let outcome = std::panic::catch_unwind(|| policy.missing::<()>("no corpus"));
            let message = *outcome
                .expect_err("must panic")
                .downcast::<String>()
                .unwrap();
            assert!(message.starts_with("no corpus; "), "{message}");
        }
    }

    #[test]
    fn assets_pair_with_their_reports() {
        let dir = scratch("assets");
        std::fs::create_dir_all(dir.join("base/x")).unwrap();
        for f in ["base/x/b.glb", "base/a.gltf"] {
            std::fs::write(dir.join(f), "{}").unwrap();
            std::fs::write(dir.join(format!("{f}.report.json")), "{}").unwrap();
        }
        std::fs::write(dir.join("base/x/data.bin"), [0u8; 4]).unwrap();
        let tests = ValidatorTests { dir: dir.clone() };
        let names: Vec<_> = tests.assets().into_iter().map(|a| a.name).collect();
        assert_eq!(names, ["base/a.gltf", "base/x/b.glb"]);
        std::fs::remove_file(dir.join("base/a.gltf.report.json")).unwrap();
        let orphan = std::panic::catch_unwind(|| tests.assets());
        assert!(orphan.is_err(), "an asset without a report must fail");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
