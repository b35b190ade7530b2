//! Where a command's scene comes from: a file, or the built-in demo when none is given.

use std::path::PathBuf;

use anyhow::{Context, Result};

use lucent_scene::{FlattenOptions, LoadOptions, Scene};

/// Common arguments naming the input scene.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// glTF file (.gltf or .glb); the built-in demo scene when omitted.
    pub file: Option<PathBuf>,
    /// Scene index to flatten (default: the file's `scene`, else 0).
    #[arg(long)]
    pub scene: Option<usize>,
    /// Active KHR_materials_variants variant.
    #[arg(long)]
    pub variant: Option<usize>,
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

    pub fn load(&self) -> Result<Scene> {
        let options = FlattenOptions {
            scene: self.scene,
            active_variant: self.variant,
        };
        let model = match &self.file {
            None => lucent_scene::demo::demo_model(),
            Some(path) => {
                let load_options = LoadOptions {
                    allow_outside_uris: self.allow_outside_uris,
                };
                match lucent_scene::load(path, &load_options) {
                    Ok(model) => model,
                    // The error already names the file.
                    Err(e @ lucent_scene::SceneError::Io { .. }) => return Err(e.into()),
                    Err(e) => return Err(anyhow::Error::new(e).context(path.display().to_string())),
                }
            }
        };
        Scene::with_options(model, options).with_context(|| self.label())
    }
}
