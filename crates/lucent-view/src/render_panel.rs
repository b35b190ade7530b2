//! The render-settings panel: renderer, path-tracing sample target and bounces, raster shadow
//! maps, environment, tone mapper, exposure, AOV view, vsync.

use std::path::{Path, PathBuf};

use lucent_render::output::ToneMapper;

use crate::file_dialog::Purpose;
use crate::settings::{AovView, EnvChoice, RenderMode};
use crate::ui::UiState;

/// Shadow-map sizes offered for the rasterizer (0: off).
const SHADOW_MAP_SIZES: [(u32, &str); 5] = [
    (0, "Off"),
    (512, "512"),
    (1024, "1024"),
    (2048, "2048"),
    (4096, "4096"),
];

const TONE_MAPPERS: [(ToneMapper, &str); 3] = [
    (ToneMapper::PbrNeutral, "PBR Neutral"),
    (ToneMapper::Agx, "AgX"),
    (ToneMapper::AcesFit, "ACES (fit)"),
];

pub(crate) fn show(ui: &mut egui::Ui, state: &mut UiState) {
    ui.heading("Render");
    mode(ui, state);
    let r = &mut state.render;
    ui.add_enabled_ui(r.mode == RenderMode::PathTrace, |ui| {
        egui::Grid::new("pathtrace").num_columns(2).show(ui, |ui| {
            ui.label("Samples (spp)");
            ui.add(egui::DragValue::new(&mut r.spp_target).range(1..=65536));
            ui.end_row();
            ui.label("Bounces");
            ui.add(egui::DragValue::new(&mut r.bounces).range(0..=64));
            ui.end_row();
        });
    });
    let r = &mut state.render;
    ui.add_enabled_ui(r.mode == RenderMode::Raster, |ui| {
        ui.horizontal(|ui| {
            ui.label("Shadow maps");
            choice(ui, "shadow maps", &mut r.shadow_map_size, SHADOW_MAP_SIZES);
        });
    });
    environment(ui, state);
    let d = &mut state.display;
    egui::Grid::new("display").num_columns(2).show(ui, |ui| {
        ui.label("Tone mapper");
        choice(ui, "tone mapper", &mut d.tone_mapper, TONE_MAPPERS);
        ui.end_row();
        ui.label("Exposure (EV)");
        ui.add(egui::Slider::new(&mut d.exposure, -8.0..=8.0).step_by(0.1));
        ui.end_row();
        ui.label("View");
        choice(
            ui,
            "aov",
            &mut state.render.aov,
            AovView::ALL.map(|a| (a, a.label())),
        );
        ui.end_row();
    });
    ui.checkbox(&mut state.vsync, "VSync");
}

/// A combo box choosing `value` among `options` (value, label).
fn choice<T: PartialEq + Copy, const N: usize>(
    ui: &mut egui::Ui,
    id: &str,
    value: &mut T,
    options: [(T, &str); N],
) {
    let current = options
        .iter()
        .find(|(v, _)| v == value)
        .map_or("?", |(_, label)| label);
    egui::ComboBox::from_id_salt(id)
        .selected_text(current)
        .show_ui(ui, |ui| {
            for (v, label) in options {
                ui.selectable_value(value, v, label);
            }
        });
}

fn mode(ui: &mut egui::Ui, state: &mut UiState) {
    let r = &mut state.render;
    ui.horizontal(|ui| {
        ui.radio_value(&mut r.mode, RenderMode::Raster, "Raster");
        let pt = ui.add_enabled(
            state.pathtrace_unavailable.is_none(),
            egui::RadioButton::new(r.mode == RenderMode::PathTrace, "Path tracing"),
        );
        state.widgets.insert("render/path_tracing".into(), pt.rect);
        if let Some(why) = &state.pathtrace_unavailable {
            pt.on_disabled_hover_text(why.as_str());
        } else if pt.clicked() {
            r.mode = RenderMode::PathTrace;
        }
    });
    if let Some(why) = &state.pathtrace_unavailable {
        ui.small(format!("Path tracing unavailable: {why}"));
    }
}

fn environment(ui: &mut egui::Ui, state: &mut UiState) {
    let r = &mut state.render;
    ui.horizontal(|ui| {
        ui.label("Environment");
        for (choice, name) in [
            (EnvChoice::Sky, "Sky"),
            (EnvChoice::White, "White"),
            (EnvChoice::Black, "Black"),
        ] {
            if ui.selectable_label(r.env == choice, name).clicked() && r.env != choice {
                r.set_builtin(choice);
            }
        }
    });
    ui.horizontal(|ui| {
        let field = egui::TextEdit::singleline(&mut state.env_path)
            .hint_text(".hdr / .exr file")
            .desired_width(150.0);
        let edited = ui.add(field);
        let entered = edited.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let browse = ui.button("…").on_hover_text("choose an environment file");
        state.widgets.insert("env/browse".into(), browse.rect);
        if browse.clicked() {
            let current = Path::new(state.env_path.trim());
            state.dialogs.open(Purpose::Environment, Some(current));
        }
        if (ui.button("Load").clicked() || entered) && !state.env_path.trim().is_empty() {
            state.env_request = Some(PathBuf::from(state.env_path.trim()));
        }
    });
    if let EnvChoice::File(p) = &r.env {
        ui.small(format!("using {}", p.display()));
    }
}
