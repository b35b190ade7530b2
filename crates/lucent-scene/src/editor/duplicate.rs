//! Duplicating a subtree: every addition is an append, so undo is a truncation.

use crate::doc;

use super::ops::check_node;
use super::pointer;
use super::{EditReport, Undo};
use crate::error::Result;
use crate::scene::Scene;

/// Lengths of everything an appending edit (duplicate, merge scene) may grow.
#[derive(Debug, Clone)]
pub(crate) struct AppendUndo {
    lens: [usize; 12],
    model_buffers: usize,
    model_images: usize,
    /// Root extensions (lights, variants) before: restored whole, so undo is exact.
    root_extensions: Option<doc::Extensions>,
    /// (channels, samplers) per animation that existed before.
    animations: Vec<(usize, usize)>,
    /// Children count of the node the copy was linked under.
    parent_children: Option<(usize, usize)>,
    /// Root counts of the scenes the copy was added to.
    roots: Vec<(usize, usize)>,
    extensions_used: Vec<String>,
    extensions_required: Vec<String>,
}

impl AppendUndo {
    pub fn capture(scene: &Scene) -> Self {
        let d = &scene.model.doc;
        AppendUndo {
            lens: [
                d.nodes.len(),
                d.meshes.len(),
                d.materials.len(),
                d.accessors.len(),
                d.buffer_views.len(),
                d.buffers.len(),
                d.images.len(),
                d.textures.len(),
                d.samplers.len(),
                d.skins.len(),
                d.cameras.len(),
                d.animations.len(),
            ],
            model_buffers: scene.model.buffers.len(),
            model_images: scene.model.images.len(),
            root_extensions: d.extensions.clone(),
            animations: d
                .animations
                .iter()
                .map(|a| (a.channels.len(), a.samplers.len()))
                .collect(),
            parent_children: None,
            roots: Vec::new(),
            extensions_used: d.extensions_used.clone(),
            extensions_required: d.extensions_required.clone(),
        }
    }

    /// Records the children count of `parent` before a child is appended to it.
    pub fn note_parent(&mut self, scene: &Scene, parent: usize) {
        self.parent_children = Some((parent, scene.model.doc.nodes[parent].children.len()));
    }

    pub fn note_root(&mut self, scene: &Scene, s: usize) {
        self.roots.push((s, scene.model.doc.scenes[s].nodes.len()));
    }

    pub fn approx_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.animations.capacity() * 16
            + self.roots.capacity() * 16
            + self
                .extensions_used
                .iter()
                .chain(&self.extensions_required)
                .map(String::capacity)
                .sum::<usize>()
    }
}

/// A name not used by any node: `name.001`, `name.002`, … (or `None` stays `None`).
pub(crate) fn unique_name(doc: &doc::Root, name: Option<&str>) -> Option<String> {
    let name = name?;
    let stem = match name.rsplit_once('.') {
        Some((stem, digits)) if digits.len() == 3 && digits.bytes().all(|b| b.is_ascii_digit()) => {
            stem
        }
        _ => name,
    };
    let taken: std::collections::HashSet<&str> =
        doc.nodes.iter().filter_map(|n| n.name.as_deref()).collect();
    (1..)
        .map(|k| format!("{stem}.{k:03}"))
        .find(|c| !taken.contains(c.as_str()))
}

/// The subtree of `root` in pre-order (children in array order), without recursion.
pub(crate) fn subtree(doc: &doc::Root, root: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(n) = stack.pop() {
        if out.len() > doc.nodes.len() {
            break; // a cycle; validation refuses those, so this is only a guard
        }
        out.push(n);
        if let children @ [_, ..] = doc.nodes[n].children.as_slice() {
            stack.extend(children.iter().rev().map(|c| c.value()));
        }
    }
    out
}

impl Scene {
    pub(super) fn edit_duplicate(&mut self, node: usize) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        // The copy is flattened from its parent's world matrix: bring pending moves in.
        if !self.dirty_nodes().is_empty() {
            self.update_world_matrices();
        }
        let mut undo = AppendUndo::capture(self);
        let parent = self.parent_of(node);
        match parent {
            Some(p) => undo.note_parent(self, p),
            None => {
                let scenes: Vec<usize> = (0..self.model.doc.scenes.len())
                    .filter(|&s| {
                        self.model.doc.scenes[s]
                            .nodes
                            .iter()
                            .any(|r| r.value() == node)
                    })
                    .collect();
                for s in scenes {
                    undo.note_root(self, s);
                }
            }
        }
        let doc = &mut self.model.doc;
        let members = subtree(doc, node);
        let base = doc.nodes.len();
        let mut map = std::collections::HashMap::with_capacity(members.len());
        for (k, &m) in members.iter().enumerate() {
            map.insert(m, base + k);
        }
        let remap = |i: usize| *map.get(&i).unwrap_or(&i);

