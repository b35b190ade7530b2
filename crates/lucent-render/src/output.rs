//! Turning a [`Frame`] into files: exposure and tone mapping to 8-bit sRGB PNG, linear EXR,
//! and the AOVs (false-colour PNG for ids, EXR for float data). CPU only.

use std::path::Path;

use glam::{Mat3, Vec3};

use crate::view::{Frame, NO_HIT};

/// How linear radiance becomes display values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ToneMapper {
    /// Khronos PBR Neutral: faithful base colours, highlights compressed.
    #[default]
    PbrNeutral,
    /// AgX (Troy Sobotka's filmic transform; the common polynomial fit).
    Agx,
    /// The ACES filmic curve fit by Krzysztof Narkowicz.
    AcesFit,
}

impl std::str::FromStr for ToneMapper {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "neutral" | "pbr-neutral" | "khronos" => Ok(ToneMapper::PbrNeutral),
            "agx" => Ok(ToneMapper::Agx),
            "aces" | "aces-fit" => Ok(ToneMapper::AcesFit),
            other => Err(format!(
                "unknown tone mapper {other:?} (neutral, agx, aces)"
            )),
        }
    }
}

/// The AOVs a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aov {
    /// Render-node index.
    Id,
    /// Material index.
    Material,
    /// Render-primitive index.
    Primitive,
    /// World-space shading normal.
    Normal,
    /// Base colour.
    Albedo,
    /// Distance along the view axis.
    Depth,
}

impl std::str::FromStr for Aov {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "id" => Aov::Id,
            "material" => Aov::Material,
            "primitive" => Aov::Primitive,
            "normal" => Aov::Normal,
            "albedo" => Aov::Albedo,
            "depth" => Aov::Depth,
            other => {
                return Err(format!(
                    "unknown AOV {other:?} (id, material, primitive, normal, albedo, depth)"
                ))
            }
        })
    }
}

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The encoder or the file system failed.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The output path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The path's extension is neither `.png` nor `.exr`.
    #[error("{0}: unsupported output format (use .png or .exr)")]
    Format(String),
}

fn pbr_neutral(c: Vec3) -> Vec3 {
    const START: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = c.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c - Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START {
        return c;
    }
    let d = 1.0 - START;
    let new_peak = 1.0 - d * d / (peak + d - START);
    let c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.lerp(Vec3::splat(new_peak), g)
}

fn aces_fit(c: Vec3) -> Vec3 {
    let f = |x: f32| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

fn agx(c: Vec3) -> Vec3 {
    // Inset matrix, log2 encoding over [-12.47, 4.03] EV, the sigmoid's polynomial fit, outset.
    let inset = Mat3::from_cols_array(&[
        0.842_479_06,
        0.042_328_24,
        0.042_375_654,
        0.078_433_6,
        0.878_468_6,
        0.078_433_6,
        0.079_223_745,
        0.079_166_13,
        0.879_143,
    ]);
    let outset = Mat3::from_cols_array(&[
        1.196_879,
        -0.052_896_85,
        -0.052_971_635,
        -0.098_020_88,
        1.151_903_1,
        -0.098_043_45,
        -0.099_029_74,
        -0.098_961_18,
        1.151_073_7,
    ]);
    const MIN_EV: f32 = -12.473_93;
    const MAX_EV: f32 = 4.026_069;
    let v = inset * c.max(Vec3::splat(1e-10));
    let v = (Vec3::new(v.x.log2(), v.y.log2(), v.z.log2())
        .clamp(Vec3::splat(MIN_EV), Vec3::splat(MAX_EV))
        - MIN_EV)
        / (MAX_EV - MIN_EV);
    let curve = |x: f32| {
        let x2 = x * x;
        let x4 = x2 * x2;
        15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x
            - 0.00232
    };
    let v = outset * Vec3::new(curve(v.x), curve(v.y), curve(v.z));
    v.max(Vec3::ZERO).powf(2.2)
}

/// Display-linear colour from scene-linear radiance.
pub fn tone_map(c: Vec3, mapper: ToneMapper, exposure_ev: f32) -> Vec3 {
    let c = (c * exposure_ev.exp2()).max(Vec3::ZERO);
    match mapper {
        ToneMapper::PbrNeutral => pbr_neutral(c),
        ToneMapper::Agx => agx(c),
        ToneMapper::AcesFit => aces_fit(c),
    }
    .clamp(Vec3::ZERO, Vec3::ONE)
}

/// The sRGB transfer function, to an 8-bit value.
pub fn srgb8(linear: f32) -> u8 {
    let l = linear.clamp(0.0, 1.0);
    let v = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (v * 255.0 + 0.5) as u8
}

/// 8-bit sRGB RGBA pixels of the frame's colour after exposure and tone mapping.
pub fn to_rgba8(frame: &Frame, mapper: ToneMapper, exposure_ev: f32) -> Vec<u8> {
    frame
        .color
        .iter()
        .flat_map(|c| {
            let t = tone_map(Vec3::new(c[0], c[1], c[2]), mapper, exposure_ev);
            [srgb8(t.x), srgb8(t.y), srgb8(t.z), 255]
        })
        .collect()
}

/// A stable, well-spread colour for an id (misses are black).
pub fn id_colour(id: u32) -> [u8; 4] {
    if id == NO_HIT {
        return [0, 0, 0, 255];
    }
    let mut h = id.wrapping_mul(0x9E37_79B9) ^ 0x85EB_CA6B;
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    [
        (h & 0xFF) as u8 | 0x30,
        ((h >> 8) & 0xFF) as u8 | 0x30,
        ((h >> 16) & 0xFF) as u8 | 0x30,
        255,
    ]
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn extension(path: &Path) -> Result<String, OutputError> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .filter(|e| e == "png" || e == "exr")
        .ok_or_else(|| OutputError::Format(path.display().to_string()))
}

fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), OutputError> {
    image::save_buffer_with_format(
        path,
        rgba,
        width,
        height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|e| write_err(path, e))
}

