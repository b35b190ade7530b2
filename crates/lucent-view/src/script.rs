//! Scripted runs (`--script steps.json`): a JSON array of steps, run one after another from the
//! first frame on. Input steps are delivered like window-system input; `wait_frames` and
//! `wait_until_selected` let frames pass; assertions check the editor state and end the run
//! with an error when they fail.
//!
//! ```json
//! [
//!   {"step": "wait_frames", "frames": 2},
//!   {"step": "click", "x": 400, "y": 300},
//!   {"step": "assert_selection", "node": "WheelFront"},
//!   {"step": "key", "key": "Z", "ctrl": true},
//!   {"step": "screenshot", "path": "shot.png"}
//! ]
//! ```

use std::path::{Path, PathBuf};

use lucent_scene::editor::{NodeRef, ScriptEdit};
use serde::Deserialize;

use crate::error::ViewError;
use crate::input::Button;

/// One step of a script.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    /// Move the pointer to window coordinates.
    MouseMove {
        /// X, logical pixels.
        x: f32,
        /// Y, logical pixels.
        y: f32,
    },
    /// Press a button at the pointer.
    MousePress {
        /// Which (default left).
        #[serde(default = "left")]
        button: Button,
    },
    /// Release a button at the pointer.
    MouseRelease {
        /// Which (default left).
        #[serde(default = "left")]
        button: Button,
    },
    /// Move, press and release (over two frames).
    Click {
        /// X.
        x: f32,
        /// Y.
        y: f32,
        /// Which (default left).
        #[serde(default = "left")]
        button: Button,
    },
    /// Move the pointer to a named widget's centre (plus an offset): `tree/<node name>`,
    /// `menu/<item>`, `inspector/translation/x` (`rotation`, `scale`; `x`, `y`, `z`), as the
    /// UI laid them out in the last frame. Fails when no such widget is on screen.
    MoveToWidget {
        /// The widget's name.
        widget: String,
        /// Offset right, logical pixels.
        #[serde(default)]
        dx: f32,
        /// Offset down.
        #[serde(default)]
        dy: f32,
    },
    /// Move to a named widget's centre, press and release (over two frames).
    ClickWidget {
        /// The widget's name.
        widget: String,
        /// Which (default left).
        #[serde(default = "left")]
        button: Button,
    },
    /// Press and release a key (an egui key name: `A`…`Z`, `F`, `Enter`, `Escape`, ...).
    Key {
        /// The key.
        key: String,
        /// Hold Ctrl.
        #[serde(default)]
        ctrl: bool,
        /// Hold Shift.
        #[serde(default)]
        shift: bool,
    },
    /// Hold a key down (until `key_up`), as for flying the camera.
    KeyDown {
        /// The key.
        key: String,
    },
    /// Let a held key go.
    KeyUp {
        /// The key.
        key: String,
    },
    /// Type text.
    Text {
        /// The text.
        text: String,
    },
    /// Scroll by lines at the pointer.
    Scroll {
        /// Lines (positive: zoom in).
        delta: f32,
    },
    /// Resize the window (logical pixels).
    Resize {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// Drop a file on the window (opens it).
    DropFile {
        /// The file.
        path: PathBuf,
    },
    /// Apply an edit as the UI would (the `lucent edit --script` syntax).
    Edit {
        /// The edit.
        edit: ScriptEdit,
    },
    /// Show a `KHR_materials_variants` variant by index (`null`: as authored), as the
    /// inspector's selector does.
    SetVariant {
        /// The variant.
        variant: Option<usize>,
    },
    /// Let frames pass.
    WaitFrames {
        /// How many.
        frames: u32,
    },
    /// Let frames pass until `node` is selected (at most `max_frames`, then fail).
    WaitUntilSelected {
        /// The node.
        node: NodeRef,
        /// The limit.
        #[serde(default = "many_frames")]
        max_frames: u32,
    },
    /// Save the document to this file (.gltf or .glb) through the lossless saver, as
    /// File ▸ Save as does; later Ctrl+S saves there too.
    SaveAs {
        /// The file.
        path: PathBuf,
    },
    /// Write the window's image (scene and UI) to a PNG.
    Screenshot {
        /// The file.
        path: PathBuf,
    },
    /// The selection is this node (`null`: nothing selected).
    AssertSelection {
        /// The node.
        node: Option<NodeRef>,
    },
    /// A node's local TRS (the parts given) within `tolerance` (default 1e-6).
    AssertTrs {
        /// The node.
        node: NodeRef,
        /// Translation.
        #[serde(default)]
        translation: Option<[f32; 3]>,
        /// Rotation quaternion (x, y, z, w).
        #[serde(default)]
        rotation: Option<[f32; 4]>,
        /// Scale.
        #[serde(default)]
        scale: Option<[f32; 3]>,
        /// Largest difference per component.
        #[serde(default = "tolerance")]
        tolerance: f32,
    },
    /// A node's parent (`null`: a root).
    AssertParent {
        /// The node.
        node: NodeRef,
        /// Its expected parent.
        parent: Option<NodeRef>,
    },
    /// The document holds this many nodes.
    AssertNodeCount {
        /// The count.
        count: usize,
    },
    /// The editor history holds this many undoable edits.
    AssertHistory {
        /// The count.
        len: usize,
    },
    /// The document has (or has no) unsaved changes.
    AssertDirty {
        /// Expected.
        dirty: bool,
    },
    /// The last sync that uploaded anything wrote exactly this many render-node entries (and
    /// at most this many TLAS instances).
    AssertLastSync {
        /// Render-node SSBO entries written.
        render_node_entries: usize,
    },
    /// Change render settings as the panel would (only the parts given).
    RenderSettings {
        /// `raster` or `path_trace`.
        #[serde(default)]
        mode: Option<String>,
        /// `sky`, `white`, `black`, or an .hdr / .exr file.
        #[serde(default)]
        environment: Option<String>,
        /// `pbr-neutral`, `agx` or `aces` (as `lucent render --tone-mapper`).
        #[serde(default)]
        tone_mapper: Option<String>,
        /// Exposure in EV.
        #[serde(default)]
        exposure: Option<f32>,
        /// Path tracing's sample target.
        #[serde(default)]
        spp: Option<u32>,
        /// Path tracing's bounce limit.
        #[serde(default)]
        bounces: Option<u32>,
        /// Raster shadow-map size (0: no shadows).
        #[serde(default)]
        shadow_map_size: Option<u32>,
        /// `beauty`, `id`, `material`, `normal`, `albedo` or `depth`.
        #[serde(default)]
        aov: Option<String>,
        /// Wait for vertical blank (the render panel's VSync box).
        #[serde(default)]
        vsync: Option<bool>,
    },
    /// Let frames pass until path tracing has accumulated `spp` samples per pixel (at most
    /// `max_frames`, then fail).
    WaitSpp {
        /// The samples per pixel.
        spp: u32,
        /// The limit.
        #[serde(default = "many_frames")]
        max_frames: u32,
    },
    /// Path tracing has accumulated exactly this many samples per pixel for what is on screen.
    AssertSpp {
        /// The samples per pixel.
        spp: u32,
    },
    /// The status bar shows a measured frame rate (frames were timed; no threshold).
    AssertFpsReported,
    /// The swapchain presents with vertical sync (FIFO) or without it (MAILBOX or IMMEDIATE).
    AssertVsync {
        /// Expected.
        vsync: bool,
    },
    /// The window lives on this window system (`x11` or `wayland`): winit picks Wayland
    /// when `WAYLAND_DISPLAY` names a compositor, else X11.
    AssertWindowSystem {
        /// Expected.
        system: String,
    },
    /// Remember the viewport camera, for `assert_camera_moved`.
    MarkCamera,
    /// Since `mark_camera`, the eye moved along one of the marked view's axes (`forward`,
    /// `back`, `right`, `left`, `up`, `down`: at least 90 % of the way along it), or did not
    /// move (`none`).
    AssertCameraMoved {
        /// The axis.
        along: String,
    },
    /// The viewport's renderer (`raster` or `path_trace`).
    AssertRenderMode {
        /// The mode's name.
        mode: String,
    },
    /// Quit (as Ctrl+Q).
    Quit,
}

