//! `lucent edit IN -o OUT`: apply edits from the command line or an edit script, then save.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use lucent_scene::editor::script;
use lucent_scene::save::{self, SaveOptions};

use crate::edits;
use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
// The shared FILE help says "the demo when omitted": not so here, where an input is required.
#[command(mut_arg("file", |a| a.help("glTF file to edit (.gltf or .glb); required unless --demo")))]
pub struct EditArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Edit the built-in demo scene (instead of an input file).
    #[arg(long, conflicts_with = "file")]
    pub demo: bool,
    /// Where to write the result (.gltf or .glb; the folder must exist).
    #[arg(short, long, required_unless_present = "help_ops")]
    pub output: Option<PathBuf>,
    /// An edit, e.g. `duplicate "Wheel"`, `delete 12`, `translate "Car" 1 0 0` (repeatable;
    /// applied in order, after --script, each on the result of the ones before).
    /// See `lucent edit --help-ops`.
    #[arg(long = "op", value_name = "OP")]
    pub ops: Vec<String>,
    /// A JSON file with an array of edit objects, e.g. [{"op": "delete", "node": "Car/Wheel"}].
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Also write the tangents Lucent generated for normal-mapped primitives.
    #[arg(long)]
    pub write_generated_tangents: bool,
    /// List the edit operations and their syntax, and exit (whatever else is given).
    #[arg(long)]
    pub help_ops: bool,
}

pub fn run(args: &EditArgs) -> Result<()> {
    if args.help_ops {
        println!("{}", script::help());
        return Ok(());
    }
    let Some(output) = &args.output else {
        bail!("no output given (-o OUT.gltf or OUT.glb)");
    };
    if args.scene.file.is_none() && !args.demo {
        bail!("no input file given (lucent edit IN -o OUT; --demo edits the built-in demo)");
    }
    check_output(output)?;
    let mut list = Vec::new();
    if let Some(path) = &args.script {
        list.extend(edits::read_script(path)?);
    }
    for op in &args.ops {
        list.push(edits::parse_op_line(op)?);
    }
    if list.is_empty() {
        bail!("no edits given (use --op or --script)");
    }
    let mut scene = args.scene.load()?;
    edits::apply_all(&mut scene, &list)?;
    let mut options = SaveOptions {
        write_generated_tangents: args.write_generated_tangents,
        ..Default::default()
    };
    if args.write_generated_tangents {
        options.generated_tangents = generated_tangents(&scene);
    }
    // Nothing is written unless every edit succeeded.
    let saved = save::save(scene.model(), output, &options)?;
    for w in saved.warnings {
        eprintln!("lucent: warning: {w}");
    }
    Ok(())
}

/// Refuses an output that cannot be written, before any work is done.
pub fn check_output(path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("gltf" | "glb")) {
        bail!("{}: the output must end in .gltf or .glb", path.display());
    }
    crate::source::check_output_folder(path)
}

/// Tangents generated for primitives whose vertices were kept as they are.
fn generated_tangents(scene: &lucent_scene::Scene) -> save::GeneratedTangents {
    let doc = &scene.model().doc;
    let mut out = save::GeneratedTangents::new();
    for (m, mesh) in doc.meshes.iter().enumerate() {
        for p in 0..mesh.primitives.len() {
            let Some(id) = scene.render_primitive_of(m, p) else {
                continue;
            };
            if let Some(g) = scene.generated_geometry(id) {
                if g.generated_tangents && !g.generated_normals {
                    out.insert((m, p), g.tangents.clone());
                }
            }
        }
    }
    out
}
