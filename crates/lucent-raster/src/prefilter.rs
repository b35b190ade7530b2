//! CPU pre-filtering of the environment: the sky formula of `sky.glsl` ported to Rust, the
//! equirect mapping, 9-coefficient spherical-harmonic irradiance, a GGX-convolved equirect mip
//! chain (roughness per mip) and the split-sum BRDF LUT. Pure CPU, no GPU types.
//!
//! Equirect mapping (shared with the path tracer): for a unit direction `d`,
//! `u = 0.5 + atan2(d.x, -d.z) / 2π`, `v = acos(d.y) / π` (+Y up, `u = 0.5` looks down −Z,
//! row 0 of the image is the zenith).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use lucent_render::view::Environment;

const SKY_ZENITH: Vec3 = Vec3::new(0.32, 0.52, 0.92);
const SKY_HORIZON: Vec3 = Vec3::new(0.85, 0.90, 0.98);
const SKY_GROUND: Vec3 = Vec3::new(0.30, 0.28, 0.26);

/// `lucent_sky(dir)` of `lucent-render/shaders/sky.glsl`, on the CPU (same formula).
pub fn sky_radiance(dir: Vec3) -> Vec3 {
    let y = dir.y.clamp(-1.0, 1.0);
    if y >= 0.0 {
        SKY_HORIZON.lerp(SKY_ZENITH, y.sqrt())
    } else {
        SKY_HORIZON.lerp(SKY_GROUND, (-y * 8.0).clamp(0.0, 1.0))
    }
}

/// Equirect coordinates of a unit direction (see the module docs).
pub fn equirect_uv(dir: Vec3) -> Vec2 {
    Vec2::new(
        0.5 + dir.x.atan2(-dir.z) / (2.0 * PI),
        dir.y.clamp(-1.0, 1.0).acos() / PI,
    )
}

/// The unit direction of equirect coordinates (inverse of [`equirect_uv`]).
pub fn equirect_dir(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let theta = uv.y * PI;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// A linear RGB equirect image.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EnvImage {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
}

impl EnvImage {
    fn texel_dir(&self, x: u32, y: u32) -> Vec3 {
        equirect_dir(Vec2::new(
            (x as f32 + 0.5) / self.width as f32,
            (y as f32 + 0.5) / self.height as f32,
        ))
    }

    /// Solid angle of the texels of row `y`.
    fn row_solid_angle(&self, y: u32) -> f32 {
        let t0 = y as f32 / self.height as f32 * PI;
        let t1 = (y + 1) as f32 / self.height as f32 * PI;
        2.0 * PI / self.width as f32 * (t0.cos() - t1.cos())
    }

