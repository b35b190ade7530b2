//! The pipeline every fuzz input goes through, shared by the fuzz targets (`fuzz/`, which
//! include this file by path) and by `tests/fuzz_regressions.rs`, which replays the saved
//! findings. It uses only the scene crate's high-level API.
//!
//! `load_from_slice` (validation included) → `Scene::new` (flattening) → save as `.gltf`
//! (JSON plus resource files) and as `.glb` → reload each → flatten. A refusal at load or
//! flatten is fine when it carries a message. Once an input has loaded and flattened, every
//! later step must succeed, and it panics otherwise:
//! - both saves succeed and write no resource outside the model's folder;
//! - both saved files load and flatten to the same render-node, render-primitive, light and
//!   camera counts;
//! - saving a reloaded model again gives the same bytes (saving is a fixed point).
//!
//! [`KNOWN`] lists the breaks found and reported but not fixed yet. [`Mode::Strict`] (the
//! regression test, and fuzzing once they are fixed) panics on them like on any other;
//! [`Mode::TolerateKnown`] returns [`Outcome::Known`] instead, so that a fuzzing run is not
//! stopped over and over by a bug it already found.
#![allow(dead_code)]

use std::path::{Component, Path, PathBuf};

use lucent_scene::save::{self, GltfFiles, SaveOptions};
use lucent_scene::{load_from_slice, LoadOptions, Scene};

/// The two folders the pipeline needs: one that stays empty (inputs resolve their relative
/// URIs against it, so no input reads a real file) and one the `.gltf` save is written to.
/// Both are removed when it is dropped.
pub struct Dirs {
    root: PathBuf,
    empty: PathBuf,
    saved: PathBuf,
}

impl Drop for Dirs {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

impl Dirs {
    /// Fresh folders under the system temporary folder, named after `tag` and the process.
    pub fn new(tag: &str) -> Dirs {
        let root = std::env::temp_dir().join(format!("lucent-fuzz-{tag}-{}", std::process::id()));
        let dirs = Dirs {
            empty: root.join("empty"),
            saved: root.join("saved"),
            root,
        };
        for d in [&dirs.empty, &dirs.saved] {
            std::fs::create_dir_all(d).expect("create a temporary folder");
        }
        dirs
    }
}

/// What the flattened scene consists of; a round trip must keep it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    pub render_nodes: usize,
    pub render_primitives: usize,
    pub lights: usize,
    pub cameras: usize,
}

impl Counts {
    fn of(scene: &Scene) -> Counts {
        Counts {
            render_nodes: scene.render_nodes().len(),
            render_primitives: scene.render_primitives().len(),
            lights: scene.lights().len(),
            cameras: scene.cameras().len(),
        }
    }
}

/// A break of the pipeline's promises that was found and reported, but is not fixed yet.
pub struct Known {
    /// Names the finding; files in `tests/fuzz-regressions/` that reproduce it start with it.
    pub id: &'static str,
    /// A part of the panic message that identifies it.
    pub message: &'static str,
}

/// The open findings. Remove an entry once its bug is fixed: the regression test then
/// requires its files to pass.
pub const KNOWN: &[Known] = &[
    // Empty: the five findings of the first run (an empty scene `nodes` or skin `joints`
    // that did not reload, unknown enum values that did not save, unchecked buffer views)
    // were fixed with Lucent's own document types (issue 10); their inputs stay in
    // tests/fuzz-regressions as regressions.
];

/// Whether [`KNOWN`] findings panic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Strict,
    TolerateKnown,
}

