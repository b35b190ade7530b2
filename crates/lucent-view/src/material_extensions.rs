//! The inspector's fields for the material extensions the renderers read: one group per
//! `KHR_materials_*` extension the material has, each factor a field (widgets
//! `inspector/material/<i>/<extension>/<property>` for scripts). A change is a merge patch
//! under `extensions`; the editor checks the result as it decodes it. Adding an extension to a
//! material is left to `lucent edit`.

use lucent_scene::doc::number::f64_of;
use lucent_scene::doc::Material;
use serde_json::{json, Map, Value};

use crate::colour_field::{colour_field, Colour};
use crate::material_panel::Drag;
use crate::ui::{positive_or_absent, UiState};

/// One factor of an extension.
enum Field {
    /// A number in `range`; `absent_is` is its value when the file leaves it out. With
    /// `zero_removes`, 0 means "absent" (a property whose absence means infinity).
    Number {
        key: &'static str,
        label: &'static str,
        absent_is: f32,
        range: (f32, f32),
        zero_removes: bool,
    },
    /// A linear RGB colour (the picker keeps it within 0–1; `specularColorFactor` may be
    /// larger in a file, and is shown and kept as it is until picked).
    Colour {
        key: &'static str,
        label: &'static str,
        absent_is: [f32; 3],
    },
}

const fn number(key: &'static str, label: &'static str, absent_is: f32, max: f32) -> Field {
    Field::Number {
        key,
        label,
        absent_is,
        range: (0.0, max),
        zero_removes: false,
    }
}

/// An index of refraction: at least 1 (the specification's lower bound).
const fn ior(key: &'static str, label: &'static str, absent_is: f32) -> Field {
    Field::Number {
        key,
        label,
        absent_is,
        range: (1.0, UNBOUNDED),
        zero_removes: false,
    }
}

const fn colour(key: &'static str, label: &'static str, absent_is: [f32; 3]) -> Field {
    Field::Colour {
        key,
        label,
        absent_is,
    }
}

const UNBOUNDED: f32 = f32::MAX;

/// The extensions and their factors, with the specification's defaults.
const EXTENSIONS: &[(&str, &[Field])] = &[
    (
        "KHR_materials_emissive_strength",
        &[number("emissiveStrength", "Strength", 1.0, UNBOUNDED)],
    ),
    ("KHR_materials_ior", &[ior("ior", "IOR", 1.5)]),
    (
        "KHR_materials_specular",
        &[
            number("specularFactor", "Specular", 1.0, 1.0),
            colour("specularColorFactor", "Colour", [1.0; 3]),
        ],
    ),
    (
        "KHR_materials_clearcoat",
        &[
            number("clearcoatFactor", "Clearcoat", 0.0, 1.0),
            number("clearcoatRoughnessFactor", "Roughness", 0.0, 1.0),
        ],
    ),
    (
        "KHR_materials_sheen",
        &[
            colour("sheenColorFactor", "Colour", [0.0; 3]),
            number("sheenRoughnessFactor", "Roughness", 0.0, 1.0),
        ],
    ),
    (
        "KHR_materials_transmission",
        &[number("transmissionFactor", "Transmission", 0.0, 1.0)],
    ),
    (
        "KHR_materials_diffuse_transmission",
        &[
            number(
                "diffuseTransmissionFactor",
                "Diffuse transmission",
                0.0,
                1.0,
            ),
            colour("diffuseTransmissionColorFactor", "Colour", [1.0; 3]),
        ],
    ),
    (
        "KHR_materials_volume",
        &[
            number("thicknessFactor", "Thickness", 0.0, UNBOUNDED),
            Field::Number {
                key: "attenuationDistance",
                label: "Attenuation distance (0: infinite)",
                absent_is: 0.0,
                range: (0.0, UNBOUNDED),
                zero_removes: true,
            },
            colour("attenuationColor", "Attenuation colour", [1.0; 3]),
        ],
    ),
    (
        "KHR_materials_iridescence",
        &[
            number("iridescenceFactor", "Iridescence", 0.0, 1.0),
            ior("iridescenceIor", "IOR", 1.3),
            number(
                "iridescenceThicknessMinimum",
                "Thickness min (nm)",
                100.0,
                UNBOUNDED,
            ),
            number(
                "iridescenceThicknessMaximum",
                "Thickness max (nm)",
                400.0,
                UNBOUNDED,
            ),
        ],
    ),
    (
        "KHR_materials_anisotropy",
        &[
            number("anisotropyStrength", "Strength", 0.0, 1.0),
            Field::Number {
                key: "anisotropyRotation",
                label: "Rotation (rad)",
                absent_is: 0.0,
                range: (-std::f32::consts::TAU, std::f32::consts::TAU),
                zero_removes: false,
            },
        ],
    ),
    (
        "KHR_materials_dispersion",
        &[number("dispersion", "Dispersion", 0.0, UNBOUNDED)],
    ),
];