    /// Bilinear lookup (u repeats, v clamps), as the GPU sampler does.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv.x * w as f32 - 0.5;
        let y = (uv.y * h as f32 - 0.5).clamp(0.0, (h - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |xi: i64, yi: i64| {
            let xi = xi.rem_euclid(w);
            let yi = yi.clamp(0, h - 1);
            self.texels[(yi * w + xi) as usize]
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = at(x0, y0).lerp(at(x0 + 1, y0), fx);
        let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    /// Resample to `width` x `height`: box average where the source is larger, bilinear where
    /// it is smaller.
    pub fn resized(&self, width: u32, height: u32) -> EnvImage {
        let mut texels = Vec::with_capacity((width * height) as usize);
        let (fx, fy) = (self.width / width, self.height / height);
        for y in 0..height {
            for x in 0..width {
                if fx >= 1
                    && fy >= 1
                    && self.width.is_multiple_of(width)
                    && self.height.is_multiple_of(height)
                {
                    let mut sum = Vec3::ZERO;
                    for sy in 0..fy {
                        for sx in 0..fx {
                            let i = (y * fy + sy) * self.width + x * fx + sx;
                            sum += self.texels[i as usize];
                        }
                    }
                    texels.push(sum / (fx * fy) as f32);
                } else {
                    let uv = Vec2::new(
                        (x as f32 + 0.5) / width as f32,
                        (y as f32 + 0.5) / height as f32,
                    );
                    texels.push(self.sample(uv));
                }
            }
        }
        EnvImage {
            width,
            height,
            texels,
        }
    }
}

/// Size of mip 0 of the pre-filtered specular map (2:1 equirect).
pub(crate) const SPECULAR_BASE: (u32, u32) = (128, 64);
/// Mips of the pre-filtered map: mip m has roughness m / (SPECULAR_MIPS - 1).
pub(crate) const SPECULAR_MIPS: u32 = 7;
/// Resolution the convolutions and the SH projection read.
const SOURCE_SIZE: (u32, u32) = (64, 32);

/// Mip 0 of the pre-filtered map (the environment itself, resampled).
pub(crate) fn base_image(env: &Environment) -> EnvImage {
    let (w, h) = SPECULAR_BASE;
    match env {
        Environment::Sky => {
            // 2x2 samples per texel smooth the horizon kink of the sky formula.
            let mut texels = Vec::with_capacity((w * h) as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut sum = Vec3::ZERO;
                    for (ox, oy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                        let uv = Vec2::new((x as f32 + ox) / w as f32, (y as f32 + oy) / h as f32);
                        sum += sky_radiance(equirect_dir(uv));
                    }
                    texels.push(sum * 0.25);
                }
            }
            EnvImage {
                width: w,
                height: h,
                texels,
            }
        }
        Environment::Uniform(c) => EnvImage {
            width: w,
            height: h,
            texels: vec![Vec3::from(*c); (w * h) as usize],
        },
        Environment::Equirect {
            width,
            height,
            texels,
        } => EnvImage {
            width: *width,
            height: *height,
            texels: texels.iter().map(|t| Vec3::new(t[0], t[1], t[2])).collect(),
        }
        .resized(w, h),
    }
}

/// Real SH basis up to band 2 (the order `lighting.glsl` evaluates).
fn sh_basis(d: Vec3) -> [f32; 9] {
    [
        0.282095,
        0.488603 * d.y,
        0.488603 * d.z,
        0.488603 * d.x,
        1.092548 * d.x * d.y,
        1.092548 * d.y * d.z,
        0.315392 * (3.0 * d.z * d.z - 1.0),
        1.092548 * d.x * d.z,
        0.546274 * (d.x * d.x - d.y * d.y),
    ]
}

/// Cosine-convolved SH9 of the radiance: `E(n) = Σ c_i Y_i(n)` is the irradiance.
pub(crate) fn sh_irradiance(source: &EnvImage) -> [[f32; 4]; 9] {
    // Convolution with the clamped cosine scales band l by A_l.
    const BAND_SCALE: [f32; 9] = [
        PI,
        2.0 * PI / 3.0,
        2.0 * PI / 3.0,
        2.0 * PI / 3.0,
        PI / 4.0,
        PI / 4.0,
        PI / 4.0,
        PI / 4.0,
        PI / 4.0,
    ];
    let mut c = [Vec3::ZERO; 9];
    for y in 0..source.height {
        let dw = source.row_solid_angle(y);
        for x in 0..source.width {
            let l = source.texels[(y * source.width + x) as usize];
            for (ci, yi) in c.iter_mut().zip(sh_basis(source.texel_dir(x, y))) {
                *ci += l * (yi * dw);
            }
        }
    }
    std::array::from_fn(|i| (c[i] * BAND_SCALE[i]).extend(0.0).to_array())
}

/// Evaluate SH9 irradiance coefficients (for tests).
pub fn eval_sh(sh: &[[f32; 4]; 9], n: Vec3) -> Vec3 {
    sh.iter()
        .zip(sh_basis(n))
        .map(|(c, y)| Vec3::new(c[0], c[1], c[2]) * y)
        .sum()
}

fn ggx_d(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Same clamp as `MIN_ALPHA` in brdf.glsl.
const MIN_ALPHA: f32 = 1e-3;

/// The pre-filtered mip chain: mip 0 is `base`, mip m the GGX lobe (N = V = R) of roughness
/// m / (mips - 1) over the environment, by brute force over a 64x32 source.
pub(crate) fn specular_mips(base: &EnvImage, uniform: Option<Vec3>) -> Vec<EnvImage> {
    let mut mips = vec![base.clone()];
    let source = base.resized(SOURCE_SIZE.0, SOURCE_SIZE.1);
    // Directions and solid angles of the source texels, computed once.
    let mut dirs = Vec::with_capacity(source.texels.len());
    for y in 0..source.height {
        let dw = source.row_solid_angle(y);
        for x in 0..source.width {
            dirs.push((
                source.texel_dir(x, y),
                dw,
                source.texels[(y * source.width + x) as usize],
            ));
        }
    }
    for m in 1..SPECULAR_MIPS {
        let (w, h) = ((base.width >> m).max(1), (base.height >> m).max(1));
        if let Some(c) = uniform {
            mips.push(EnvImage {
                width: w,
                height: h,
                texels: vec![c; (w * h) as usize],
            });
            continue;
        }
        let roughness = m as f32 / (SPECULAR_MIPS - 1) as f32;
        let alpha = (roughness * roughness).max(MIN_ALPHA);
        let mut img = EnvImage {
            width: w,
            height: h,
            texels: Vec::with_capacity((w * h) as usize),
        };
        for y in 0..h {
            for x in 0..w {
                let n = img.texel_dir(x, y);
                let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
                for &(l, dw, radiance) in &dirs {
                    let n_dot_l = n.dot(l);
                    if n_dot_l <= 0.0 {
                        continue;
                    }
                    // With V = N, the half vector's angle to N is half the light's.
                    let n_dot_h = ((1.0 + n_dot_l) * 0.5).sqrt();
                    let wgt = ggx_d(n_dot_h, alpha) * n_dot_l * dw;
                    sum += radiance * wgt;
                    weight += wgt;
                }
                img.texels.push(if weight > 0.0 {
                    sum / weight
                } else {
                    Vec3::ZERO
                });
            }
        }
        mips.push(img);
    }
    mips
}

/// Spherical-harmonic irradiance of an environment (from its 64x32 resampling).
pub(crate) fn irradiance(env: &Environment, base: &EnvImage) -> [[f32; 4]; 9] {
    if let Environment::Uniform(c) = env {
        // E = π L for constant radiance: only band 0.
        let mut sh = [[0.0; 4]; 9];
        let l0 = Vec3::from(*c) * (PI / 0.282095);
        sh[0] = l0.extend(0.0).to_array();
        return sh;
    }
    sh_irradiance(&base.resized(SOURCE_SIZE.0, SOURCE_SIZE.1))
}

/// Side of the split-sum LUT (NoV along x, roughness along y).
pub(crate) const BRDF_LUT_SIZE: u32 = 32;

fn smith_visibility(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    let s = gv + gl;
    if s > 0.0 {
        0.5 / s
    } else {
        0.0
    }
}

fn radical_inverse(mut bits: u32) -> f32 {
    bits = bits.reverse_bits();
    bits as f32 * 2.328_306_4e-10
}

/// Split-sum scale and bias `(A, B)` of the specular BRDF (`F0 * A + B`), by GGX importance
/// sampling with the height-correlated Smith visibility of brdf.glsl.
pub fn brdf_integral(n_dot_v: f32, roughness: f32, samples: u32) -> (f32, f32) {
    let alpha = (roughness * roughness).max(MIN_ALPHA);
    let v = Vec3::new((1.0 - n_dot_v * n_dot_v).max(0.0).sqrt(), 0.0, n_dot_v);
    let (mut a, mut b) = (0.0, 0.0);
    for i in 0..samples {
        let (u1, u2) = ((i as f32 + 0.5) / samples as f32, radical_inverse(i));
        let phi = 2.0 * PI * u1;
        let cos_t = ((1.0 - u2) / (1.0 + (alpha * alpha - 1.0) * u2)).sqrt();
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let h = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
        let v_dot_h = v.dot(h);
        let l = 2.0 * v_dot_h * h - v;
        let (n_dot_l, n_dot_h) = (l.z, h.z);
        if n_dot_l <= 0.0 || v_dot_h <= 0.0 {
            continue;
        }
        // f cos / pdf with pdf(l) = D NoH / (4 VoH): D cancels.
        let g = smith_visibility(n_dot_v, n_dot_l, alpha) * 4.0 * n_dot_l * v_dot_h / n_dot_h;
        let fc = (1.0 - v_dot_h).powi(5);
        a += (1.0 - fc) * g;
        b += fc * g;
    }
    (a / samples as f32, b / samples as f32)
}

/// The LUT texels, row-major, (A, B) per texel; texel centres sample (NoV, roughness).
pub(crate) fn brdf_lut() -> Vec<[f32; 2]> {
    let n = BRDF_LUT_SIZE;
    let mut out = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let n_dot_v = ((x as f32 + 0.5) / n as f32).max(1e-3);
            let roughness = (y as f32 + 0.5) / n as f32;
            let (a, b) = brdf_integral(n_dot_v, roughness, 256);
            out.push([a, b]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_mapping_round_trips_and_faces_minus_z() {
        let uv = equirect_uv(Vec3::NEG_Z);
        assert!((uv - Vec2::new(0.5, 0.5)).length() < 1e-6);
        assert!(equirect_uv(Vec3::Y).y.abs() < 1e-6);
        for d in [
            Vec3::new(0.3, 0.5, -0.8),
            Vec3::new(-0.7, -0.2, 0.1),
            Vec3::X,
        ] {
            let d = d.normalize();
            assert!((equirect_dir(equirect_uv(d)) - d).length() < 1e-5, "{d}");
        }
    }

    #[test]
    fn sh_of_uniform_light_is_pi_times_radiance() {
        let img = EnvImage {
            width: 64,
            height: 32,
            texels: vec![Vec3::splat(2.0); 64 * 32],
        };
        let sh = sh_irradiance(&img);
        for n in [Vec3::Y, Vec3::NEG_X, Vec3::new(0.6, 0.0, 0.8)] {
            let e = eval_sh(&sh, n);
            assert!(
                (e - Vec3::splat(2.0 * PI)).abs().max_element() < 1e-2,
                "{e}"
            );
        }
    }

    #[test]
    fn brdf_lut_is_bounded_and_near_one_for_white() {
        for &(nv, r) in &[(1.0, 0.1), (0.5, 0.5), (0.1, 0.9)] {
            let (a, b) = brdf_integral(nv, r, 512);
            assert!(a >= 0.0 && b >= 0.0 && a + b <= 1.02, "{nv} {r}: {a} {b}");
        }
        // A smooth surface seen head-on reflects (almost) all of a white F0.
        let (a, b) = brdf_integral(1.0, 0.05, 512);
        assert!(a + b > 0.95, "{a} {b}");
    }
}