fn left() -> Button {
    Button::Left
}
fn many_frames() -> u32 {
    10_000
}
fn tolerance() -> f32 {
    1e-6
}

/// Reads a script file.
pub fn load(path: &Path) -> Result<Vec<Step>, ViewError> {
    let text = std::fs::read_to_string(path).map_err(|e| ViewError::Script {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| ViewError::Script {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

/// Resolves a script key name.
pub fn key(name: &str) -> Option<egui::Key> {
    egui::Key::from_name(name).or_else(|| egui::Key::from_name(&name.to_ascii_uppercase()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_parse_and_unknown_fields_are_refused() {
        let steps: Vec<Step> = serde_json::from_str(
            r#"[{"step":"click","x":1,"y":2},{"step":"key","key":"z","ctrl":true},
               {"step":"assert_selection","node":"WheelFront"},{"step":"assert_selection","node":null},
               {"step":"edit","edit":{"op":"translate","node":"Car","offset":[1,0,0]}}]"#,
        )
        .unwrap();
        assert_eq!(steps.len(), 5);
        assert!(
            matches!(&steps[0], Step::Click { x, y, button: Button::Left } if *x == 1.0 && *y == 2.0)
        );
        assert!(
            serde_json::from_str::<Vec<Step>>(r#"[{"step":"click","x":1,"y":2,"z":3}]"#).is_err()
        );
        assert_eq!(key("z"), Some(egui::Key::Z));
        assert_eq!(key("Enter"), Some(egui::Key::Enter));
    }
}