        // Skins whose joints lie in the subtree get a copy pointing into the copy.
        let mut skin_map = std::collections::HashMap::new();
        for &m in &members {
            if let Some(s) = doc.nodes[m].skin.map(|s| s.value()) {
                if skin_map.contains_key(&s) {
                    continue;
                }
                let skin = &doc.skins[s];
                if skin.joints.iter().any(|j| map.contains_key(&j.value())) {
                    let mut copy = skin.clone();
                    copy.joints = copy
                        .joints
                        .iter()
                        .map(|j| doc::Index::new(remap(j.value()) as u32))
                        .collect();
                    copy.skeleton = copy
                        .skeleton
                        .map(|k| doc::Index::new(remap(k.value()) as u32));
                    doc.skins.push(copy);
                    skin_map.insert(s, doc.skins.len() - 1);
                } else {
                    skin_map.insert(s, s);
                }
            }
        }
        for &m in &members {
            let mut copy = doc.nodes[m].clone();
            for c in copy.children.iter_mut() {
                *c = doc::Index::new(remap(c.value()) as u32);
            }
            copy.skin = copy
                .skin
                .map(|s| doc::Index::new(skin_map[&s.value()] as u32));
            doc.nodes.push(copy);
        }
        let copy_root = base;
        let new_name = unique_name(doc, doc.nodes[node].name.as_deref());
        doc.nodes[copy_root].name = new_name;

        // Animation channels that target the subtree are duplicated onto the copies.
        for anim in &mut doc.animations {
            let extra: Vec<doc::Channel> = anim
                .channels
                .iter()
                .filter(|c| pointer::channel_node(c).is_some_and(|n| map.contains_key(&n)))
                .map(|c| {
                    let mut c = c.clone();
                    pointer::remap_channel(&mut c, pointer::Kind::Node, &|n| Some(remap(n)));
                    c
                })
                .collect();
            anim.channels.extend(extra);
        }

        match parent {
            Some(p) => doc.nodes[p]
                .children
                .push(doc::Index::new(copy_root as u32)),
            None => {
                for &(s, _) in &undo.roots {
                    doc.scenes[s].nodes.push(doc::Index::new(copy_root as u32));
                }
            }
        }
        let root_of: Vec<usize> = undo.roots.iter().map(|&(s, _)| s).collect();
        self.flatten_appended_subtree(copy_root, parent, &root_of)?;
        Ok((
            EditReport {
                created_node: Some(copy_root),
                notes: Vec::new(),
            },
            Undo::Appended(Box::new(undo)),
        ))
    }

    pub(super) fn revert_appended(&mut self, u: AppendUndo) -> Result<()> {
        if !self.dirty_nodes().is_empty() {
            self.update_world_matrices();
        }
        // Only nodes (and animation channels) were appended: the view drops them alone.
        let nodes_only = AppendUndo::capture(self).lens[1..] == u.lens[1..]
            && self.model.buffers.len() == u.model_buffers
            && self.model.images.len() == u.model_images
            && self.model.doc.extensions == u.root_extensions;
        let first = u.lens[0];
        self.truncate_appended(u);
        if nodes_only && self.flatten_removed_subtree(first) {
            return Ok(());
        }
        self.parse_scene()
    }

    fn truncate_appended(&mut self, u: AppendUndo) {
        let model = &mut self.model;
        let d = &mut model.doc;
        let [nodes, meshes, materials, accessors, views, buffers, images, textures, samplers, skins, cameras, animations] =
            u.lens;
        d.nodes.truncate(nodes);
        d.meshes.truncate(meshes);
        d.materials.truncate(materials);
        d.accessors.truncate(accessors);
        d.buffer_views.truncate(views);
        d.buffers.truncate(buffers);
        d.images.truncate(images);
        d.textures.truncate(textures);
        d.samplers.truncate(samplers);
        d.skins.truncate(skins);
        d.cameras.truncate(cameras);
        d.animations.truncate(animations);
        for (anim, &(channels, anim_samplers)) in d.animations.iter_mut().zip(&u.animations) {
            anim.channels.truncate(channels);
            anim.samplers.truncate(anim_samplers);
        }
        d.extensions = u.root_extensions;
        model.buffers.truncate(u.model_buffers);
        model.missing_buffers.truncate(u.model_buffers);
        model.images.truncate(u.model_images);
        if let Some((p, len)) = u.parent_children {
            d.nodes[p].children.truncate(len);
        }
        for (s, len) in u.roots {
            d.scenes[s].nodes.truncate(len);
        }
        d.extensions_used = u.extensions_used;
        d.extensions_required = u.extensions_required;
    }
}
