//! The deformation list and its joint matrices and weights, kept up to date by the full
//! flattening and by the transform fast path, with the `deformed` dirty flags.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use glam::{Affine3A, Mat4};

use super::{DeformInputs, Deformation};
use crate::accessor;
use crate::doc::{self, TargetPath};
use crate::editor::pointer::{channel_pointer, parse, Kind};
use crate::error::{Result, SceneError};
use crate::flatten::view::{NodeTable, Source};
use crate::flatten::NONE;
use crate::flatten::{DirtyFlags, RenderNode, RenderPrimitive};
use crate::geometry::{self, PrimitiveGeometry};
use crate::scene::Scene;

/// Where a deformation's morph weights come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum WeightSource {
    /// No morph targets.
    None,
    /// The node's `weights` (or its animation): the node has `weights` or is animated.
    Node(u32),
    /// The mesh's `weights` (zeros when absent).
    Mesh(u32),
}

#[derive(Debug, Clone, Default)]
pub(crate) struct DeformState {
    list: Vec<Deformation>,
    sources: Vec<WeightSource>,
    /// Per render node: its deformation or `NONE` (empty when there is no deformation).
    of_render_node: Vec<u32>,
    /// Per skin: inverse bind matrices (identity when absent) and current joint matrices.
    inverse_bind: Vec<Vec<Mat4>>,
    joint_matrices: Vec<Vec<Mat4>>,
    /// Node → the skins it is a joint of.
    joint_skins: HashMap<u32, Vec<u32>>,
    /// Skins whose joints moved in the fast path and are not yet refreshed, and a mark per
    /// skin so that a crowd's many joints add each skin once in O(1).
    moved_skins: Vec<u32>,
    moved_marks: Vec<bool>,
}

impl Scene {
    /// Records that a node's morph weights may have changed (pose or edit).
    pub(crate) fn mark_weights_dirty(&mut self, node: usize) {
        let src = Source {
            model: &self.model,
            pose: &self.pose,
            options: self.options,
        };
        self.view.mark_weights_dirty(&src, node);
    }

    /// The deformed geometries, ordered by their first render node.
    pub fn deformations(&self) -> &[Deformation] {
        &self.view.deform.list
    }

    /// The deformation a render node draws, if it is deformed.
    pub fn deformation_of(&self, render_node: u32) -> Option<u32> {
        let d = *self.view.deform.of_render_node.get(render_node as usize)?;
        (d != NONE).then_some(d)
    }

    /// Joint matrices of a skin: world(joint) × inverseBindMatrix, in `skin.joints` order
    /// (empty for a skin no deformation uses).
    pub fn joint_matrices(&self, skin: u32) -> &[Mat4] {
        self.view
            .deform
            .joint_matrices
            .get(skin as usize)
            .map_or(&[], |m| m.as_slice())
    }

    /// The decoded geometry of a render primitive, as the GPU uploads it (generated normals
    /// and tangents included).
    pub fn primitive_geometry(&self, render_prim: u32) -> Result<Arc<PrimitiveGeometry>> {
        if let Some(g) = self.generated_geometry(render_prim as usize) {
            return Ok(g.clone());
        }
        let rp = self.primitive(render_prim)?;
        geometry::decode(&self.model, rp.mesh as usize, rp.primitive as usize, None).map(Arc::new)
    }

    /// Morph-target and joint inputs of a render primitive, in its decoded vertex order.
    pub fn deform_inputs(&self, render_prim: u32) -> Result<DeformInputs> {
        let rp = self.primitive(render_prim)?;
        let g = self.primitive_geometry(render_prim)?;
        DeformInputs::decode(&self.model, rp.mesh as usize, rp.primitive as usize, &g)
    }

    fn primitive(&self, render_prim: u32) -> Result<&crate::RenderPrimitive> {
        self.view
            .primitives()
            .get(render_prim as usize)
            .ok_or(SceneError::Reference {
                what: "render primitive",
                index: render_prim as usize,
                problem: "does not exist".into(),
            })
    }

    /// Bounds of each deformation's vertices as deformed now (by the CPU reference), in the
    /// space its render nodes' world matrices apply to; `None` where they cannot be read.
    pub(crate) fn deformed_bounds(&self) -> Vec<Option<(glam::Vec3, glam::Vec3)>> {
        self.view
            .deform
            .list
            .iter()
            .map(|d| {
                let g = self.primitive_geometry(d.render_prim).ok()?;
                let inputs = self.deform_inputs(d.render_prim).ok()?;
                let joints = (d.skin != NONE).then(|| self.joint_matrices(d.skin));
                let out = super::deform_reference(&g, &inputs, &d.weights, joints);
                let lo = out
                    .positions
                    .iter()
                    .fold(glam::Vec3::INFINITY, |m, p| m.min((*p).into()));
                let hi = out
                    .positions
                    .iter()
                    .fold(glam::Vec3::NEG_INFINITY, |m, p| m.max((*p).into()));
                lo.cmple(hi).all().then_some((lo, hi))
            })
            .collect()
    }
}

