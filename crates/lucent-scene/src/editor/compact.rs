//! Compacting: removing everything nothing refers to, and the buffer bytes nothing reads
//! (also inside a buffer view that kept accessors share with removed ones). Undo restores a
//! snapshot (compact is the one edit that keeps one).

use serde_json::Value;

use super::indices::{remap_document, IndexMaps};
use super::pointer;
use super::{EditReport, Undo};
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::scene::Scene;

/// Old → new index table of kept items.
fn table(keep: &[bool]) -> Vec<Option<usize>> {
    let mut next = 0;
    keep.iter()
        .map(|&k| {
            k.then(|| {
                next += 1;
                next - 1
            })
        })
        .collect()
}

fn collect_textures(v: &Value, out: &mut Vec<usize>) {
    match v {
        Value::Object(obj) => {
            for (k, child) in obj {
                if k.ends_with("Texture") {
                    if let Some(i) = child.get("index").and_then(Value::as_u64) {
                        out.push(i as usize);
                    }
                }
                collect_textures(child, out);
            }
        }
        Value::Array(items) => items.iter().for_each(|i| collect_textures(i, out)),
        _ => {}
    }
}

/// A run of used bytes of a buffer view (`start..end`, relative to the view) and where it
/// starts in the repacked view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    start: u64,
    end: u64,
    new_start: u64,
}

/// The used ranges merged into spans, packed one after another; each span starts at the same
/// offset modulo 4 as before, so what it holds keeps its alignment.
fn spans(mut ranges: Vec<(u64, u64)>) -> Vec<Span> {
    ranges.sort_unstable();
    let mut out: Vec<Span> = Vec::new();
    for (start, end) in ranges {
        match out.last_mut() {
            Some(last) if start <= last.end => last.end = last.end.max(end),
            _ => out.push(Span {
                start,
                end,
                new_start: 0,
            }),
        }
    }
    let mut cursor = 0u64;
    for span in &mut out {
        span.new_start = cursor + (span.start % 4 + 4 - cursor % 4) % 4;
        cursor = span.new_start + (span.end - span.start);
    }
    out
}

/// Where byte `offset` of a view lies after repacking (`offset` inside one of `spans`).
fn moved(spans: &[Span], offset: u64) -> u64 {
    spans
        .iter()
        .find(|s| s.start <= offset && offset <= s.end)
        .map_or(offset, |s| s.new_start + (offset - s.start))
}

/// The compression extension the model's data uses, if any.
fn compressed_data(doc: &crate::doc::Root) -> Option<&'static str> {
    use crate::codecs::{draco, meshopt};
    if meshopt::in_use(doc) {
        return Some(meshopt::EXT_MESHOPT_COMPRESSION);
    }
    let prims = doc.meshes.iter().flat_map(|m| &m.primitives);
    prims
        .into_iter()
        .any(|p| draco::payload(p).is_some())
        .then_some(draco::KHR_DRACO_MESH_COMPRESSION)
}

