//! The file dialog: `egui-file-dialog`, drawn by egui inside the window (no desktop portal or
//! toolkit needed, so it is the same on X11, Wayland and under Xvfb). It picks the scene
//! panel's file (then Open or Merge), the environment file (loaded at once), and where Save as
//! writes (Ctrl+Shift+S, and Ctrl+S for a document that has no file yet).

use std::path::{Path, PathBuf};

use egui_file_dialog::{DialogState, FileDialog};

/// What the picked path is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Purpose {
    SceneFile,
    Environment,
    SaveAs,
}

/// The one dialog that can be open, and what it is for.
#[derive(Default)]
pub(crate) struct Dialogs {
    open: Option<(Purpose, FileDialog)>,
}

const GLTF: &str = "glTF (.gltf, .glb)";
const ENVIRONMENT: &str = "Environment (.hdr, .exr)";
const SAVE_GLTF: &str = "glTF (.gltf + .bin)";
const SAVE_GLB: &str = "Binary glTF (.glb)";

impl Dialogs {
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }

    /// Opens the dialog for `purpose` in the folder of `current` (the document's or the
    /// environment's file; else the working directory), replacing any other. Save as offers
    /// `current`'s name (else `scene.gltf`).
    pub fn open(&mut self, purpose: Purpose, current: Option<&Path>) {
        let dir = current.and_then(Path::parent);
        let mut dialog = FileDialog::new().id("lucent file dialog");
        dialog = match purpose {
            Purpose::SceneFile => dialog
                .title("Choose a glTF file")
                .add_file_filter_extensions(GLTF, vec!["gltf", "glb"])
                .default_file_filter(GLTF),
            Purpose::Environment => dialog
                .title("Choose an environment")
                .add_file_filter_extensions(ENVIRONMENT, vec!["hdr", "exr"])
                .default_file_filter(ENVIRONMENT),
            Purpose::SaveAs => {
                let glb = current
                    .and_then(Path::extension)
                    .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
                dialog
                    .title("Save as")
                    .default_file_name(
                        current
                            .and_then(Path::file_name)
                            .and_then(|n| n.to_str())
                            .unwrap_or("scene.gltf"),
                    )
                    .add_save_extension(SAVE_GLTF, "gltf")
                    .add_save_extension(SAVE_GLB, "glb")
                    // The offered name keeps its extension: the dialog rewrites it to this.
                    .default_save_extension(if glb { SAVE_GLB } else { SAVE_GLTF })
            }
        };
        if let Some(dir) = dir.filter(|d| d.is_dir()) {
            dialog = dialog.initial_directory(dir.to_owned());
        }
        match purpose {
            Purpose::SaveAs => dialog.save_file(),
            Purpose::SceneFile | Purpose::Environment => dialog.pick_file(),
        }
        self.open = Some((purpose, dialog));
    }

    /// Draws the open dialog; returns the path once it is picked (the dialog then closes, as
    /// it does when cancelled).
    pub fn update(&mut self, ctx: &egui::Context) -> Option<(Purpose, PathBuf)> {
        let (purpose, dialog) = self.open.as_mut()?;
        dialog.update(ctx);
        let purpose = *purpose;
        let picked = dialog.take_picked();
        if picked.is_some() || !matches!(dialog.state(), DialogState::Open) {
            self.open = None;
        }
        picked.map(|p| (purpose, p))
    }
}
