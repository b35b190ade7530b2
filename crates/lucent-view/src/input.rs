//! Input events in window coordinates, the one form both the window system and scripts use.

use serde::Deserialize;

/// A mouse button.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Button {
    /// Left / primary.
    Left,
    /// Right / secondary.
    Right,
    /// Middle.
    Middle,
}

/// One input event (coordinates in logical window pixels).
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// The pointer moved to (x, y).
    MouseMove(f32, f32),
    /// A button went down or up at the pointer.
    MouseButton(Button, bool),
    /// Scrolled by lines (positive: up / away from the user).
    Scroll(f32),
    /// A key went down or up; `key` is an egui key name (`A`, `Z`, `F`, `Enter`, `Escape`, ...).
    Key {
        /// The key.
        key: egui::Key,
        /// Down (true) or up.
        pressed: bool,
    },
    /// The modifier state changed.
    Modifiers(egui::Modifiers),
    /// Typed text.
    Text(String),
    /// The window was resized (physical pixels).
    Resize(u32, u32),
    /// A file was dropped on the window.
    DropFile(std::path::PathBuf),
    /// The pointer left the window.
    PointerGone,
    /// The window was asked to close.
    Close,
}
