//! The `KHR_materials_variants` selector: which variant the viewport shows. Choosing one is a
//! view of the document, not an edit (as `lucent render --variant` is): nothing is added to
//! the history and saving writes the document as authored.

use crate::editor::Document;

/// A combo box of the file's variants (nothing when it has none).
pub(crate) fn show(ui: &mut egui::Ui, doc: &mut Document) {
    let names = lucent_scene::extensions::variant_names(&doc.scene.model().doc);
    if names.is_empty() {
        return;
    }
    let label = |v: Option<usize>| match v {
        None => "as authored".to_owned(),
        Some(i) => match names.get(i).cloned().flatten() {
            Some(name) => format!("{i}: {name}"),
            None => format!("variant {i}"),
        },
    };
    let current = doc.scene.options().active_variant;
    let mut chosen = current;
    egui::ComboBox::from_label("Variant")
        .selected_text(label(current))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, None, label(None));
            for i in 0..names.len() {
                ui.selectable_value(&mut chosen, Some(i), label(Some(i)));
            }
        });
    if chosen != current {
        doc.set_variant(chosen);
    }
}
