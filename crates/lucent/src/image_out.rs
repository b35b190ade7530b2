//! The image files `lucent render` writes beyond the renderers' own PNG and EXR: JPEG, PNG
//! whose alpha is the frame's coverage (`--transparent`), and AOVs as EXR with channel names
//! compositing tools know. All are written atomically.

use std::path::Path;

use anyhow::{bail, Context, Result};
use glam::Vec3;
use lucent_render::output::{self, Aov, ToneMapper};
use lucent_render::view::Frame;

/// The image formats `lucent render` writes, by the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Exr,
    Jpeg,
}

impl Format {
    pub fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Format::Png),
            "exr" => Some(Format::Exr),
            "jpg" | "jpeg" => Some(Format::Jpeg),
            _ => None,
        }
    }
}

/// How the beauty image is turned into 8-bit pixels.
#[derive(Debug, Clone, Copy)]
pub struct Look {
    pub tonemap: ToneMapper,
    pub exposure: f32,
    /// Alpha from coverage instead of opaque.
    pub transparent: bool,
}

/// 8-bit sRGB RGBA pixels: tone-mapped colour, alpha the coverage or opaque.
fn rgba8(frame: &Frame, look: Look) -> Vec<u8> {
    frame
        .color
        .iter()
        .flat_map(|c| {
            let t = output::tone_map(Vec3::new(c[0], c[1], c[2]), look.tonemap, look.exposure);
            let a = if look.transparent {
                (c[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8
            } else {
                255
            };
            [
                output::srgb8(t.x),
                output::srgb8(t.y),
                output::srgb8(t.z),
                a,
            ]
        })
        .collect()
}

/// Writes the beauty image as PNG with alpha or as JPEG (quality 92).
pub fn write(frame: &Frame, path: &Path, format: Format, look: Look) -> Result<()> {
    let rgba = rgba8(frame, look);
    let image = image::RgbaImage::from_raw(frame.width, frame.height, rgba)
        .context("frame size does not match its pixels")?;
    let partial = path.with_extension("partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("cannot create {}", partial.display()))?;
    let mut writer = std::io::BufWriter::new(file);
    let encoded = match format {
        Format::Png => image.write_to(&mut writer, image::ImageFormat::Png),
        Format::Jpeg => {
            let rgb = image::DynamicImage::ImageRgba8(image).to_rgb8();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut writer, 92).encode_image(&rgb)
        }
        Format::Exr => bail!("EXR is written by lucent-render's output module"),
    };
    let flushed = encoded
        .map_err(anyhow::Error::from)
        .and_then(|()| std::io::Write::flush(&mut writer).map_err(anyhow::Error::from));
    drop(writer);
    if let Err(e) = flushed {
        let _ = std::fs::remove_file(&partial);
        return Err(e.context(format!("cannot write {}", path.display())));
    }
    std::fs::rename(&partial, path).with_context(|| format!("cannot write {}", path.display()))
}

/// The channels of an AOV in EXR, named as compositing tools read them: `Z` for depth
/// (infinite where nothing was hit), `N.X`/`N.Y`/`N.Z` for normals, `R`/`G`/`B` for
/// albedo, and the index AOVs as one 32-bit integer channel (`id`, `material`,
/// `primitive`) holding the index itself, 4294967295 where nothing was hit.
fn aov_channels(frame: &Frame, aov: Aov) -> Vec<(&'static str, exr::prelude::FlatSamples)> {
    use exr::prelude::FlatSamples::{F32, U32};
    let component = |v: &[[f32; 3]], k: usize| F32(v.iter().map(|p| p[k]).collect());
    match aov {
        Aov::Id => vec![("id", U32(frame.id.clone()))],
        Aov::Material => vec![("material", U32(frame.material.clone()))],
        Aov::Primitive => vec![("primitive", U32(frame.primitive.clone()))],
        Aov::Depth => vec![("Z", F32(frame.depth.clone()))],
        Aov::Normal => vec![
            ("N.X", component(&frame.normal, 0)),
            ("N.Y", component(&frame.normal, 1)),
            ("N.Z", component(&frame.normal, 2)),
        ],
        Aov::Albedo => vec![
            ("R", component(&frame.albedo, 0)),
            ("G", component(&frame.albedo, 1)),
            ("B", component(&frame.albedo, 2)),
        ],
    }
}

/// Writes an AOV as EXR with named channels (see [`aov_channels`]), atomically.
pub fn write_aov_exr(frame: &Frame, aov: Aov, path: &Path) -> Result<()> {
    use exr::prelude::*;
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = aov_channels(frame, aov)
        .into_iter()
        .map(|(name, samples)| AnyChannel::new(name, samples))
        .collect();
    let layer = Layer::new(
        (frame.width as usize, frame.height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let partial = path.with_extension("partial.exr");
    let written = Image::from_layer(layer).write().to_file(&partial);
    if let Err(e) = written {
        let _ = std::fs::remove_file(&partial);
        return Err(anyhow::Error::new(e).context(format!("cannot write {}", path.display())));
    }
    std::fs::rename(&partial, path).with_context(|| format!("cannot write {}", path.display()))
}
