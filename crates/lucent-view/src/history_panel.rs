//! The history list: the edits undo would take back (newest first), above them greyed the
//! ones redo would apply again, and Undo / Redo buttons (the same requests as Ctrl+Z and
//! Ctrl+Shift+Z).

use lucent_scene::editor::Edit;

use crate::editor::Document;

/// Entries listed at most on each side (undo, redo).
const SHOWN: usize = 20;

pub(crate) fn show(ui: &mut egui::Ui, doc: &mut Document) {
    let history = doc.scene.history();
    let (len, can_undo, can_redo) = (history.len(), history.can_undo(), history.can_redo());
    egui::CollapsingHeader::new(format!("History: {len} edits"))
        .id_salt("history")
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(can_undo, egui::Button::new("Undo"))
                    .clicked()
                {
                    doc.pending_history.push(false);
                }
                if ui
                    .add_enabled(can_redo, egui::Button::new("Redo"))
                    .clicked()
                {
                    doc.pending_history.push(true);
                }
            });
            let (redo, undo) = entries(doc);
            for line in redo {
                ui.weak(line);
            }
            for line in undo {
                ui.label(line);
            }
        });
}

/// The lines of the list, newest first: what redo would apply (furthest first), then what
/// undo would take back.
fn entries(doc: &Document) -> (Vec<String>, Vec<String>) {
    let undone = doc.undone();
    let redo = undone[undone.len().saturating_sub(SHOWN)..]
        .iter()
        .map(|e| label(doc, e))
        .collect();
    let undo = doc
        .recorded
        .iter()
        .rev()
        .take(SHOWN)
        .map(|e| label(doc, e))
        .collect();
    (redo, undo)
}

/// `set_trs WheelFront`: the edit's script name and the node it works on, if any.
fn label(doc: &Document, edit: &Edit) -> String {
    let v = serde_json::to_value(edit).unwrap_or_default();
    let op = v["op"].as_str().unwrap_or("edit");
    match v.get("node").and_then(serde_json::Value::as_u64) {
        Some(n) => format!("{op} {}", doc.node_name(n as usize)),
        None => op.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_follows_undo_and_redo() {
        let scene = lucent_scene::Scene::new(lucent_scene::demo::demo_model()).expect("demo");
        let mut doc = Document::new(scene, None);
        let node = doc
            .scene
            .resolve_node(&lucent_scene::editor::NodeRef::Name("Engine".into()))
            .expect("Engine");
        doc.pending.push(Edit::SetVisible {
            node,
            visible: false,
        });
        doc.pending.push(Edit::Rename {
            node,
            name: Some("Motor".into()),
        });
        assert!(doc.apply_pending());
        let (redo, undo) = entries(&doc);
        assert!(redo.is_empty());
        assert_eq!(undo, ["rename Motor", "set_visible Motor"]);
        doc.pending_history.push(false);
        assert!(doc.apply_pending());
        let (redo, undo) = entries(&doc);
        assert_eq!(redo, ["rename Engine"]);
        assert_eq!(undo, ["set_visible Engine"]);
    }
}
