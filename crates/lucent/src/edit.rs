//! `lucent edit IN -o OUT`: apply edits from the command line or an edit script, then save.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use lucent_scene::editor::{script, ScriptEdit};
use lucent_scene::save::{self, SaveOptions};

use crate::source::SceneArgs;

#[derive(clap::Args, Debug)]
pub struct EditArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Where to write the result (.gltf or .glb).
    #[arg(short, long)]
    pub output: PathBuf,
    /// An edit, e.g. `duplicate "Wheel"`, `delete 12`, `translate "Car" 1 0 0` (repeatable;
    /// applied in order, after --script). See `lucent edit --help-ops`.
    #[arg(long = "op", value_name = "OP")]
    pub ops: Vec<String>,
    /// A JSON file with an array of edit objects, e.g. [{"op": "delete", "node": "Car/Wheel"}].
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Also write the tangents Lucent generated for normal-mapped primitives.
    #[arg(long)]
    pub write_generated_tangents: bool,
    /// List the one-line edit syntax and exit.
    #[arg(long, exclusive = true)]
    pub help_ops: bool,
}

const OPS_HELP: &str = "\
translate NODE X Y Z        move NODE X Y Z          rotate NODE X Y Z W     scale NODE X Y Z
hide NODE                   show NODE                rename NODE NAME
duplicate NODE              delete NODE              add-node NAME [PARENT]
reparent NODE PARENT|root [keep-world]               material INDEX JSON-MERGE-PATCH
assign-material NODE PRIMITIVE MATERIAL|none         merge-mesh NODE
merge FILE                  compact

NODE is an index, a name, or a /-separated path of names from a scene root.
An --op starting with '{' is one JSON edit object, as in --script files.";

pub fn run(args: &EditArgs) -> Result<()> {
    if args.help_ops {
        println!("{OPS_HELP}");
        return Ok(());
    }
    let mut edits: Vec<(String, ScriptEdit)> = Vec::new();
    if let Some(path) = &args.script {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let list: Vec<ScriptEdit> = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a valid edit script", path.display()))?;
        edits.extend(
            list.into_iter()
                .enumerate()
                .map(|(i, e)| (format!("{} edit {}", path.display(), i + 1), e)),
        );
    }
    for op in &args.ops {
        let edit = script::parse_op(op).map_err(|e| anyhow::anyhow!("--op {op:?}: {e}"))?;
        edits.push((format!("--op {op:?}"), edit));
    }
    if edits.is_empty() {
        bail!("no edits given (use --op or --script)");
    }
    let mut scene = args.scene.load()?;
    for (label, edit) in &edits {
        let report = scene.apply_script(edit).with_context(|| label.clone())?;
        for note in report.notes {
            eprintln!("lucent: note: {label}: {note}");
        }
    }
    let mut options = SaveOptions {
        write_generated_tangents: args.write_generated_tangents,
        ..Default::default()
    };
    if args.write_generated_tangents {
        options.generated_tangents = generated_tangents(&scene);
    }
    // Nothing is written unless every edit succeeded.
    let saved = save::save(scene.model(), &args.output, &options)
        .with_context(|| args.output.display().to_string())?;
    for w in saved.warnings {
        eprintln!("lucent: warning: {w}");
    }
    eprintln!(
        "lucent: {} edit(s) applied; wrote {} ({} render nodes)",
        edits.len(),
        args.output.display(),
        scene.render_nodes().len()
    );
    Ok(())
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
