//! GPU side of the environment: the unfiltered equirect the background samples, the
//! pre-filtered specular mip chain, SH irradiance coefficients (uniforms) and the BRDF LUT.
//! Built on the CPU (`prefilter.rs`) and cached by the `Environment` value.

use glam::Vec3;
use lucent_render::view::Environment;
use lucent_vk::{vk, Context, Image, ImageDesc, StagingUploader};

use crate::error::{RasterError, Result};
use crate::prefilter::{self, BRDF_LUT_SIZE, SPECULAR_MIPS};
use crate::uniforms::env_kind;

/// Layout of every sampled image of this module once uploaded.
pub(crate) const SAMPLED: vk::ImageLayout = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;

const FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

fn half_bytes(values: impl Iterator<Item = f32>) -> Vec<u8> {
    values
        .flat_map(|v| half::f16::from_f32(v).to_bits().to_le_bytes())
        .collect()
}

fn rgba_half(texels: &[Vec3]) -> Vec<u8> {
    half_bytes(texels.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]))
}

fn sampled_image(
    ctx: &Context,
    name: &str,
    w: u32,
    h: u32,
    f: vk::Format,
    mips: u32,
) -> Result<Image> {
    Ok(Image::create(
        ctx,
        &ImageDesc::new(
            name,
            w,
            h,
            f,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )
        .with_mips(mips),
    )?)
}

/// The environment's images and constants.
pub(crate) struct EnvResources {
    /// The environment these were built from.
    pub key: Environment,
    /// Unfiltered equirect (full resolution; 1x1 for Sky and Uniform, which shaders evaluate).
    pub background: Image,
    /// GGX pre-filtered equirect, roughness m / (mips - 1) in mip m.
    pub specular: Image,
    pub sh: [[f32; 4]; 9],
    pub kind: u32,
    pub constant: [f32; 4],
}

impl EnvResources {
    pub fn build(ctx: &Context, up: &mut StagingUploader, env: &Environment) -> Result<Self> {
        if let Environment::Equirect {
            width,
            height,
            texels,
        } = env
        {
            if *width == 0 || *height == 0 || texels.len() != (*width as usize * *height as usize) {
                return Err(RasterError::Environment(format!(
                    "equirect of {width}x{height} has {} texels",
                    texels.len()
                )));
            }
        }
        let base = prefilter::base_image(env);
        let uniform = match env {
            Environment::Uniform(c) => Some(Vec3::from(*c)),
            _ => None,
        };
        let mips = prefilter::specular_mips(&base, uniform);
        let sh = prefilter::irradiance(env, &base);
        let (kind, constant) = match env {
            Environment::Sky => (env_kind::SKY, [0.0; 4]),
            Environment::Uniform(c) => (env_kind::UNIFORM, [c[0], c[1], c[2], 0.0]),
            Environment::Equirect { .. } => (env_kind::EQUIRECT, [0.0; 4]),
        };

        let (bw, bh, bytes) = match env {
            Environment::Equirect {
                width,
                height,
                texels,
            } => (
                *width,
                *height,
                half_bytes(texels.iter().flatten().copied()),
            ),
            _ => (1, 1, half_bytes([0.0f32; 4].into_iter())),
        };
        let background = sampled_image(ctx, "environment", bw, bh, FORMAT, 1)?;
        let specular = match sampled_image(
            ctx,
            "specular environment",
            mips[0].width,
            mips[0].height,
            FORMAT,
            SPECULAR_MIPS,
        ) {
            Ok(i) => i,
            Err(e) => {
                background.destroy(ctx);
                return Err(e);
            }
        };
        let me = Self {
            key: env.clone(),
            background,
            specular,
            sh,
            kind,
            constant,
        };
        let upload = (|| -> Result<()> {
            up.write_image(ctx, &me.background, 0, &bytes, SAMPLED)?;
            for (m, img) in mips.iter().enumerate() {
                up.write_image(
                    ctx,
                    &me.specular,
                    m as u32,
                    &rgba_half(&img.texels),
                    SAMPLED,
                )?;
            }
            up.flush(ctx)?;
            Ok(())
        })();
        match upload {
            Ok(()) => Ok(me),
            Err(e) => {
                me.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Roughness 1 is the last mip.
    pub fn max_lod(&self) -> f32 {
        (SPECULAR_MIPS - 1) as f32
    }

    pub fn destroy(self, ctx: &Context) {
        self.background.destroy(ctx);
        self.specular.destroy(ctx);
    }
}

/// The split-sum LUT image (RG16F, (A, B) by (NoV, roughness)).
pub(crate) fn brdf_lut_image(ctx: &Context, up: &mut StagingUploader) -> Result<Image> {
    let texels = prefilter::brdf_lut();
    let img = sampled_image(
        ctx,
        "brdf lut",
        BRDF_LUT_SIZE,
        BRDF_LUT_SIZE,
        vk::Format::R16G16_SFLOAT,
        1,
    )?;
    let bytes = half_bytes(texels.iter().flatten().copied());
    match up
        .write_image(ctx, &img, 0, &bytes, SAMPLED)
        .and_then(|()| up.flush(ctx))
    {
        Ok(()) => Ok(img),
        Err(e) => {
            img.destroy(ctx);
            Err(e.into())
        }
    }
}
