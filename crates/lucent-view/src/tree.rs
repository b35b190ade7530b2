//! The scene-tree panel: the hierarchy with names, visibility toggles, drag a row onto
//! another to reparent (world transform kept), and a context menu (duplicate, delete, add
//! empty child, rename).

use lucent_scene::editor::Edit;

use crate::editor::Document;
use crate::ui::UiState;

fn roots(doc: &Document) -> Vec<usize> {
    let d = &doc.scene.model().doc;
    match doc.scene.scene_index().and_then(|s| d.scenes.get(s)) {
        Some(s) => s.nodes.iter().map(|n| n.value()).collect(),
        None => Vec::new(),
    }
}

/// Rows the tree lists at most (depth-first from the scene's roots).
const MAX_ROWS: usize = 5000;

/// The scene's nodes in depth-first order with their depth, at most [`MAX_ROWS`] (an
/// iterative walk: deep hierarchies must not overflow the stack); and whether it stopped
/// early.
fn rows(doc: &Document) -> (Vec<(usize, usize)>, bool) {
    let nodes = &doc.scene.model().doc.nodes;
    let mut stack: Vec<(usize, usize)> = roots(doc).into_iter().rev().map(|n| (n, 0)).collect();
    let mut out = Vec::new();
    while let Some((node, depth)) = stack.pop() {
        if out.len() == MAX_ROWS {
            return (out, true);
        }
        let Some(n) = nodes.get(node) else { continue };
        for c in n.children.iter().rev() {
            stack.push((c.value(), depth + 1));
        }
        out.push((node, depth));
    }
    (out, false)
}

/// The hierarchy of the flattened scene, one row per node; only the rows in view are laid
/// out, so a large scene costs the UI little.
pub(crate) fn show(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState) {
    let (rows, more) = rows(doc);
    let height = ui
        .spacing()
        .interact_size
        .y
        .max(ui.text_style_height(&egui::TextStyle::Body));
    egui::ScrollArea::both()
        .auto_shrink([false, false])
        .show_rows(ui, height, rows.len() + usize::from(more), |ui, range| {
            for i in range {
                match rows.get(i) {
                    Some(&(node, depth)) => row(ui, doc, state, node, depth),
                    None => {
                        ui.label(format!("… (only the first {MAX_ROWS} nodes are listed)"));
                    }
                }
            }
        });
}

fn row(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState, node: usize, depth: usize) {
    let name = doc.node_name(node);
    let visible = doc.scene.node_visible(node).unwrap_or(true);
    ui.horizontal(|ui| {
        ui.add_space(depth as f32 * 12.0);
        let mut v = visible;
        if ui.checkbox(&mut v, "").on_hover_text("visible").changed() {
            doc.pending.push(Edit::SetVisible { node, visible: v });
        }
        if let Some((rn, text)) = state.renaming.as_mut().filter(|(r, _)| *r == node) {
            let r = ui.text_edit_singleline(text);
            if r.lost_focus() {
                let name = (!text.is_empty()).then(|| text.clone());
                doc.pending.push(Edit::Rename { node: *rn, name });
                state.renaming = None;
            } else {
                r.request_focus();
            }
            return;
        }
        let selected = doc.selection == Some(node);
        let label = ui
            .selectable_label(selected, name.as_str())
            .interact(egui::Sense::drag());
        state.widgets.insert(format!("tree/{name}"), label.rect);
        if label.clicked() {
            doc.selection = Some(node);
        }
        drag_to_reparent(&label, node, doc);
        label.context_menu(|ui| node_menu(ui, node, &name, doc, state));
    });
}

/// Dragging a tree row onto another makes it that node's child, keeping its world
/// transform (dropping a node into its own subtree is refused by the editor, with a message).
fn drag_to_reparent(label: &egui::Response, node: usize, doc: &mut Document) {
    if label.drag_started() {
        label.dnd_set_drag_payload(node);
    }
    if let Some(dragged) = label.dnd_release_payload::<usize>() {
        if *dragged != node {
            doc.pending.push(Edit::Reparent {
                node: *dragged,
                parent: Some(node),
                keep_world: true,
            });
        }
    }
}

fn node_menu(ui: &mut egui::Ui, node: usize, name: &str, doc: &mut Document, state: &mut UiState) {
    let mut item = |ui: &mut egui::Ui, label: &str| {
        let r = ui.button(label);
        state.widgets.insert(format!("menu/{label}"), r.rect);
        r.clicked()
    };
    if item(ui, "Duplicate") {
        doc.pending.push(Edit::Duplicate { node });
        ui.close();
    }
    if item(ui, "Delete") {
        doc.pending.push(Edit::Delete { node });
        ui.close();
    }
    if item(ui, "Add empty child") {
        doc.pending.push(Edit::AddNode {
            parent: Some(node),
            name: Some("Empty".into()),
        });
        ui.close();
    }
    if item(ui, "Rename") {
        state.renaming = Some((node, name.to_owned()));
        ui.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_list_every_node_depth_first_with_its_depth() {
        let scene = lucent_scene::Scene::new(lucent_scene::demo::demo_model()).expect("demo");
        let doc = Document::new(scene, None);
        let (rows, more) = rows(&doc);
        assert!(!more);
        assert_eq!(rows.len(), doc.scene.model().doc.nodes.len());
        // Each row's parent is the nearest row above it one level up.
        for (i, &(node, depth)) in rows.iter().enumerate() {
            let parent = doc.scene.node_parent(node);
            let above = rows[..i].iter().rev().find(|(_, d)| *d + 1 == depth);
            match parent {
                None => assert_eq!(depth, 0, "root {node}"),
                Some(p) => assert_eq!(above.map(|r| r.0), Some(p), "node {node}"),
            }
        }
    }
}
