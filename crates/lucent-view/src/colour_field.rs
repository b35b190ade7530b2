//! A colour button whose picker edits live. egui reports a change on every frame of a drag
//! inside the picker's popup (not a drag of the button), so without this each frame of one
//! pick would be its own undo step: here every change while the same popup stays open is one
//! live edit.

use crate::material_panel::Drag;
use crate::ui::UiState;

/// The colour a field edits.
pub(crate) enum Colour<'a> {
    Rgb(&'a mut [f32; 3]),
    /// Alpha unmultiplied.
    Rgba(&'a mut [f32; 4]),
}

/// Shows the button (widget `name` for scripts; its open picker is `name/picker`); returns
/// whether the colour changed and how to queue the edit (`UiState::queue`).
pub(crate) fn colour_field(
    ui: &mut egui::Ui,
    state: &mut UiState,
    name: &str,
    colour: Colour,
) -> (bool, Drag) {
    // The id egui's colour button gives its popup: the next automatic id, salted.
    let popup_id = ui.auto_id_with("popup");
    let response = match colour {
        Colour::Rgb(c) => ui.color_edit_button_rgb(c),
        Colour::Rgba(c) => ui.color_edit_button_rgba_unmultiplied(c),
    };
    state.widgets.insert(name.to_owned(), response.rect);
    let open = egui::Popup::is_id_open(ui.ctx(), popup_id);
    if let Some(rect) = open
        .then(|| ui.ctx().memory(|m| m.area_rect(popup_id)))
        .flatten()
    {
        state.widgets.insert(format!("{name}/picker"), rect);
    }
    let changed = response.changed();
    let picking = open && changed;
    let started = picking && state.colour_picking != Some(popup_id);
    if picking {
        state.colour_picking = Some(popup_id);
    } else if !open && state.colour_picking == Some(popup_id) {
        state.colour_picking = None;
    }
    let drag = Drag {
        dragging: picking,
        started,
    };
    (changed, drag)
}