impl Scene {
    pub(super) fn edit_compact(&mut self) -> Result<(EditReport, Undo)> {
        if let Some(name) = compressed_data(&self.model.doc) {
            // Repacking moves bytes that compressed payloads address by offset, and drops
            // views only a payload names.
            return Err(SceneError::Edit(format!(
                "compact: the model has data compressed with {name}, which compact does not repack"
            )));
        }
        let snapshot = Box::new(self.model.clone());
        let doc = &self.model.doc;
        let mut keep_mesh = vec![false; doc.meshes.len()];
        let mut keep_material = vec![false; doc.materials.len()];
        let mut keep_accessor = vec![false; doc.accessors.len()];
        let mut keep_view = vec![false; doc.buffer_views.len()];
        let mut keep_image = vec![false; doc.images.len()];
        let mut keep_texture = vec![false; doc.textures.len()];
        let mut keep_sampler = vec![false; doc.samplers.len()];
        let mut keep_buffer = vec![false; doc.buffers.len()];

        for node in &doc.nodes {
            if let Some(m) = node.mesh {
                keep_mesh[m.value()] = true;
            }
            if let Some(Ok(inst)) = extensions::gpu_instancing(node) {
                let a = inst.attributes;
                for i in [a.translation, a.rotation, a.scale].into_iter().flatten() {
                    keep_accessor[i as usize] = true;
                }
            }
        }
        // An animated material or mesh is referenced by its animation.
        for c in doc.animations.iter().flat_map(|a| &a.channels) {
            match pointer::channel_pointer(c).and_then(pointer::parse) {
                Some((pointer::Kind::Mesh, m, _)) => {
                    if let Some(k) = keep_mesh.get_mut(m) {
                        *k = true;
                    }
                }
                Some((pointer::Kind::Material, m, _)) => {
                    if let Some(k) = keep_material.get_mut(m) {
                        *k = true;
                    }
                }
                _ => {}
            }
        }
        for (m, mesh) in doc.meshes.iter().enumerate() {
            if !keep_mesh[m] {
                continue;
            }
            for prim in &mesh.primitives {
                prim.attributes
                    .values()
                    .for_each(|a| keep_accessor[a.value()] = true);
                if let Some(i) = prim.indices {
                    keep_accessor[i.value()] = true;
                }
                for a in prim.targets.iter().flat_map(|t| t.values()) {
                    keep_accessor[a.value()] = true;
                }
                if let Some(mat) = prim.material {
                    keep_material[mat.value()] = true;
                }
                let mappings = extensions::decode_variant_mappings(prim).unwrap_or_default();
                for mapping in &mappings {
                    if let Some(k) = keep_material.get_mut(mapping.material as usize) {
                        *k = true;
                    }
                }
            }
        }
        for skin in &doc.skins {
            if let Some(a) = skin.inverse_bind_matrices {
                keep_accessor[a.value()] = true;
            }
        }
        for anim in &doc.animations {
            for s in &anim.samplers {
                keep_accessor[s.input.value()] = true;
                keep_accessor[s.output.value()] = true;
            }
        }
        for (m, material) in doc.materials.iter().enumerate() {
            if keep_material[m] {
                let v = serde_json::to_value(material)
                    .map_err(|e| SceneError::Edit(format!("material {m}: {e}")))?;
                let mut found = Vec::new();
                collect_textures(&v, &mut found);
                for t in found {
                    if let Some(k) = keep_texture.get_mut(t) {
                        *k = true;
                    }
                }
            }
        }
        for (t, texture) in doc.textures.iter().enumerate() {
            if !keep_texture[t] {
                continue;
            }
            if let Some(source) = texture.source {
                keep_image[source.value()] = true;
            }
            if let Some(s) = texture.sampler {
                keep_sampler[s.value()] = true;
            }
            let v = serde_json::to_value(&texture.extensions).unwrap_or(Value::Null);
            for e in v.as_object().into_iter().flat_map(|o| o.values()) {
                if let Some(i) = e.get("source").and_then(Value::as_u64) {
                    if let Some(k) = keep_image.get_mut(i as usize) {
                        *k = true;
                    }
                }
            }
        }
        for (a, acc) in doc.accessors.iter().enumerate() {
            if !keep_accessor[a] {
                continue;
            }
            if let Some(v) = acc.buffer_view {
                keep_view[v.value()] = true;
            }
            if let Some(s) = &acc.sparse {
                keep_view[s.indices.buffer_view.value()] = true;
                keep_view[s.values.buffer_view.value()] = true;
            }
        }
        for (i, image) in doc.images.iter().enumerate() {
            if keep_image[i] {
                if let Some(v) = image.buffer_view {
                    keep_view[v.value()] = true;
                }
            }
        }
        for (v, view) in doc.buffer_views.iter().enumerate() {
            if keep_view[v] {
                keep_buffer[view.buffer.value()] = true;
            }
        }

        // Which bytes of each kept view are read: the element ranges of the kept accessors
        // based on it; a view an image or a sparse substitution reads is kept whole.
        let mut used: Vec<Vec<(u64, u64)>> = vec![Vec::new(); doc.buffer_views.len()];
        for (a, acc) in doc.accessors.iter().enumerate() {
            if !keep_accessor[a] {
                continue;
            }
            if let Some(v) = acc.buffer_view {
                let view = &doc.buffer_views[v.value()];
                let layout = crate::accessor::layout(&self.model, a)?;
                let start = acc.byte_offset.unwrap_or(0);
                let end = if layout.count == 0 {
                    start
                } else {
                    let columns = (layout.components / layout.rows) as u64;
                    let element = layout.column_stride as u64 * columns;
                    (start + layout.stride as u64 * (layout.count as u64 - 1) + element)
                        .min(view.byte_length)
                };
                used[v.value()].push((start, end));
            }
            if let Some(s) = &acc.sparse {
                for v in [s.indices.buffer_view, s.values.buffer_view] {
                    used[v.value()].push((0, doc.buffer_views[v.value()].byte_length));
                }
            }
        }
        for (i, image) in doc.images.iter().enumerate() {
            if let (true, Some(v)) = (keep_image[i], image.buffer_view) {
                used[v.value()].push((0, doc.buffer_views[v.value()].byte_length));
            }
        }
        for (v, ranges) in used.iter_mut().enumerate() {
            // Only empty accessors read it: keep it whole rather than write an empty view.
            if keep_view[v] && ranges.iter().all(|(s, e)| s == e) {
                ranges.push((0, doc.buffer_views[v].byte_length));
            }
        }
        let spans: Vec<Vec<Span>> = used.into_iter().map(spans).collect();

        // Repack each kept buffer: only the used bytes of kept views, each view keeping its
        // offset modulo 16 and each span its offset modulo 4, so every accessor stays aligned.
        let mut new_buffers: Vec<Vec<u8>> = vec![Vec::new(); doc.buffers.len()];
        let mut new_offsets = vec![0u64; doc.buffer_views.len()];
        let mut new_lengths = vec![0u64; doc.buffer_views.len()];
        for (v, view) in doc.buffer_views.iter().enumerate() {
            if !keep_view[v] {
                continue;
            }
            let b = view.buffer.value();
            if let Some(why) = self.model.buffer_missing(b) {
                return Err(SceneError::Edit(format!(
                    "compact: buffer {b} is unavailable ({why}), so its bytes cannot be repacked"
                )));
            }
            let start = view.offset();
            let out = &mut new_buffers[b];
            while out.len() % 16 != (start % 16) as usize {
                out.push(0);
            }
            new_offsets[v] = out.len() as u64;
            let source = &self.model.buffers[b];
            for span in &spans[v] {
                let (from, to) = ((start + span.start) as usize, (start + span.end) as usize);
                let at = (new_offsets[v] + span.new_start) as usize;
                out.resize(at, 0);
                out.extend_from_slice(&source[from..to]);
            }
            new_lengths[v] = spans[v]
                .last()
                .map_or(0, |s| s.new_start + (s.end - s.start));
        }

        let (t_mesh, t_mat, t_acc, t_view) = (
            table(&keep_mesh),
            table(&keep_material),
            table(&keep_accessor),
            table(&keep_view),
        );
        let (t_img, t_tex, t_smp, t_buf) = (
            table(&keep_image),
            table(&keep_texture),
            table(&keep_sampler),
            table(&keep_buffer),
        );
        let same = |i: usize| Some(i);
        let (f_mesh, f_mat, f_acc, f_view) = (
            |i: usize| t_mesh[i],
            |i: usize| t_mat[i],
            |i: usize| t_acc[i],
            |i: usize| t_view[i],
        );
        let (f_img, f_tex, f_smp, f_buf) = (
            |i: usize| t_img[i],
            |i: usize| t_tex[i],
            |i: usize| t_smp[i],
            |i: usize| t_buf[i],
        );
        let maps = IndexMaps {
            node: &same,
            mesh: &f_mesh,
            material: &f_mat,
            accessor: &f_acc,
            view: &f_view,
            buffer: &f_buf,
            image: &f_img,
            texture: &f_tex,
            sampler: &f_smp,
            skin: &same,
            camera: &same,
            light: &same,
            variant: &same,
        };
        let mut v =
            serde_json::to_value(doc).map_err(|e| SceneError::Edit(format!("compact: {e}")))?;
        // Drop removed items (in reverse so indices stay valid), then set new view offsets
        // and buffer lengths.
        let retain = |v: &mut Value, key: &str, keep: &[bool]| {
            if let Some(Value::Array(items)) = v.get_mut(key) {
                let mut k = keep.iter();
                items.retain(|_| *k.next().unwrap_or(&true));
            }
        };
        if let Some(Value::Array(views)) = v.get_mut("bufferViews") {
            for (i, view) in views.iter_mut().enumerate() {
                if keep_view[i] {
                    view["byteOffset"] = Value::from(new_offsets[i]);
                    view["byteLength"] = Value::from(new_lengths[i]);
                }
            }
        }
        if let Some(Value::Array(accessors)) = v.get_mut("accessors") {
            for (a, acc) in doc.accessors.iter().enumerate() {
                let (true, Some(view)) = (keep_accessor[a], acc.buffer_view) else {
                    continue;
                };
                let old = acc.byte_offset.unwrap_or(0);
                let new = moved(&spans[view.value()], old);
                if new != old {
                    accessors[a]["byteOffset"] = Value::from(new);
                }
            }
        }
        if let Some(Value::Array(bufs)) = v.get_mut("buffers") {
            for (i, b) in bufs.iter_mut().enumerate() {
                b["byteLength"] = Value::from(new_buffers[i].len());
            }
        }
        remap_document(&mut v, &maps);
        retain(&mut v, "meshes", &keep_mesh);
        retain(&mut v, "materials", &keep_material);
        retain(&mut v, "accessors", &keep_accessor);
        retain(&mut v, "bufferViews", &keep_view);
        retain(&mut v, "images", &keep_image);
        retain(&mut v, "textures", &keep_texture);
        retain(&mut v, "samplers", &keep_sampler);
        retain(&mut v, "buffers", &keep_buffer);
        let removed = [
            &keep_mesh,
            &keep_material,
            &keep_accessor,
            &keep_view,
            &keep_image,
            &keep_texture,
            &keep_sampler,
            &keep_buffer,
        ]
        .iter()
        .map(|k| k.iter().filter(|x| !**x).count())
        .sum::<usize>();
        let bytes_before: usize = self.model.buffers.iter().map(Vec::len).sum();
        self.model.doc =
            serde_json::from_value(v).map_err(|e| SceneError::Edit(format!("compact: {e}")))?;
        self.model.buffers = new_buffers
            .into_iter()
            .zip(&keep_buffer)
            .filter(|(_, k)| **k)
            .map(|(b, _)| b)
            .collect();
        let images = std::mem::take(&mut self.model.images);
        self.model.images = images
            .into_iter()
            .zip(&keep_image)
            .filter(|(_, k)| **k)
            .map(|(i, _)| i)
            .collect();
        let bytes_after: usize = self.model.buffers.iter().map(Vec::len).sum();
        self.parse_scene()?;
        let report = EditReport {
            created_node: None,
            notes: vec![format!(
                "removed {removed} unreferenced items and {} buffer bytes",
                bytes_before.saturating_sub(bytes_after)
            )],
        };
        Ok((report, Undo::Snapshot(snapshot)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span(start: u64, end: u64, new_start: u64) -> Span {
        Span {
            start,
            end,
            new_start,
        }
    }

    /// Overlapping ranges (two accessors of one interleaved view) merge; the gaps go; a
    /// span that started 2 bytes past a multiple of 4 still does.
    #[test]
    fn used_ranges_pack_into_aligned_spans() {
        let s = spans(vec![
            (1200, 1300),
            (0, 100),
            (50, 120),
            (1302, 1310),
            (1300, 1300),
        ]);
        assert_eq!(
            s,
            [
                span(0, 120, 0),
                span(1200, 1300, 120),
                span(1302, 1310, 222)
            ]
        );
        assert_eq!(moved(&s, 0), 0);
        assert_eq!(moved(&s, 64), 64);
        assert_eq!(moved(&s, 1212), 132);
        assert_eq!(moved(&s, 1306), 226);
        // Nothing removed: nothing moves.
        assert_eq!(spans(vec![(0, 40), (40, 80)]), [span(0, 80, 0)]);
    }
}
