//! What `lucent info` lists beside counts and render nodes: extensions, variants,
//! materials, and textures with their image sizes (an `inspect`-style listing).

use std::io::Write;

use anyhow::Result;
use lucent_scene::{codecs, doc, extensions, Model};
use serde_json::{json, Value};

/// The texture slots of a core material, by their glTF names.
fn texture_slots(m: &doc::Material) -> Vec<(&'static str, usize)> {
    let pbr = m.pbr_metallic_roughness.as_ref();
    [
        (
            "baseColorTexture",
            pbr.and_then(|p| p.base_color_texture.as_ref()),
        ),
        (
            "metallicRoughnessTexture",
            pbr.and_then(|p| p.metallic_roughness_texture.as_ref()),
        ),
        ("normalTexture", m.normal_texture.as_ref()),
        ("occlusionTexture", m.occlusion_texture.as_ref()),
        ("emissiveTexture", m.emissive_texture.as_ref()),
    ]
    .into_iter()
    .filter_map(|(slot, info)| info.map(|t| (slot, t.index.value())))
    .collect()
}

fn alpha_mode(m: &doc::Material) -> &'static str {
    match m.alpha_mode() {
        doc::AlphaMode::Opaque => "OPAQUE",
        doc::AlphaMode::Mask => "MASK",
        doc::AlphaMode::Blend => "BLEND",
    }
}

fn extension_names(e: &Option<doc::Extensions>) -> Vec<&str> {
    e.iter()
        .flat_map(|m| m.keys().map(String::as_str))
        .collect()
}

/// The image a texture shows: the first it names whose size can be read, in Lucent's order
/// (`EXT_texture_webp`, `KHR_texture_basisu`, then the core `source`:
/// `lucent_scene::codecs::texture`), else the first it names (a missing file).
fn texture_image(model: &Model, t: &doc::Texture) -> Option<usize> {
    let candidates = codecs::texture::candidates(t);
    candidates
        .iter()
        .find(|c| image_size(model, c.image).is_some())
        .or(candidates.first())
        .map(|c| c.image)
}

/// Width and height from the image's header, where the bytes are there and the format
/// is one Lucent decodes (`None` otherwise: a missing file, an unknown format).
fn image_size(model: &Model, index: usize) -> Option<(u32, u32)> {
    let bytes = codecs::texture::image_bytes(model, index).ok()?;
    codecs::texture::dimensions(bytes)
}

fn mime(model: &Model, index: usize) -> Option<String> {
    let declared = model.doc.images.get(index)?.mime_type.clone();
    declared.or_else(|| model.images.get(index)?.mime.clone())
}

pub fn extensions_json(model: &Model) -> Value {
    json!({"used": model.doc.extensions_used, "required": model.doc.extensions_required})
}

pub fn variants_json(model: &Model) -> Value {
    Value::Array(
        extensions::variant_names(&model.doc)
            .into_iter()
            .enumerate()
            .map(|(i, name)| json!({"index": i, "name": name}))
            .collect(),
    )
}

pub fn materials_json(model: &Model) -> Value {
    let list = model.doc.materials.iter().enumerate().map(|(i, m)| {
        let textures: serde_json::Map<String, Value> = texture_slots(m)
            .into_iter()
            .map(|(slot, t)| (slot.to_owned(), json!(t)))
            .collect();
        json!({"index": i, "name": m.name, "alpha_mode": alpha_mode(m),
               "double_sided": m.double_sided(), "textures": textures,
               "extensions": extension_names(&m.extensions)})
    });
    Value::Array(list.collect())
}

pub fn textures_json(model: &Model) -> Value {
    let list = model.doc.textures.iter().enumerate().map(|(i, t)| {
        let image = texture_image(model, t);
        let size = image.and_then(|s| image_size(model, s));
        json!({"index": i, "name": t.name, "image": image,
               "mime_type": image.and_then(|s| mime(model, s)),
               "width": size.map(|s| s.0), "height": size.map(|s| s.1)})
    });
    Value::Array(list.collect())
}

/// The text form: one line per variant, material and texture.
pub fn write_text(out: &mut impl Write, model: &Model) -> Result<()> {
    let d = &model.doc;
    if !d.extensions_required.is_empty() {
        writeln!(
            out,
            "extensions required: {}",
            d.extensions_required.join(", ")
        )?;
    }
    let variants = extensions::variant_names(d);
    if !variants.is_empty() {
        let names: Vec<String> = variants
            .iter()
            .enumerate()
            .map(|(i, n)| format!("{i} {:?}", n.as_deref().unwrap_or("")))
            .collect();
        writeln!(out, "variants: {}", names.join(", "))?;
    }
    if !d.materials.is_empty() {
        writeln!(out, "materials:")?;
    }
    for (i, m) in d.materials.iter().enumerate() {
        let name = m
            .name
            .as_deref()
            .map(|n| format!(" {n:?}"))
            .unwrap_or_default();
        let sided = if m.double_sided() {
            ", double-sided"
        } else {
            ""
        };
        let textures: Vec<String> = texture_slots(m)
            .into_iter()
            .map(|(slot, t)| format!("{slot} {t}"))
            .collect();
        let textures = match textures.is_empty() {
            true => String::new(),
            false => format!(", textures: {}", textures.join(", ")),
        };
        writeln!(out, "  {i}{name}: {}{sided}{textures}", alpha_mode(m))?;
    }
    if !d.textures.is_empty() {
        writeln!(out, "textures:")?;
    }
    for (i, t) in d.textures.iter().enumerate() {
        let name = t
            .name
            .as_deref()
            .map(|n| format!(" {n:?}"))
            .unwrap_or_default();
        let Some(image) = texture_image(model, t) else {
            writeln!(out, "  {i}{name}: no image")?;
            continue;
        };
        let size = image_size(model, image)
            .map_or_else(|| "size unknown".to_owned(), |(w, h)| format!("{w}x{h}"));
        let mime = mime(model, image).unwrap_or_else(|| "type unknown".to_owned());
        writeln!(out, "  {i}{name}: image {image}, {mime}, {size}")?;
    }
    Ok(())
}
