//! The environment on the GPU: which kind, the equirect map as an RGBA32F texture, and the CDF
//! that importance-samples it.
//!
//! Mapping (identical in `shaders/environment.glsl`): `u = 0.5 + atan2(dir.x, -dir.z) / 2π`,
//! `v = acos(dir.y) / π`; texel row 0 is `v = 0` (straight up, +Y), `u = 0.5` looks down −Z.
//!
//! Sampling density: texel (row r, column c) is chosen with probability proportional to
//! `luminance × sin θ_r` (θ_r at the row centre), which is the texel's radiance weighted by
//! the solid angle it covers. The CDF is stored normalised: `height + 1` marginal entries over
//! rows, then per row `width + 1` conditional entries, each running from 0 to 1.

use std::f64::consts::PI;

use glam::Vec3;
use lucent_render::view::Environment;
use lucent_vk::{
    vk, AddressMode, Buffer, BufferDesc, Context, Filter, Image, ImageDesc, MemLocation,
    MipmapMode, Sampler, SamplerDesc, StagingUploader,
};

use crate::error::{PathTraceError, Result};

/// `Globals.env.x` values.
pub(crate) const ENV_SKY: u32 = 0;
pub(crate) const ENV_UNIFORM: u32 = 1;
pub(crate) const ENV_EQUIRECT: u32 = 2;

/// Equirect texture coordinates of a world direction.
pub fn direction_to_uv(dir: Vec3) -> [f32; 2] {
    let d = dir.normalize_or(Vec3::Y);
    let u = 0.5 + d.x.atan2(-d.z) / std::f32::consts::TAU;
    let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    [u, v]
}

/// The world direction at equirect texture coordinates (inverse of [`direction_to_uv`]).
pub fn uv_to_direction(uv: [f32; 2]) -> Vec3 {
    let phi = std::f32::consts::TAU * (uv[0] - 0.5);
    let theta = std::f32::consts::PI * uv[1];
    let s = theta.sin();
    Vec3::new(s * phi.sin(), theta.cos(), -s * phi.cos())
}

fn luminance(c: [f32; 4]) -> f64 {
    let l = 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
    if l.is_finite() {
        l.max(0.0)
    } else {
        0.0
    }
}

/// The normalised sampling CDF of an equirect map (layout in the module docs). A black map
/// falls back to sampling by solid angle alone.
pub fn equirect_cdf(width: u32, height: u32, texels: &[[f32; 4]]) -> Vec<f32> {
    let (w, h) = (width as usize, height as usize);
    let mut weights = vec![0f64; w * h];
    let mut total = 0.0;
    for r in 0..h {
        let sin_theta = ((r as f64 + 0.5) / h as f64 * PI).sin();
        for c in 0..w {
            let x = luminance(texels[r * w + c]) * sin_theta;
            weights[r * w + c] = x;
            total += x;
        }
    }
    if total <= 0.0 {
        for r in 0..h {
            let sin_theta = ((r as f64 + 0.5) / h as f64 * PI).sin();
            weights[r * w..(r + 1) * w].fill(sin_theta);
        }
    }
    let mut marginal = Vec::with_capacity(h + 1);
    let mut conditional = Vec::with_capacity(h * (w + 1));
    let row_sums: Vec<f64> = (0..h)
        .map(|r| weights[r * w..(r + 1) * w].iter().sum())
        .collect();
    let grand: f64 = row_sums.iter().sum();
    let mut acc = 0.0;
    marginal.push(0.0);
    for (r, &row_sum) in row_sums.iter().enumerate() {
        acc += row_sum;
        marginal.push(if r + 1 == h {
            1.0
        } else {
            (acc / grand) as f32
        });
        let mut racc = 0.0;
        conditional.push(0.0);
        for c in 0..w {
            racc += weights[r * w + c];
            let v = if c + 1 == w {
                1.0
            } else if row_sum > 0.0 {
                racc / row_sum
            } else {
                (c + 1) as f64 / w as f64
            };
            conditional.push(v as f32);
        }
    }
    marginal.extend(conditional);
    marginal
}

/// What the shaders need of the environment.
pub(crate) struct EnvResources {
    /// The environment these resources were made for (re-used while it stays equal).
    source: Environment,
    pub kind: u32,
    pub size: [u32; 2],
    pub color: [f32; 3],
    pub image: Image,
    pub sampler: Sampler,
    pub cdf: Buffer,
}

