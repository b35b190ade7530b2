//! Reading edits (`--script` files, `--op` lines) and applying them in order, as `lucent edit`
//! and `lucent render --edits` do.

use std::path::Path;

use anyhow::{bail, Context, Result};
use lucent_scene::editor::{script, EditOp, NodeRef, ScriptEdit};
use lucent_scene::Scene;

/// One edit and where it came from.
pub struct Labelled {
    pub label: String,
    pub edit: ScriptEdit,
    /// A `--op` line: its node numbers are checked against earlier renumbering.
    pub from_op_line: bool,
}

/// The edits of a JSON edit script.
pub fn read_script(path: &Path) -> Result<Vec<Labelled>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let list: Vec<ScriptEdit> = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a valid edit script", path.display()))?;
    Ok(list
        .into_iter()
        .enumerate()
        .map(|(i, edit)| Labelled {
            label: format!("{} edit {}", path.display(), i + 1),
            edit,
            from_op_line: false,
        })
        .collect())
}

/// The edit of one `--op` line.
pub fn parse_op_line(line: &str) -> Result<Labelled> {
    let edit = script::parse_op(line).map_err(|e| anyhow::anyhow!("--op {line:?}: {e}"))?;
    Ok(Labelled {
        label: format!("--op {line:?}"),
        edit,
        from_op_line: true,
    })
}

/// Applies the edits one at a time, each on the model the ones before it left, printing
/// their notes. An `--op` that names by number a node an earlier delete renumbered, or a
/// material after a compact (which renumbers materials), is refused.
pub fn apply_all(scene: &mut Scene, edits: &[Labelled]) -> Result<()> {
    check_materials_after_compact(edits)?;
    let mut renumbered: Option<(usize, &str)> = None;
    for e in edits {
        if let (true, Some((from, by))) = (e.from_op_line, renumbered) {
            if let Some(i) = numbers(&e.edit).into_iter().find(|&i| i >= from) {
                bail!(
                    "{}: node {i} was renumbered by {by} (it renumbers nodes {from} and after); \
                     edits run one at a time, so name the node by name or path, or delete the \
                     highest numbers first",
                    e.label
                );
            }
        }
        let removed_from = match &e.edit {
            EditOp::Delete { node } => scene
                .resolve_node(node)
                .ok()
                .map(|n| lowest_in_subtree(scene, n)),
            _ => None,
        };
        let report = scene
            .apply_script(&e.edit)
            .with_context(|| e.label.clone())?;
        if let Some(low) = removed_from {
            let from = renumbered.map_or(low, |(f, _)| f.min(low));
            renumbered = Some((from, &e.label));
        }
        for note in report.notes {
            eprintln!("lucent: note: {}: {note}", e.label);
        }
    }
    Ok(())
}

/// Refuses, before anything runs, an `--op` naming a material by number after a compact.
fn check_materials_after_compact(edits: &[Labelled]) -> Result<()> {
    let mut compacted: Option<&str> = None;
    for e in edits {
        if let (true, Some(by), Some(m)) = (e.from_op_line, compacted, material_number(&e.edit)) {
            bail!(
                "{}: material {m} may have been renumbered by {by} (it drops unused \
                 materials); edits run one at a time, so put compact last",
                e.label
            );
        }
        if matches!(e.edit, EditOp::Compact) {
            compacted = Some(&e.label);
        }
    }
    Ok(())
}

/// The material number an edit names, if it names one.
fn material_number(edit: &ScriptEdit) -> Option<usize> {
    match edit {
        EditOp::SetMaterial { material, .. } => Some(*material),
        EditOp::AssignMaterial { material, .. } => *material,
        _ => None,
    }
}

/// The node numbers an edit names.
fn numbers(edit: &ScriptEdit) -> Vec<usize> {
    let mut out = Vec::new();
    let _ = edit.clone().try_map_nodes(|r| {
        if let NodeRef::Index(i) = r {
            out.push(i);
        }
        Ok::<_, ()>(0usize)
    });
    out
}

/// The lowest node index in the subtree of `root`: deleting it shifts every node above.
fn lowest_in_subtree(scene: &Scene, root: usize) -> usize {
    let nodes = &scene.model().doc.nodes;
    let mut stack = vec![root];
    let mut low = root;
    while let Some(n) = stack.pop() {
        low = low.min(n);
        if let Some(node) = nodes.get(n) {
            stack.extend(node.children.iter().map(|c| c.value()));
        }
    }
    low
}
