//! The scene panel's file row: a path field, "…" to choose the file in the file dialog (also
//! Ctrl+O), Open (replace the document, as a drop does) and Merge (append the file under a new
//! root: a `MergeScene` edit, undoable). Widgets `file/path`, `file/browse`, `file/open` and
//! `file/merge` for scripts.

use std::path::PathBuf;

use lucent_scene::editor::Edit;

use crate::editor::Document;
use crate::file_dialog::Purpose;
use crate::ui::UiState;

pub(crate) fn show(ui: &mut egui::Ui, doc: &mut Document, state: &mut UiState) {
    ui.horizontal(|ui| {
        let field = egui::TextEdit::singleline(&mut state.file_path)
            .hint_text(".gltf / .glb file")
            .desired_width(70.0);
        let r = ui.add(field);
        state.widgets.insert("file/path".into(), r.rect);
        let browse = ui.button("…").on_hover_text("choose a file (Ctrl+O)");
        state.widgets.insert("file/browse".into(), browse.rect);
        if browse.clicked() {
            state.dialogs.open(Purpose::SceneFile, doc.path.as_deref());
        }
        let open = ui.button("Open");
        let merge = ui.button("Merge");
        state.widgets.insert("file/open".into(), open.rect);
        state.widgets.insert("file/merge".into(), merge.rect);
        let path = state.file_path.trim();
        if path.is_empty() {
            return;
        }
        if open.clicked() {
            state.open_request = Some(PathBuf::from(path));
        } else if merge.clicked() {
            doc.pending.push(Edit::MergeScene {
                path: PathBuf::from(path),
            });
        }
    });
}
