//! `lucent convert IN OUT`: rewrite a glTF file in the container OUT's extension names
//! (`.gltf` with its files beside it, or one `.glb`), changing nothing else.

use std::path::PathBuf;

use anyhow::Result;
use lucent_scene::save::{self, SaveOptions};

use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// The glTF file to read (.gltf or .glb).
    pub input: PathBuf,
    /// Where to write it (.gltf or .glb; the folder must exist).
    pub output: PathBuf,
    /// Allow buffer and image URIs that point outside the input's folder.
    #[arg(long)]
    pub allow_outside_uris: bool,
}

pub fn run(args: &ConvertArgs) -> Result<()> {
    crate::edit::check_output(&args.output)?;
    let source = SceneArgs {
        file: Some(args.input.clone()),
        scene: None,
        variant: None,
        allow_outside_uris: args.allow_outside_uris,
    };
    // Saving needs the model only: a file whose scene cannot be flattened still converts.
    let model = source.load_model()?;
    for w in &model.warnings {
        eprintln!("lucent: warning: {}: {w}", source.label());
    }
    let saved = save::save(&model, &args.output, &SaveOptions::default())?;
    for w in saved.warnings {
        eprintln!("lucent: warning: {w}");
    }
    Ok(())
}
