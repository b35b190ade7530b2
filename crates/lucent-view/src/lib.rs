//! `lucent view`: the interactive editor window.
//!
//! A winit window presents through a `lucent-vk` [`lucent_vk::Swapchain`]. Each frame:
//! pending edits go through [`lucent_scene::Scene::apply`], then the one sync path
//! [`lucent_render::GpuScene::update_scene_changes`], the rasterizer (or, progressively, the
//! path tracer) renders the viewport into its own GPU image, which the display pass tone-maps
//! into the swapchain image without a trip through the CPU (its id AOV is what a click picks
//! from, one texel read back), and the egui UI (scene tree, inspector, render settings,
//! status bar) is drawn on top by `egui-ash-renderer`.
//!
//! Input reaches the app as [`input::Input`] events, from the window system or from a
//! `--script` ([`script`]); both take the same path through egui.

mod actions;
mod bench;
pub mod camera;
mod colour_field;
mod display;
mod display_copy;
mod display_pipeline;
mod editor;
mod error;
mod events;
mod file_dialog;
mod file_panel;
mod frame;
mod gfx;
mod gizmo;
mod history_panel;
pub mod input;
mod material_extensions;
mod material_panel;
mod node_panel;
mod render_panel;
pub mod script;
mod script_run;
mod settings;
mod tree;
mod ui;
mod variant_panel;
mod viewport;
mod viewproj;
pub use gizmo::{GIZMO_DEAD, GIZMO_SIZE};
pub use ui::{INSPECTOR_WIDTH, STATUS_HEIGHT, TREE_WIDTH};
mod window;

pub use error::ViewError;
pub use window::{run, EnvLoader, ViewOptions};
