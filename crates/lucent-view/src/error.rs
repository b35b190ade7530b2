//! Typed errors of the window.

use std::path::PathBuf;

/// Everything that can end a `lucent view` session with an error.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// Vulkan (context, swapchain, presenting).
    #[error(transparent)]
    Vulkan(#[from] lucent_vk::VkError),
    /// The GPU scene or its sync.
    #[error("GPU scene: {0}")]
    Render(#[from] lucent_render::RenderError),
    /// The rasterizer.
    #[error("rasterizer: {0}")]
    Raster(#[from] lucent_raster::RasterError),
    /// The UI renderer.
    #[error("UI renderer: {0}")]
    Ui(#[from] egui_ash_renderer::RendererError),
    /// The window system.
    #[error("window system: {0}")]
    Window(String),
    /// A script could not be read or parsed.
    #[error("script {path}: {message}")]
    Script {
        /// The script file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A script assertion failed (step number counted from 1).
    #[error("script step {step}: {message}")]
    Assertion {
        /// The step.
        step: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// Writing a file (screenshot, record, save) failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The validation layer reported problems (with `--validate`).
    #[error("the validation layer reported {count} problem(s); first: {first}")]
    Validation {
        /// How many.
        count: usize,
        /// The first message.
        first: String,
    },
}
