//! Where a command's scene comes from: a file, or the built-in demo when none is given.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use lucent_scene::{extensions, FlattenOptions, LoadOptions, Model, Scene};

/// Common arguments naming the input scene.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// glTF file (.gltf or .glb); the built-in demo scene when omitted.
    pub file: Option<PathBuf>,
    /// Scene index to flatten (default: the file's `scene`, else 0).
    #[arg(long)]
    pub scene: Option<usize>,
    /// Active KHR_materials_variants variant: its index or its name.
    #[arg(long)]
    pub variant: Option<String>,
    /// Allow buffer and image URIs that point outside the file's folder.
    #[arg(long)]
    pub allow_outside_uris: bool,
}

impl SceneArgs {
    /// A label for output: the path, or "(demo)".
    pub fn label(&self) -> String {
        self.file
            .as_ref()
            .map_or_else(|| "(demo)".to_owned(), |p| p.display().to_string())
    }

    /// The model as read, before flattening.
    pub fn load_model(&self) -> Result<Model> {
        let Some(path) = &self.file else {
            return Ok(lucent_scene::demo::demo_model());
        };
        let load_options = LoadOptions {
            allow_outside_uris: self.allow_outside_uris,
        };
        match lucent_scene::load(path, &load_options) {
            Ok(model) => Ok(model),
            // The error already names the file.
            Err(e @ lucent_scene::SceneError::Io { .. }) => Err(e.into()),
            Err(e) => Err(anyhow::Error::new(e).context(path.display().to_string())),
        }
    }

    pub fn load(&self) -> Result<Scene> {
        let model = self.load_model()?;
        let options = FlattenOptions {
            scene: self.scene,
            active_variant: self
                .variant
                .as_deref()
                .map(|v| variant_index(&model, v))
                .transpose()
                .with_context(|| self.label())?,
        };
        Scene::with_options(model, options).with_context(|| self.label())
    }
}

/// The variant `spec` names (an index or a name) among the model's variants.
fn variant_index(model: &Model, spec: &str) -> Result<usize> {
    let names = extensions::variant_names(&model.doc);
    if names.is_empty() {
        bail!("--variant {spec}: the file has no KHR_materials_variants variants");
    }
    if let Ok(i) = spec.parse::<usize>() {
        if i < names.len() {
            return Ok(i);
        }
        bail!(
            "--variant {i}: the file has {} variant(s), numbered 0 to {}",
            names.len(),
            names.len() - 1
        );
    }
    let hits: Vec<usize> = (0..names.len())
        .filter(|&i| names[i].as_deref() == Some(spec))
        .collect();
    match hits.as_slice() {
        [one] => Ok(*one),
        [] => bail!(
            "--variant {spec:?}: no such variant (the file has {})",
            names
                .iter()
                .enumerate()
                .map(|(i, n)| format!("{i} {:?}", n.as_deref().unwrap_or("")))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => bail!("--variant {spec:?}: several variants have this name; give its index"),
    }
}

/// Refuses an output path whose folder does not exist (nothing creates folders) or that
/// names a folder itself: both would otherwise fail only after all the work.
pub fn check_output_folder(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{}: is a folder, not a file name", path.display());
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!(
                "{}: the folder {} does not exist",
                path.display(),
                dir.display()
            );
        }
    }
    Ok(())
}