/// What deformations are derived from: the flattening's render nodes, render primitives and node table.
pub(crate) struct Derived<'a> {
    pub render_nodes: &'a [RenderNode],
    pub primitives: &'a [RenderPrimitive],
    pub nodes: &'a NodeTable,
}

impl DeformState {
    /// How many deformations there are.
    pub(crate) fn count(&self) -> usize {
        self.list.len()
    }

    /// Records that a node's morph weights may have changed (pose or edit).
    pub(crate) fn mark_weights_dirty(
        &mut self,
        src: &Source,
        primitives: &[RenderPrimitive],
        node: usize,
        dirty: &mut DirtyFlags,
    ) {
        let source = WeightSource::Node(node as u32);
        for d in 0..self.list.len() {
            if self.sources[d] != source {
                continue;
            }
            let weights = resolve_weights(src, primitives, source, self.list[d].render_prim);
            if weights != self.list[d].weights {
                self.list[d].weights = weights;
                dirty.deformed.insert(d as u32);
            }
        }
    }

    /// The fast path moved node `node`: note the skins it is a joint of.
    #[inline]
    pub(crate) fn note_moved_joint(&mut self, node: usize) {
        if let Some(skins) = self.joint_skins.get(&(node as u32)) {
            for &s in skins {
                let mark = &mut self.moved_marks[s as usize];
                if !*mark {
                    *mark = true;
                    self.moved_skins.push(s);
                }
            }
        }
    }

    /// Whether any node is a joint (the fast path need not look otherwise).
    #[inline]
    pub(crate) fn has_joints(&self) -> bool {
        !self.joint_skins.is_empty()
    }

    /// After the fast path: recomputes the joint matrices of skins whose joints moved and
    /// marks exactly the deformations whose matrices changed.
    pub(crate) fn refresh_moved_skins(
        &mut self,
        src: &Source,
        nodes: &NodeTable,
        dirty: &mut DirtyFlags,
    ) {
        let moved = std::mem::take(&mut self.moved_skins);
        for &s in &moved {
            self.moved_marks[s as usize] = false;
        }
        for s in moved {
            let matrices = self.compute_joint_matrices(src, nodes, s as usize);
            if matrices == self.joint_matrices[s as usize] {
                continue;
            }
            self.joint_matrices[s as usize] = matrices;
            for (d, def) in self.list.iter().enumerate() {
                if def.skin == s {
                    dirty.deformed.insert(d as u32);
                }
            }
        }
    }

    /// After a full flattening: rebuilds the deformation list, joint matrices and weights,
    /// and diffs them against the previous state into the `deformed` flags.
    pub(crate) fn rebuild(
        &mut self,
        src: &Source,
        view: &Derived,
        dirty: &mut DirtyFlags,
    ) -> Result<()> {
        let previous = std::mem::take(self);
        let doc = &src.model.doc;
        let any_targets = view.primitives.iter().any(|p| !p.key.targets.is_empty());
        if doc.skins.is_empty() && !any_targets {
            if !previous.list.is_empty() {
                dirty.deformations = true;
            }
            dirty.deformed.resize(0);
            return Ok(());
        }
        let skins = doc.skins.len();
        self.moved_marks = vec![false; skins];
        self.inverse_bind = (0..skins)
            .map(|s| inverse_bind_matrices(src, s))
            .collect::<Result<_>>()?;
        for (s, skin) in src.model.doc.skins.iter().enumerate() {
            for j in &skin.joints {
                let e = self.joint_skins.entry(j.value() as u32).or_default();
                if !e.contains(&(s as u32)) {
                    e.push(s as u32);
                }
            }
        }
        self.joint_matrices = (0..skins)
            .map(|s| self.compute_joint_matrices(src, view.nodes, s))
            .collect();
        self.group_deformations(src, view);
        self.diff_deformations(&previous, dirty);
        Ok(())
    }

    fn group_deformations(&mut self, src: &Source, view: &Derived) {
        let weighted = weighted_nodes(&src.model.doc);
        let mut index: HashMap<(u32, u32, WeightSource), u32> = HashMap::new();
        let mut list: Vec<Deformation> = Vec::new();
        let mut sources = Vec::new();
        let mut of_render_node = vec![NONE; view.render_nodes.len()];
        for (i, rn) in view.render_nodes.iter().enumerate() {
            let targets = view.primitives[rn.render_prim as usize].key.targets.len();
            if rn.skin == NONE && targets == 0 {
                continue;
            }
            let source = if targets == 0 {
                WeightSource::None
            } else if weighted.contains(&rn.node) {
                WeightSource::Node(rn.node)
            } else {
                WeightSource::Mesh(view.nodes.mesh[rn.node as usize])
            };
            let d = *index
                .entry((rn.render_prim, rn.skin, source))
                .or_insert_with(|| {
                    list.push(Deformation {
                        render_prim: rn.render_prim,
                        skin: rn.skin,
                        weights: Vec::new(),
                        render_nodes: Vec::new(),
                    });
                    sources.push(source);
                    (list.len() - 1) as u32
                });
            list[d as usize].render_nodes.push(i as u32);
            of_render_node[i] = d;
        }
        for (d, source) in list.iter_mut().zip(&sources) {
            d.weights = resolve_weights(src, view.primitives, *source, d.render_prim);
        }
        self.list = list;
        self.sources = sources;
        self.of_render_node = of_render_node;
    }