fn write_exr(path: &Path, width: u32, height: u32, rgba: &[[f32; 4]]) -> Result<(), OutputError> {
    use exr::prelude::*;
    let w = width as usize;
    let pixels = |pos: Vec2<usize>| {
        let p = rgba[pos.y() * w + pos.x()];
        (p[0], p[1], p[2], p[3])
    };
    let layer = Layer::new(
        (w, height as usize),
        LayerAttributes::named("rgba"),
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgba(pixels),
    );
    Image::from_layer(layer)
        .write()
        .to_file(path)
        .map_err(|e| write_err(path, e))
}

/// Writes the beauty image: `.png` tone-mapped 8-bit sRGB, `.exr` linear float.
pub fn write_color(
    frame: &Frame,
    path: &Path,
    mapper: ToneMapper,
    exposure_ev: f32,
) -> Result<(), OutputError> {
    match extension(path)?.as_str() {
        "png" => write_png(
            path,
            frame.width,
            frame.height,
            &to_rgba8(frame, mapper, exposure_ev),
        ),
        _ => {
            let scale = exposure_ev.exp2();
            let px: Vec<[f32; 4]> = frame
                .color
                .iter()
                .map(|c| [c[0] * scale, c[1] * scale, c[2] * scale, c[3]])
                .collect();
            write_exr(path, frame.width, frame.height, &px)
        }
    }
}

/// An AOV as 8-bit RGBA, as the PNG writer shows it: ids in false colour, normals mapped to
/// 0..1, albedo as sRGB, depth normalised to the covered range (near bright, misses black).
pub fn aov_rgba8(frame: &Frame, aov: Aov) -> Vec<u8> {
    let ids = match aov {
        Aov::Id => &frame.id,
        Aov::Material => &frame.material,
        Aov::Primitive => &frame.primitive,
        Aov::Normal => return float_rgba8(&frame.normal, |n| n * 0.5 + 0.5),
        Aov::Albedo => {
            return frame
                .albedo
                .iter()
                .flat_map(|a| [srgb8(a[0]), srgb8(a[1]), srgb8(a[2]), 255])
                .collect()
        }
        Aov::Depth => return depth_rgba8(&frame.depth),
    };
    ids.iter().flat_map(|&i| id_colour(i)).collect()
}

fn float_rgba8(v: &[[f32; 3]], map: impl Fn(f32) -> f32) -> Vec<u8> {
    v.iter()
        .flat_map(|n| {
            [0, 1, 2]
                .map(|k| (map(n[k]) * 255.0 + 0.5) as u8)
                .into_iter()
                .chain([255])
        })
        .collect()
}

fn depth_rgba8(depth: &[f32]) -> Vec<u8> {
    let finite = depth.iter().copied().filter(|d| d.is_finite());
    let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), d| {
        (a.min(d), b.max(d))
    });
    depth
        .iter()
        .flat_map(|&d| {
            let v = if d.is_finite() && hi > lo {
                255 - ((d - lo) / (hi - lo) * 235.0) as u8
            } else if d.is_finite() {
                255
            } else {
                0
            };
            [v, v, v, 255]
        })
        .collect()
}