/// How an input ended.
#[derive(Debug)]
pub enum Outcome {
    /// Load or flattening refused it, with this message.
    Refused(String),
    /// It loaded, flattened, saved both ways and reloaded to the same counts.
    RoundTripped(Counts),
    /// It hit the open finding with this id ([`Mode::TolerateKnown`] only).
    Known(&'static str),
}

fn refused(error: impl std::fmt::Display) -> Outcome {
    let message = error.to_string();
    assert!(!message.trim().is_empty(), "a refusal without a message");
    Outcome::Refused(message)
}

/// Runs one input through the pipeline; panics where the pipeline's promises break.
pub fn run(bytes: &[u8], dirs: &Dirs, mode: Mode) -> Outcome {
    match round_trip(bytes, dirs) {
        Ok(outcome) => outcome,
        Err(broken) => {
            if mode == Mode::TolerateKnown {
                if let Some(known) = KNOWN.iter().find(|k| broken.contains(k.message)) {
                    return Outcome::Known(known.id);
                }
            }
            panic!("{broken}");
        }
    }
}

/// The pipeline; `Err` says which promise broke.
fn round_trip(bytes: &[u8], dirs: &Dirs) -> Result<Outcome, String> {
    let options = LoadOptions::default();
    let model = match load_from_slice(bytes, &dirs.empty, &options) {
        Ok(model) => model,
        Err(e) => return Ok(refused(e)),
    };
    let scene = match Scene::new(model) {
        Ok(scene) => scene,
        Err(e) => return Ok(refused(e)),
    };
    let counts = Counts::of(&scene);
    let save_options = SaveOptions::default();

    // .gltf: JSON and resource files, written to a folder and loaded from there.
    let files = save::to_gltf_files(scene.model(), "saved", &save_options)
        .map_err(|e| format!("a model that loaded does not save as .gltf: {e}"))?;
    write_files(&dirs.saved, &files)?;
    let reloaded = load_from_slice(&files.json, &dirs.saved, &options)
        .map_err(|e| format!("the saved .gltf does not load: {e}"))?;
    let reloaded = Scene::new(reloaded)
        .map_err(|e| format!("the saved .gltf loads but does not flatten: {e}"))?;
    same_counts(Counts::of(&reloaded), counts, ".gltf")?;
    let again = save::to_gltf_files(reloaded.model(), "saved", &save_options)
        .map_err(|e| format!("the reloaded .gltf does not save: {e}"))?;
    same_files(&files, &again)?;

    // .glb: one container, loaded from bytes.
    let glb = match save::to_glb_bytes(scene.model(), &save_options) {
        Ok(glb) => glb,
        // A buffer with neither bytes nor URI has no place in a GLB: a clean refusal.
        Err(save::SaveError::NotInGlb(_)) => return Ok(Outcome::RoundTripped(counts)),
        Err(e) => return Err(format!("a model that loaded does not save as .glb: {e}")),
    };
    let reloaded = load_from_slice(&glb, &dirs.empty, &options)
        .map_err(|e| format!("the saved .glb does not load: {e}"))?;
    let reloaded = Scene::new(reloaded)
        .map_err(|e| format!("the saved .glb loads but does not flatten: {e}"))?;
    same_counts(Counts::of(&reloaded), counts, ".glb")?;
    let again = save::to_glb_bytes(reloaded.model(), &save_options)
        .map_err(|e| format!("the reloaded .glb does not save: {e}"))?;
    if glb != again {
        return Err(format!(
            "saving the reloaded .glb gives other bytes ({} then {} bytes)",
            glb.len(),
            again.len()
        ));
    }
    Ok(Outcome::RoundTripped(counts))
}

fn same_counts(reloaded: Counts, loaded: Counts, container: &str) -> Result<(), String> {
    if reloaded == loaded {
        Ok(())
    } else {
        Err(format!(
            "the {container} round trip changes the flattening: {loaded:?} became {reloaded:?}"
        ))
    }
}

/// Replaces the contents of `dir` with the saved document's resources.
fn write_files(dir: &Path, files: &GltfFiles<'_>) -> Result<(), String> {
    std::fs::remove_dir_all(dir).expect("clear the save folder");
    std::fs::create_dir_all(dir).expect("create the save folder");
    for resource in &files.resources {
        let relative = resource.relative_path();
        if !relative
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(format!(
                "the .gltf save names a resource outside its folder: {:?}",
                resource.path
            ));
        }
        let path = dir.join(&relative);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("create a resource folder");
        }
        std::fs::write(&path, &resource.bytes).expect("write a resource");
    }
    Ok(())
}

fn same_files(first: &GltfFiles<'_>, second: &GltfFiles<'_>) -> Result<(), String> {
    if first.json != second.json {
        return Err(format!(
            "saving the reloaded .gltf gives other JSON:\n{}\n---\n{}",
            String::from_utf8_lossy(&first.json),
            String::from_utf8_lossy(&second.json)
        ));
    }
    let listing = |f: &GltfFiles<'_>| -> Vec<(String, Vec<u8>)> {
        f.resources
            .iter()
            .map(|r| (r.path.clone(), r.bytes.to_vec()))
            .collect()
    };
    if listing(first) != listing(second) {
        return Err("saving the reloaded .gltf gives other resource files".into());
    }
    Ok(())
}