    fn diff_deformations(&self, previous: &DeformState, dirty: &mut DirtyFlags) {
        let len = self.list.len();
        let same_shape = previous.list.len() == len
            && previous.list.iter().zip(&self.list).all(|(a, b)| {
                a.render_prim == b.render_prim
                    && a.skin == b.skin
                    && a.render_nodes == b.render_nodes
            });
        if !same_shape || dirty.primitives {
            dirty.deformations = true;
            dirty.deformed.set_all(len);
            return;
        }
        dirty.deformed.resize(len);
        for (d, (old, new)) in previous.list.iter().zip(&self.list).enumerate() {
            let skin = new.skin as usize;
            let joints_moved = new.skin != NONE
                && previous.joint_matrices.get(skin) != self.joint_matrices.get(skin);
            if old.weights != new.weights || joints_moved {
                dirty.deformed.insert(d as u32);
            }
        }
    }

    fn compute_joint_matrices(&self, src: &Source, nodes: &NodeTable, skin: usize) -> Vec<Mat4> {
        let s = &src.model.doc.skins[skin];
        s.joints
            .iter()
            .zip(&self.inverse_bind[skin])
            .map(|(j, ibm)| Mat4::from(joint_world(src, nodes, j.value())) * *ibm)
            .collect()
    }
}

/// Morph weights of a source, one per target of the render primitive.
fn resolve_weights(
    src: &Source,
    primitives: &[RenderPrimitive],
    source: WeightSource,
    render_prim: u32,
) -> Vec<f32> {
    let count = primitives[render_prim as usize].key.targets.len();
    let doc = &src.model.doc;
    let authored = match source {
        WeightSource::None => return Vec::new(),
        WeightSource::Node(n) => src
            .pose
            .weights(n as usize)
            .map(<[f32]>::to_vec)
            .or_else(|| doc.nodes[n as usize].weights.as_deref().map(f32s))
            .or_else(|| {
                let mesh = doc.nodes[n as usize].mesh?;
                doc.meshes.get(mesh.value())?.weights.as_deref().map(f32s)
            }),
        WeightSource::Mesh(m) => doc
            .meshes
            .get(m as usize)
            .and_then(|mesh| mesh.weights.as_deref().map(f32s)),
    };
    let mut w = authored.unwrap_or_default();
    w.resize(count, 0.0);
    w
}

fn inverse_bind_matrices(src: &Source, skin: usize) -> Result<Vec<Mat4>> {
    let s = &src.model.doc.skins[skin];
    let Some(acc) = s.inverse_bind_matrices else {
        return Ok(vec![Mat4::IDENTITY; s.joints.len()]);
    };
    let m =
        accessor::read_vecs::<16>(src.model, acc.value()).map_err(|e| SceneError::Reference {
            what: "skin",
            index: skin,
            problem: format!("inverseBindMatrices: {e}"),
        })?;
    if m.len() < s.joints.len() {
        return Err(SceneError::Reference {
            what: "skin",
            index: skin,
            problem: format!(
                "has {} joints but {} inverse bind matrices",
                s.joints.len(),
                m.len()
            ),
        });
    }
    Ok(m.iter().map(Mat4::from_cols_array).collect())
}

/// A joint's world matrix: from the node table when the joint is in the flattened
/// scene, else by walking its ancestors in the document.
fn joint_world(src: &Source, nodes: &NodeTable, node: usize) -> Affine3A {
    if nodes.in_scene(node) {
        return nodes.world[node].to_affine3a();
    }
    let doc = &src.model.doc;
    let local = |n: usize| src.pose.local_affine(n, &doc.nodes[n]);
    let mut world = local(node);
    let mut at = node;
    while let Some(parent) = doc
        .nodes
        .iter()
        .position(|p| p.children.iter().any(|c| c.value() == at))
    {
        world = local(parent) * world;
        at = parent;
    }
    world
}

/// Nodes whose morph weights are their own: they have `weights`, or an animation channel
/// (core or `KHR_animation_pointer`) targets their weights.
fn weighted_nodes(doc: &doc::Root) -> HashSet<u32> {
    let mut out: HashSet<u32> = doc
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.weights.is_some())
        .map(|(i, _)| i as u32)
        .collect();
    for channel in doc.animations.iter().flat_map(|a| &a.channels) {
        let t = &channel.target;
        match (t.path(), t.node) {
            (Some(TargetPath::Weights), Some(n)) => {
                out.insert(n.value() as u32);
            }
            (Some(TargetPath::Pointer), _) => {
                if let Some((Kind::Node, n, "/weights")) = channel_pointer(channel).and_then(parse)
                {
                    out.insert(n as u32);
                }
            }
            _ => {}
        }
    }
    out
}

fn f32s(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}