/// Writes an AOV: `.png` as [`aov_rgba8`] shows it, `.exr` with the values (ids as floats,
/// misses -1).
pub fn write_aov(frame: &Frame, aov: Aov, path: &Path) -> Result<(), OutputError> {
    if extension(path)? == "png" {
        return write_png(path, frame.width, frame.height, &aov_rgba8(frame, aov));
    }
    let ids = match aov {
        Aov::Id => Some(&frame.id),
        Aov::Material => Some(&frame.material),
        Aov::Primitive => Some(&frame.primitive),
        _ => None,
    };
    let float: Vec<[f32; 4]> = match (ids, aov) {
        (Some(ids), _) => ids
            .iter()
            .map(|&i| {
                if i == NO_HIT {
                    [-1.0, -1.0, -1.0, 0.0]
                } else {
                    [i as f32; 4]
                }
            })
            .collect(),
        (None, Aov::Normal) => frame
            .normal
            .iter()
            .map(|n| [n[0], n[1], n[2], 1.0])
            .collect(),
        (None, Aov::Albedo) => frame
            .albedo
            .iter()
            .map(|a| [a[0], a[1], a[2], 1.0])
            .collect(),
        _ => frame.depth.iter().map(|&d| [d, d, d, 1.0]).collect(),
    };
    write_exr(path, frame.width, frame.height, &float)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_mappers_keep_black_and_compress_highlights() {
        for m in [ToneMapper::PbrNeutral, ToneMapper::Agx, ToneMapper::AcesFit] {
            assert!(tone_map(Vec3::ZERO, m, 0.0).max_element() < 0.01, "{m:?}");
            let bright = tone_map(Vec3::splat(100.0), m, 0.0);
            assert!(
                bright.min_element() > 0.9 && bright.max_element() <= 1.0,
                "{m:?}: {bright}"
            );
            let mid = tone_map(Vec3::splat(0.18), m, 0.0);
            assert!(mid.x > 0.05 && mid.x < 0.5, "{m:?}: {mid}");
        }
        // PBR Neutral leaves low values nearly unchanged (its purpose).
        let c = tone_map(Vec3::new(0.5, 0.3, 0.2), ToneMapper::PbrNeutral, 0.0);
        assert!(
            (c - Vec3::new(0.46, 0.26, 0.16)).abs().max_element() < 0.01,
            "{c}"
        );
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(0.2159), 128, "mid grey in sRGB");
    }

    #[test]
    fn writes_png_and_exr_that_read_back() {
        let frame = Frame {
            width: 2,
            height: 1,
            color: vec![[0.5, 0.0, 0.0, 1.0], [0.0, 2.0, 0.0, 1.0]],
            id: vec![3, NO_HIT],
            material: vec![0, NO_HIT],
            primitive: vec![1, NO_HIT],
            normal: vec![[0.0, 1.0, 0.0], [0.0; 3]],
            albedo: vec![[1.0, 0.5, 0.25], [0.0; 3]],
            depth: vec![2.0, f32::INFINITY],
        };
        let dir = std::env::temp_dir().join(format!("lucent-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_color(&frame, &dir.join("c.png"), ToneMapper::default(), 0.0).unwrap();
        let png = image::open(dir.join("c.png")).unwrap().to_rgba8();
        assert_eq!(png.dimensions(), (2, 1));
        assert!(png.get_pixel(0, 0)[0] > 150 && png.get_pixel(1, 0)[1] > 200);
        write_color(&frame, &dir.join("c.exr"), ToneMapper::default(), 1.0).unwrap();
        let exr = exr::prelude::read_first_rgba_layer_from_file(
            dir.join("c.exr"),
            |size, _| vec![[0f32; 4]; size.width() * size.height()],
            |px: &mut Vec<[f32; 4]>, pos, (r, g, b, a): (f32, f32, f32, f32)| {
                px[pos.y() * 2 + pos.x()] = [r, g, b, a]
            },
        )
        .unwrap();
        assert_eq!(
            exr.layer_data.channel_data.pixels[1],
            [0.0, 4.0, 0.0, 1.0],
            "linear, exposure +1 EV"
        );
        assert!(std::fs::metadata(dir.join("c.exr")).unwrap().len() > 0);
        write_aov(&frame, Aov::Id, &dir.join("id.png")).unwrap();
        let id = image::open(dir.join("id.png")).unwrap().to_rgba8();
        assert_eq!(id.get_pixel(1, 0).0, [0, 0, 0, 255]);
        assert_ne!(id.get_pixel(0, 0).0, [0, 0, 0, 255]);
        write_aov(&frame, Aov::Depth, &dir.join("d.exr")).unwrap();
        assert!(write_aov(&frame, Aov::Depth, &dir.join("d.jpg")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
