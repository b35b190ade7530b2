//! Deleting a subtree: nodes are removed and every reference to a node index is remapped or
//! removed. Undo puts the nodes back and maps indices back.

use crate::doc;

use super::duplicate::subtree;
use super::ops::check_node;
use super::pointer;
use super::{EditReport, Undo};
use crate::error::Result;
use crate::scene::Scene;

const REMOVED: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub(crate) struct DeleteUndo {
    /// Removed nodes with their indices, ascending.
    removed: Vec<(usize, doc::Node)>,
    /// The deleted root's parent and its children list before.
    parent_children: Option<(usize, Vec<doc::Index<doc::Node>>)>,
    scenes: Vec<doc::Scene>,
    animations: Vec<doc::Animation>,
    skins: Vec<doc::Skin>,
    /// Kept nodes' skin references before (by old index), for those that had one.
    node_skins: Vec<(usize, doc::Index<doc::Skin>)>,
}

impl DeleteUndo {
    pub fn approx_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.removed.len() * (std::mem::size_of::<doc::Node>() + 8)
            + self
                .scenes
                .iter()
                .map(|s| s.nodes.len() * 4 + 64)
                .sum::<usize>()
            + self
                .animations
                .iter()
                .map(|a| (a.channels.len() + a.samplers.len()) * 64)
                .sum::<usize>()
            + self
                .skins
                .iter()
                .map(|s| s.joints.len() * 4 + 64)
                .sum::<usize>()
            + self.node_skins.len() * 16
    }
}

impl Scene {
    pub(super) fn edit_delete(&mut self, node: usize) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let parent = self.parent_of(node);
        let doc = &mut self.model.doc;
        let n = doc.nodes.len();
        let members = subtree(doc, node);
        let mut map = vec![0u32; n];
        for &m in &members {
            map[m] = REMOVED;
        }
        let mut next = 0u32;
        for slot in map.iter_mut() {
            if *slot != REMOVED {
                *slot = next;
                next += 1;
            }
        }
        let remap = |i: usize| map[i];
        let mut report = EditReport::default();
        let mut undo = DeleteUndo {
            removed: Vec::with_capacity(members.len()),
            parent_children: parent.map(|p| (p, doc.nodes[p].children.clone())),
            scenes: doc.scenes.clone(),
            animations: doc.animations.clone(),
            skins: doc.skins.clone(),
            node_skins: doc
                .nodes
                .iter()
                .enumerate()
                .filter_map(|(i, n)| n.skin.map(|s| (i, s)))
                .filter(|(i, _)| map[*i] != REMOVED)
                .collect(),
        };

        // Skins that lose a joint are removed; their nodes fall back to unskinned.
        let mut skin_map = vec![REMOVED; doc.skins.len()];
        let mut kept_skins = Vec::with_capacity(doc.skins.len());
        for (s, mut skin) in std::mem::take(&mut doc.skins).into_iter().enumerate() {
            if skin.joints.iter().any(|j| map[j.value()] == REMOVED) {
                report
                    .notes
                    .push(format!("skin {s} lost joints and was removed"));
                continue;
            }
            skin.joints = skin
                .joints
                .iter()
                .map(|j| doc::Index::new(remap(j.value())))
                .collect();
            skin.skeleton = skin
                .skeleton
                .and_then(|k| (map[k.value()] != REMOVED).then(|| doc::Index::new(map[k.value()])));
            skin_map[s] = kept_skins.len() as u32;
            kept_skins.push(skin);
        }
        doc.skins = kept_skins;

        // Nodes: take out the subtree in place (no new allocation of the node array), and
        // remap children and skins of the rest.
        let mut i = 0;
        let removed = &mut undo.removed;
        doc.nodes.retain_mut(|nd| {
            let index = i;
            i += 1;
            if map[index] == REMOVED {
                removed.push((
                    index,
                    std::mem::replace(nd, crate::builder::empty_node(None)),
                ));
                return false;
            }
            nd.children.retain(|c| map[c.value()] != REMOVED);
            for c in nd.children.iter_mut() {
                *c = doc::Index::new(map[c.value()]);
            }
            if let Some(s) = nd.skin {
                nd.skin =
                    (skin_map[s.value()] != REMOVED).then(|| doc::Index::new(skin_map[s.value()]));
            }
            true
        });
        for scene in &mut doc.scenes {
            scene.nodes.retain(|r| map[r.value()] != REMOVED);
            for r in scene.nodes.iter_mut() {
                *r = doc::Index::new(map[r.value()]);
            }
        }

        // Animations: drop channels into the subtree (and samplers left unused), then
        // animations left empty.
        for anim in &mut doc.animations {
            let kept = |i: usize| (map[i] != REMOVED).then_some(map[i] as usize);
            anim.channels
                .retain_mut(|c| pointer::remap_channel(c, pointer::Kind::Node, &kept));
            let mut used = vec![false; anim.samplers.len()];
            for c in &anim.channels {
                used[c.sampler.value()] = true;
            }
            let mut sampler_map = vec![0u32; anim.samplers.len()];
            let mut k = 0u32;
            for (i, u) in used.iter().enumerate() {
                sampler_map[i] = k;
                if *u {
                    k += 1;
                }
            }
            let samplers = std::mem::take(&mut anim.samplers);
            anim.samplers = samplers
                .into_iter()
                .zip(&used)
                .filter(|(_, u)| **u)
                .map(|(s, _)| s)
                .collect();
            for c in anim.channels.iter_mut() {
                c.sampler = doc::Index::new(sampler_map[c.sampler.value()]);
            }
        }
        doc.animations.retain(|a| !a.channels.is_empty());
        self.parse_scene()?;
        Ok((report, Undo::Delete(Box::new(undo))))
    }

    pub(super) fn revert_delete(&mut self, u: DeleteUndo) -> Result<()> {
        let doc = &mut self.model.doc;
        let total = doc.nodes.len() + u.removed.len();
        // Old index of each kept node, in order.
        let mut is_removed = vec![false; total];
        for (i, _) in &u.removed {
            is_removed[*i] = true;
        }
        let old_of: Vec<u32> = (0..total as u32)
            .filter(|&i| !is_removed[i as usize])
            .collect();
        // Map the kept nodes' children back to old indices, then put the removed nodes back
        // run by run (a subtree is usually one contiguous run: one memmove).
        for nd in doc.nodes.iter_mut() {
            for c in nd.children.iter_mut() {
                *c = doc::Index::new(old_of[c.value()]);
            }
            nd.skin = None;
        }
        let mut removed = u.removed.into_iter().peekable();
        while let Some((start, first)) = removed.next() {
            let mut run = vec![first];
            while removed.peek().is_some_and(|(i, _)| *i == start + run.len()) {
                run.push(removed.next().expect("peeked").1);
            }
            doc.nodes.splice(start..start, run);
        }
        let nodes = &mut doc.nodes;
        for (i, s) in u.node_skins {
            nodes[i].skin = Some(s);
        }
        if let Some((p, children)) = u.parent_children {
            nodes[p].children = children;
        }
        doc.scenes = u.scenes;
        doc.animations = u.animations;
        doc.skins = u.skins;
        self.parse_scene()
    }
}
