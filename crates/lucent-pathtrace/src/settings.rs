//! What a render is asked to do, and its GPU form (the `Globals` uniform block of
//! `shaders/common.glsl`, std140).

use std::mem::{offset_of, size_of};
use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use lucent_render::view::{Camera, Environment};

use crate::error::{PathTraceError, Result};

/// How to render one image.
#[derive(Debug, Clone, PartialEq)]
pub struct PathTraceSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The camera; its projection is used at aspect `width / height`.
    pub camera: Camera,
    /// What lights the scene from infinity and shows behind it.
    pub environment: Environment,
    /// Samples per pixel (sample 0 is the un-jittered pixel-centre ray).
    pub spp: u32,
    /// Maximum scattering events per path (0: only emission and the environment are seen,
    /// 1: direct lighting, ...).
    pub max_bounces: u32,
    /// Clamp each sample's luminance to this value (fireflies; biased). `None`: off.
    pub firefly_clamp: Option<f32>,
    /// Seed of the random sequences: the same inputs and seed give the same image.
    pub seed: u32,
    /// Samples per pixel per GPU dispatch (progress is reported between dispatches);
    /// `None` picks a batch of about [`AUTO_BATCH_PATHS`] paths.
    pub samples_per_batch: Option<u32>,
    /// Stop accumulating once this much time has gone into tracing (checked between
    /// dispatches, so at least one batch is traced); the frame holds the samples reached,
    /// which [`crate::RenderStats::spp`] reports. `None`: trace all `spp`.
    pub time_limit: Option<Duration>,
}

/// Paths per dispatch when [`PathTraceSettings::samples_per_batch`] is `None`: big enough to
/// keep a real GPU busy, small enough that a CPU implementation reports progress every second
/// or so.
pub const AUTO_BATCH_PATHS: u64 = 1 << 17;

impl Default for PathTraceSettings {
    fn default() -> Self {
        Self {
            width: 64,
            height: 64,
            camera: Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 0.8, 0.05, None),
            environment: Environment::Sky,
            spp: 16,
            max_bounces: 8,
            firefly_clamp: None,
            seed: 0,
            samples_per_batch: None,
            time_limit: None,
        }
    }
}

impl PathTraceSettings {
    /// Checks what the GPU side relies on.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(PathTraceError::InvalidSettings(m));
        if self.width == 0 || self.height == 0 {
            return bad(format!("image size {}x{}", self.width, self.height));
        }
        if self.width > 16384 || self.height > 16384 {
            return bad(format!(
                "image size {}x{} exceeds 16384",
                self.width, self.height
            ));
        }
        if self.spp == 0 {
            return bad("spp must be at least 1".into());
        }
        if self.samples_per_batch == Some(0) {
            return bad("samples_per_batch must be at least 1".into());
        }
        if let Some(c) = self.firefly_clamp {
            if c.is_nan() || c <= 0.0 {
                return bad(format!("firefly clamp {c} must be positive"));
            }
        }
        Ok(())
    }

    /// Samples per dispatch.
    pub fn batch_size(&self) -> u32 {
        let auto = || {
            let pixels = self.width as u64 * self.height as u64;
            (AUTO_BATCH_PATHS / pixels.max(1)).clamp(1, u32::MAX as u64) as u32
        };
        self.samples_per_batch
            .unwrap_or_else(auto)
            .clamp(1, self.spp)
    }
}

/// `Globals` (std140) of `shaders/common.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct GpuGlobals {
    pub clip_to_world: [f32; 16],
    pub camera_position: [f32; 4],
    pub camera_forward: [f32; 4],
    pub env_color: [f32; 4],
    /// width, height, total samples, seed
    pub size: [u32; 4],
    /// environment kind, equirect width, equirect height, max bounces
    pub env: [u32; 4],
    /// firefly clamp (0 = off), unused x3
    pub params: [f32; 4],
}

const _: () = assert!(size_of::<GpuGlobals>() == 160);
const _: () = assert!(offset_of!(GpuGlobals, camera_position) == 64);
const _: () = assert!(offset_of!(GpuGlobals, size) == 112);
const _: () = assert!(offset_of!(GpuGlobals, params) == 144);

impl GpuGlobals {
    /// The block for `settings`; `env` = (kind, width, height) from the environment module.
    pub fn new(settings: &PathTraceSettings, env: [u32; 3], env_color: [f32; 3]) -> Self {
        let cam = &settings.camera;
        let aspect = settings.width as f32 / settings.height as f32;
        let clip_to_world = (cam.projection_matrix(aspect) * cam.view()).inverse();
        let forward = (-cam.world_from_camera.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
        Self {
            clip_to_world: clip_to_world.to_cols_array(),
            camera_position: cam.position().extend(1.0).to_array(),
            camera_forward: forward.extend(0.0).to_array(),
            env_color: [env_color[0], env_color[1], env_color[2], 0.0],
            size: [settings.width, settings.height, settings.spp, settings.seed],
            env: [env[0], env[1], env[2], settings.max_bounces],
            params: [settings.firefly_clamp.unwrap_or(0.0), 0.0, 0.0, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_cover_small_images_in_one_dispatch() {
        let s = PathTraceSettings {
            width: 32,
            height: 32,
            spp: 64,
            ..Default::default()
        };
        assert_eq!(s.batch_size(), 64);
        let big = PathTraceSettings {
            width: 1920,
            height: 1080,
            spp: 64,
            ..Default::default()
        };
        assert_eq!(big.batch_size(), 1);
        let fixed = PathTraceSettings {
            samples_per_batch: Some(3),
            ..s
        };
        assert_eq!(fixed.batch_size(), 3);
    }

    #[test]
    fn bad_settings_are_rejected() {
        let s = PathTraceSettings {
            width: 0,
            ..Default::default()
        };
        assert!(s.validate().is_err());
        let s = PathTraceSettings {
            spp: 0,
            ..Default::default()
        };
        assert!(s.validate().is_err());
        let s = PathTraceSettings {
            firefly_clamp: Some(f32::NAN),
            ..Default::default()
        };
        assert!(s.validate().is_err());
        assert!(PathTraceSettings::default().validate().is_ok());
    }
}
