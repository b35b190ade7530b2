//! Merging another glTF file into the model: everything it has is appended with index
//! offsets and wrapped under a new root node named after the file.

use std::path::Path;

use crate::doc;
use serde_json::Value;

use super::duplicate::AppendUndo;
use super::indices::{remap_document, IndexMaps};
use super::{EditReport, Undo};
use crate::builder::empty_node;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::load::{load, LoadOptions};
use crate::scene::Scene;

fn take_array<T: serde::de::DeserializeOwned>(doc: &mut Value, key: &str) -> Result<Vec<T>> {
    match doc.get_mut(key).map(Value::take) {
        None | Some(Value::Null) => Ok(Vec::new()),
        Some(v) => {
            serde_json::from_value(v).map_err(|e| SceneError::Edit(format!("merge: {key}: {e}")))
        }
    }
}

impl Scene {
    pub(super) fn edit_merge_scene(&mut self, path: &Path) -> Result<(EditReport, Undo)> {
        let other = load(path, &LoadOptions::default())?;
        let s = self.edit_scene_index();
        let mut undo = AppendUndo::capture(self);
        undo.note_root(self, s);
        let d = &self.model.doc;
        let off = |n: usize| move |i: usize| Some(i + n);
        let (nodes, meshes, materials, accessors) = (
            d.nodes.len(),
            d.meshes.len(),
            d.materials.len(),
            d.accessors.len(),
        );
        let (views, buffers, images, textures) = (
            d.buffer_views.len(),
            d.buffers.len(),
            d.images.len(),
            d.textures.len(),
        );
        let (samplers, skins, cameras) = (d.samplers.len(), d.skins.len(), d.cameras.len());
        let lights = extensions::light_count(d);
        let variants = extensions::variant_names(d).len();
        let (f_node, f_mesh, f_mat, f_acc) =
            (off(nodes), off(meshes), off(materials), off(accessors));
        let (f_view, f_buf, f_img, f_tex) = (off(views), off(buffers), off(images), off(textures));
        let (f_smp, f_skin, f_cam, f_light, f_var) = (
            off(samplers),
            off(skins),
            off(cameras),
            off(lights),
            off(variants),
        );
        let maps = IndexMaps {
            node: &f_node,
            mesh: &f_mesh,
            material: &f_mat,
            accessor: &f_acc,
            view: &f_view,
            buffer: &f_buf,
            image: &f_img,
            texture: &f_tex,
            sampler: &f_smp,
            skin: &f_skin,
            camera: &f_cam,
            light: &f_light,
            variant: &f_var,
        };
        let roots: Vec<usize> = match other.default_scene() {
            Some(sc) => other.doc.scenes[sc]
                .nodes
                .iter()
                .map(|n| n.value())
                .collect(),
            None => {
                let parents = crate::validate::node_parents(&other.doc)?;
                (0..other.doc.nodes.len())
                    .filter(|&n| parents[n] == crate::flatten::NONE)
                    .collect()
            }
        };
        let mut v = serde_json::to_value(&other.doc)
            .map_err(|e| SceneError::Edit(format!("merge: {e}")))?;
        remap_document(&mut v, &maps);

        let doc = &mut self.model.doc;
        doc.nodes.extend(take_array::<doc::Node>(&mut v, "nodes")?);
        doc.meshes.extend(take_array(&mut v, "meshes")?);
        doc.materials.extend(take_array(&mut v, "materials")?);
        doc.accessors.extend(take_array(&mut v, "accessors")?);
        doc.buffer_views.extend(take_array(&mut v, "bufferViews")?);
        doc.buffers.extend(take_array(&mut v, "buffers")?);
        doc.images.extend(take_array(&mut v, "images")?);
        doc.textures.extend(take_array(&mut v, "textures")?);
        doc.samplers.extend(take_array(&mut v, "samplers")?);
        doc.skins.extend(take_array(&mut v, "skins")?);
        doc.cameras.extend(take_array(&mut v, "cameras")?);
        doc.animations.extend(take_array(&mut v, "animations")?);
        let other_lights: Vec<_> = (0..extensions::light_count(&other.doc))
            .filter_map(|l| extensions::light_json(&other.doc, l).cloned())
            .collect();
        if !other_lights.is_empty() {
            extensions::lights_json_mut(doc).extend(other_lights);
        }
        let other_variants =
            doc::extension(&other.doc.extensions, extensions::KHR_MATERIALS_VARIANTS)
                .and_then(|v| v.get("variants"))
                .and_then(serde_json::Value::as_array)
                .cloned()
                .unwrap_or_default();
        if !other_variants.is_empty() {
            extensions::variants_json_mut(doc).extend(other_variants);
        }
        for e in &other.doc.extensions_used {
            if !doc.extensions_used.contains(e) {
                doc.extensions_used.push(e.clone());
            }
        }
        for e in &other.doc.extensions_required {
            if !doc.extensions_required.contains(e) {
                doc.extensions_required.push(e.clone());
            }
        }
        // Per-buffer reasons line up with the buffers (an absent meshopt fallback, say).
        let own = self.model.buffers.len();
        self.model.missing_buffers.resize(own, None);
        self.model.missing_buffers.extend(other.missing_buffers);
        self.model
            .missing_buffers
            .resize(own + other.buffers.len(), None);
        self.model.buffers.extend(other.buffers);
        self.model.images.extend(other.images);

        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        let doc = &mut self.model.doc;
        let mut root = empty_node(name);
        root.children = roots
            .iter()
            .map(|&r| doc::Index::new((r + nodes) as u32))
            .collect();
        doc.nodes.push(root);
        let root_index = doc.nodes.len() - 1;
        doc.scenes[s].nodes.push(doc::Index::new(root_index as u32));
        self.parse_scene()?;
        Ok((
            EditReport {
                created_node: Some(root_index),
                notes: Vec::new(),
            },
            Undo::Appended(Box::new(undo)),
        ))
    }
}
