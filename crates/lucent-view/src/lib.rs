//! `lucent view`: the interactive editor window.
//!
//! A winit window presents through a `lucent-vk` [`lucent_vk::Swapchain`]. Each frame:
//! pending edits go through [`lucent_scene::Scene::apply`], then the one sync path
//! [`lucent_render::GpuScene::update_scene_changes`], the rasterizer renders the viewport (its
//! image is shown as an egui texture; its id AOV is what a click picks from), and the egui UI
//! (scene tree, inspector, render settings, status bar) is drawn on top by `egui-ash-renderer`.
//!
//! Input reaches the app as [`input::Input`] events, from the window system or from a
//! `--script` ([`script`]); both take the same path through egui.

pub mod camera;
mod editor;
mod error;
pub mod input;
pub mod script;
mod ui;
pub use ui::{INSPECTOR_WIDTH, STATUS_HEIGHT, TREE_WIDTH};
mod window;

pub use error::ViewError;
pub use window::{run, ViewOptions};