impl EnvResources {
    /// Uploads `env` (a 1×1 placeholder map and CDF for the analytic kinds, so every binding
    /// is always valid).
    pub fn new(ctx: &Context, env: &Environment) -> Result<Self> {
        let placeholder = ([[0f32; 4]].to_vec(), equirect_cdf(1, 1, &[[1.0; 4]]));
        let (kind, color, (w, h), (texels, cdf)) = match env {
            Environment::Sky => (ENV_SKY, [0.0; 3], (1, 1), placeholder),
            Environment::Uniform(c) => (ENV_UNIFORM, *c, (1, 1), placeholder),
            Environment::Equirect {
                width,
                height,
                texels,
            } => {
                if *width == 0 || *height == 0 || texels.len() != *width as usize * *height as usize
                {
                    return Err(PathTraceError::InvalidEnvironment(format!(
                        "{width}x{height} map with {} texels",
                        texels.len()
                    )));
                }
                let cdf = equirect_cdf(*width, *height, texels);
                (
                    ENV_EQUIRECT,
                    [0.0; 3],
                    (*width, *height),
                    (texels.clone(), cdf),
                )
            }
        };
        let image = Image::create(
            ctx,
            &ImageDesc::new(
                "path tracer environment",
                w,
                h,
                vk::Format::R32G32B32A32_SFLOAT,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            ),
        )?;
        let mut parts = Partial {
            image: Some(image),
            ..Default::default()
        };
        match Self::fill(ctx, &mut parts, &texels, &cdf) {
            Ok(()) => Ok(Self {
                source: env.clone(),
                kind,
                size: [w, h],
                color,
                image: parts.image.take().expect("created"),
                sampler: parts.sampler.take().expect("created"),
                cdf: parts.cdf.take().expect("created"),
            }),
            Err(e) => {
                parts.destroy(ctx);
                Err(e)
            }
        }
    }

    fn fill(ctx: &Context, parts: &mut Partial, texels: &[[f32; 4]], cdf: &[f32]) -> Result<()> {
        let image = parts.image.as_ref().expect("created");
        // Row chunks keep the staging buffer small whatever the map's size.
        let row_bytes = image.width() as u64 * 16;
        let mut up = StagingUploader::new(ctx, (row_bytes * 64).max(1 << 20))?;
        let r = up
            .write_image(
                ctx,
                image,
                0,
                bytemuck::cast_slice(texels),
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            )
            .and_then(|()| up.flush(ctx));
        up.destroy(ctx);
        r?;
        // Bilinear, wrapping around in u, clamped at the poles.
        parts.sampler = Some(Sampler::create(
            ctx,
            &SamplerDesc {
                mag_filter: Filter::Linear,
                min_filter: Filter::Linear,
                mipmap_mode: MipmapMode::Nearest,
                address_u: AddressMode::Repeat,
                address_v: AddressMode::ClampToEdge,
                address_w: AddressMode::ClampToEdge,
                max_anisotropy: None,
                max_lod: Some(0.0),
                compare: None,
            },
        )?);
        let mut buf = Buffer::create(
            ctx,
            &BufferDesc::new(
                "path tracer environment CDF",
                (cdf.len() * 4) as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemLocation::CpuToGpu,
            ),
        )?;
        let w = buf.write_pod(0, cdf);
        parts.cdf = Some(buf);
        Ok(w?)
    }

    /// Whether these resources already represent `env`.
    pub fn matches(&self, env: &Environment) -> bool {
        &self.source == env
    }

    pub fn destroy(self, ctx: &Context) {
        self.image.destroy(ctx);
        self.sampler.destroy(ctx);
        self.cdf.destroy(ctx);
    }
}

/// Resources created so far, destroyed on an error path.
#[derive(Default)]
struct Partial {
    image: Option<Image>,
    sampler: Option<Sampler>,
    cdf: Option<Buffer>,
}

impl Partial {
    fn destroy(self, ctx: &Context) {
        if let Some(x) = self.image {
            x.destroy(ctx);
        }
        if let Some(x) = self.sampler {
            x.destroy(ctx);
        }
        if let Some(x) = self.cdf {
            x.destroy(ctx);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mapping_round_trips_and_matches_the_documented_axes() {
        let [u, v] = direction_to_uv(Vec3::NEG_Z);
        assert!((u - 0.5).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        assert!(direction_to_uv(Vec3::Y)[1].abs() < 1e-6);
        for d in [
            Vec3::new(0.3, 0.5, -0.2),
            Vec3::new(-0.7, -0.1, 0.4),
            Vec3::new(0.1, 0.9, 0.8),
        ] {
            let d = d.normalize();
            let back = uv_to_direction(direction_to_uv(d));
            assert!((back - d).length() < 1e-5, "{d} -> {back}");
        }
    }

    #[test]
    fn cdf_is_normalised_and_follows_luminance_times_sine() {
        // 4x2: one bright texel in the top row.
        let mut texels = vec![[0.0f32; 4]; 8];
        texels[1] = [1.0, 1.0, 1.0, 1.0];
        texels[6] = [1.0, 1.0, 1.0, 1.0];
        let cdf = equirect_cdf(4, 2, &texels);
        assert_eq!(cdf.len(), 3 + 2 * 5);
        assert_eq!(cdf[0], 0.0);
        assert_eq!(cdf[2], 1.0);
        // Equal sin(theta) for both rows: half each.
        assert!((cdf[1] - 0.5).abs() < 1e-6);
        let row0 = &cdf[3..8];
        assert_eq!(row0, &[0.0, 0.0, 1.0, 1.0, 1.0]);
        let row1 = &cdf[8..13];
        assert_eq!(row1, &[0.0, 0.0, 0.0, 1.0, 1.0]);
        // A black map still samples (by solid angle).
        let black = equirect_cdf(2, 2, &[[0.0; 4]; 4]);
        assert!((black[1] - 0.5).abs() < 1e-6);
        assert_eq!(black[2], 1.0);
    }
}
