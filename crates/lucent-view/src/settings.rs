//! What the render-settings panel controls: which renderer, its parameters, the environment
//! (these re-render when changed) and the display transform (tone mapper, exposure: applied
//! by the display pass, no re-render).

use std::path::PathBuf;

use lucent_render::output::ToneMapper;
use lucent_render::view::Environment;

/// Which renderer draws the viewport.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RenderMode {
    Raster,
    PathTrace,
}

/// The environment choices of the panel.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EnvChoice {
    Sky,
    White,
    Black,
    /// An equirectangular .hdr / .exr file.
    File(PathBuf),
}

/// What the viewport shows: the beauty image (tone-mapped on the GPU) or one AOV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AovView {
    Beauty,
    Id,
    Material,
    Normal,
    Albedo,
    Depth,
}

impl AovView {
    pub const ALL: [AovView; 6] = [
        AovView::Beauty,
        AovView::Id,
        AovView::Material,
        AovView::Normal,
        AovView::Albedo,
        AovView::Depth,
    ];

    pub fn label(self) -> &'static str {
        match self {
            AovView::Beauty => "Beauty",
            AovView::Id => "Id",
            AovView::Material => "Material",
            AovView::Normal => "Normal",
            AovView::Albedo => "Albedo",
            AovView::Depth => "Depth",
        }
    }

    /// The AOV of the headless writer this view shows (None: beauty).
    pub fn aov(self) -> Option<lucent_render::output::Aov> {
        use lucent_render::output::Aov;
        Some(match self {
            AovView::Beauty => return None,
            AovView::Id => Aov::Id,
            AovView::Material => Aov::Material,
            AovView::Normal => Aov::Normal,
            AovView::Albedo => Aov::Albedo,
            AovView::Depth => Aov::Depth,
        })
    }
}

/// Settings that change the rendered image.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RenderSettings {
    pub mode: RenderMode,
    /// Path tracing stops accumulating at this many samples per pixel.
    pub spp_target: u32,
    /// Samples per pixel per frame (one dispatch): small, so input is never held up long.
    pub samples_per_frame: u32,
    pub bounces: u32,
    /// Path tracing renders at 1 / `trace_divisor` of the viewport resolution.
    pub trace_divisor: u32,
    /// Raster colour-pass samples (1 or 4).
    pub msaa: u32,
    /// Raster shadow-map size in texels (0: no shadows).
    pub shadow_map_size: u32,
    pub env: EnvChoice,
    /// The loaded environment of `env` (kept here so a change of `env` re-renders).
    pub environment: EnvHandle,
    pub aov: AovView,
    /// Show the beauty image the way the first version of the window did, for comparison
    /// (`--cpu-display`): the frame read back, tone-mapped on the CPU (PBR Neutral, 0 EV)
    /// and uploaded again as screen values.
    pub cpu_display: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            mode: RenderMode::Raster,
            spp_target: 64,
            samples_per_frame: 1,
            bounces: 8,
            trace_divisor: 2,
            msaa: 4,
            shadow_map_size: lucent_raster::DEFAULT_SHADOW_MAP_SIZE,
            env: EnvChoice::Sky,
            environment: EnvHandle::new(Environment::Sky),
            aov: AovView::Beauty,
            cpu_display: false,
        }
    }
}

impl RenderSettings {
    /// Chooses a built-in environment (a file goes through [`RenderSettings::set_file`]).
    pub fn set_builtin(&mut self, choice: EnvChoice) {
        let env = match &choice {
            EnvChoice::Sky => Environment::Sky,
            EnvChoice::White => Environment::Uniform([1.0; 3]),
            EnvChoice::Black => Environment::Uniform([0.0; 3]),
            EnvChoice::File(_) => return,
        };
        self.env = choice;
        self.environment = EnvHandle::new(env);
    }

    /// Uses an environment loaded from `path`.
    pub fn set_file(&mut self, path: PathBuf, env: Environment) {
        self.env = EnvChoice::File(path);
        self.environment = EnvHandle::new(env);
    }

    /// Whether `other` renders the same image (the sample target only says when to stop:
    /// raising it goes on accumulating).
    pub fn same_image(&self, other: &RenderSettings) -> bool {
        let target = RenderSettings {
            spp_target: other.spp_target,
            ..self.clone()
        };
        target == *other
    }

    /// The path tracer's image size for a viewport of `size`.
    pub fn trace_size(&self, (w, h): (u32, u32)) -> (u32, u32) {
        let d = self.trace_divisor.max(1);
        (w.div_ceil(d).max(1), h.div_ceil(d).max(1))
    }
}

/// A shared environment, compared by identity (an HDR image is too big to compare every
/// frame; a new choice makes a new handle).
#[derive(Debug, Clone)]
pub(crate) struct EnvHandle(std::sync::Arc<Environment>);

impl EnvHandle {
    pub fn new(env: Environment) -> EnvHandle {
        EnvHandle(std::sync::Arc::new(env))
    }

    pub fn get(&self) -> &Environment {
        &self.0
    }
}

impl PartialEq for EnvHandle {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// How the display pass turns radiance into screen values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DisplaySettings {
    pub tone_mapper: ToneMapper,
    pub exposure: f32,
}

impl Default for DisplaySettings {
    fn default() -> Self {
        DisplaySettings {
            tone_mapper: ToneMapper::PbrNeutral,
            exposure: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_size_rounds_up_and_never_reaches_zero() {
        let s = RenderSettings::default();
        assert_eq!(s.trace_size((781, 696)), (391, 348));
        assert_eq!(s.trace_size((1, 1)), (1, 1));
        let full = RenderSettings {
            trace_divisor: 1,
            ..Default::default()
        };
        assert_eq!(full.trace_size((781, 696)), (781, 696));
    }

    #[test]
    fn only_the_sample_target_keeps_the_image() {
        let a = RenderSettings::default();
        let more = RenderSettings {
            spp_target: a.spp_target * 2,
            ..a.clone()
        };
        assert!(a.same_image(&more));
        let deeper = RenderSettings {
            bounces: a.bounces + 1,
            ..a.clone()
        };
        assert!(!a.same_image(&deeper));
        let mut black = a.clone();
        black.set_builtin(EnvChoice::Black);
        assert!(!a.same_image(&black));
        assert_eq!(black.env, EnvChoice::Black);
    }

    #[test]
    fn environments_compare_by_identity() {
        let a = EnvHandle::new(Environment::Sky);
        assert_eq!(a, a.clone());
        assert_ne!(a, EnvHandle::new(Environment::Sky));
    }
}