/// The groups of the extensions `m` has; returns the `extensions` patch of what changed and
/// whether it came from a drag.
pub(crate) fn fields(
    ui: &mut egui::Ui,
    state: &mut UiState,
    index: usize,
    m: &Material,
) -> Option<(Value, Drag)> {
    let present = m.extensions.as_ref()?;
    let mut patch = Map::new();
    let mut drag = Drag::default();
    for (name, fields) in EXTENSIONS {
        let Some(Value::Object(ext)) = present.get(*name) else {
            continue;
        };
        let short = name.trim_start_matches("KHR_materials_");
        ui.label(egui::RichText::new(short).strong());
        let prefix = format!("inspector/material/{index}/{name}");
        let changed = group(ui, state, &prefix, ext, fields, &mut drag);
        if !changed.is_empty() {
            patch.insert((*name).into(), Value::Object(changed));
        }
    }
    (!patch.is_empty()).then(|| (Value::Object(patch), drag))
}

/// One extension's fields; returns the properties that changed.
fn group(
    ui: &mut egui::Ui,
    state: &mut UiState,
    prefix: &str,
    ext: &Map<String, Value>,
    fields: &[Field],
    drag: &mut Drag,
) -> Map<String, Value> {
    let mut changed = Map::new();
    egui::Grid::new(prefix).num_columns(2).show(ui, |ui| {
        for field in fields {
            match *field {
                Field::Number {
                    key,
                    label,
                    absent_is,
                    range,
                    zero_removes,
                } => {
                    ui.label(label);
                    let mut v = ext
                        .get(key)
                        .and_then(Value::as_f64)
                        .map_or(absent_is, |v| v as f32);
                    let r = ui.add(
                        egui::DragValue::new(&mut v)
                            .speed(0.01)
                            .range(range.0..=range.1)
                            .clamp_existing_to_range(false),
                    );
                    state.widgets.insert(format!("{prefix}/{key}"), r.rect);
                    drag.note(&r);
                    if r.changed() {
                        let value = if zero_removes {
                            positive_or_absent(v)
                        } else {
                            json!(f64_of(v))
                        };
                        changed.insert(key.into(), value);
                    }
                }
                Field::Colour {
                    key,
                    label,
                    absent_is,
                } => {
                    ui.label(label);
                    let mut c = rgb(ext.get(key)).unwrap_or(absent_is);
                    let widget = format!("{prefix}/{key}");
                    let (edited, d) = colour_field(ui, state, &widget, Colour::Rgb(&mut c));
                    drag.merge(d);
                    if edited {
                        changed.insert(key.into(), json!(c.map(f64_of)));
                    }
                }
            }
            ui.end_row();
        }
    });
    changed
}

fn rgb(v: Option<&Value>) -> Option<[f32; 3]> {
    let a = v?.as_array()?;
    let c = |i: usize| a.get(i).and_then(Value::as_f64).map(|x| x as f32);
    Some([c(0)?, c(1)?, c(2)?])
}
