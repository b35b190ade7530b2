//! The edit operations, and the small edits that remember only the values they replace.

use std::path::PathBuf;

use crate::doc;
use glam::{Affine3A, Mat4, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{EditReport, Undo};
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::flatten::Trs;
use crate::scene::Scene;

/// One edit. `N` is how nodes are addressed: an index ([`super::Edit`]) or a
/// [`super::NodeRef`] ([`super::ScriptEdit`]). The serialized form is the edit-script
/// format: `{"op": "translate", "node": "Car", "offset": [1, 0, 0]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum EditOp<N> {
    /// Set any of translation, rotation (x, y, z, w) and scale; absent parts are kept.
    /// A node given as `matrix` is decomposed first.
    SetTrs {
        node: N,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        translation: Option<[f32; 3]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rotation: Option<[f32; 4]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        scale: Option<[f32; 3]>,
    },
    /// Move a node by an offset in its parent's space.
    Translate {
        node: N,
        offset: [f32; 3],
    },
    SetMatrix {
        node: N,
        matrix: [f32; 16],
    },
    SetVisible {
        node: N,
        visible: bool,
    },
    Rename {
        node: N,
        name: Option<String>,
    },
    /// Copy a node and its subtree under the same parent (or as a root of the same scenes).
    Duplicate {
        node: N,
    },
    /// Remove a node and its subtree, remapping every reference to node indices.
    Delete {
        node: N,
    },
    AddNode {
        #[serde(default = "none")]
        parent: Option<N>,
        #[serde(default)]
        name: Option<String>,
    },
    /// Move a node under another parent (`None`: make it a root of the flattened scene).
    Reparent {
        node: N,
        parent: Option<N>,
        #[serde(default)]
        keep_world: bool,
    },
    /// Apply a JSON merge patch (RFC 7386) to a material.
    SetMaterial {
        material: usize,
        patch: serde_json::Value,
    },
    /// Apply a JSON merge patch (RFC 7386) to a `KHR_lights_punctual` light definition.
    SetLight {
        light: usize,
        patch: serde_json::Value,
    },
    /// Apply a JSON merge patch (RFC 7386) to a camera definition.
    SetCamera {
        camera: usize,
        patch: serde_json::Value,
    },
    /// Give one primitive of one node another material, splitting the node's mesh.
    AssignMaterial {
        node: N,
        primitive: usize,
        material: Option<usize>,
    },
    /// Return a node with a split mesh to an equivalent existing mesh.
    MergeMesh {
        node: N,
    },
    /// Append another glTF file under a new root node named after it.
    MergeScene {
        path: PathBuf,
    },
    /// Remove unreferenced meshes, materials, textures, images, samplers, accessors, buffer
    /// views and unused buffer bytes.
    Compact,
}

fn none<N>() -> Option<N> {
    None
}

impl<N> EditOp<N> {
    /// Converts node references, failing on the first that cannot be converted.
    pub fn try_map_nodes<M, E>(
        self,
        mut f: impl FnMut(N) -> std::result::Result<M, E>,
    ) -> std::result::Result<EditOp<M>, E> {
        use EditOp::*;
        Ok(match self {
            SetTrs {
                node,
                translation,
                rotation,
                scale,
            } => SetTrs {
                node: f(node)?,
                translation,
                rotation,
                scale,
            },
            Translate { node, offset } => Translate {
                node: f(node)?,
                offset,
            },
            SetMatrix { node, matrix } => SetMatrix {
                node: f(node)?,
                matrix,
            },
            SetVisible { node, visible } => SetVisible {
                node: f(node)?,
                visible,
            },
            Rename { node, name } => Rename {
                node: f(node)?,
                name,
            },
            Duplicate { node } => Duplicate { node: f(node)? },
            Delete { node } => Delete { node: f(node)? },
            AddNode { parent, name } => AddNode {
                parent: parent.map(&mut f).transpose()?,
                name,
            },
            Reparent {
                node,
                parent,
                keep_world,
            } => Reparent {
                node: f(node)?,
                parent: parent.map(&mut f).transpose()?,
                keep_world,
            },
            SetMaterial { material, patch } => SetMaterial { material, patch },
            SetLight { light, patch } => SetLight { light, patch },
            SetCamera { camera, patch } => SetCamera { camera, patch },
            AssignMaterial {
                node,
                primitive,
                material,
            } => AssignMaterial {
                node: f(node)?,
                primitive,
                material,
            },
            MergeMesh { node } => MergeMesh { node: f(node)? },
            MergeScene { path } => MergeScene { path },
            Compact => Compact,
        })
    }

    pub(crate) fn heap_bytes(&self) -> usize {
        match self {
            EditOp::Rename { name, .. } | EditOp::AddNode { name, .. } => {
                name.as_ref().map_or(0, String::capacity)
            }
            EditOp::SetMaterial { patch, .. }
            | EditOp::SetLight { patch, .. }
            | EditOp::SetCamera { patch, .. } => patch.to_string().len(),
            EditOp::MergeScene { path } => path.as_os_str().len(),
            _ => 0,
        }
    }
}

/// The local-transform fields of a node.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NodeTransform {
    pub matrix: Option<Box<[f64; 16]>>,
    pub translation: Option<[f64; 3]>,
    pub rotation: Option<[f64; 4]>,
    pub scale: Option<[f64; 3]>,
}

impl NodeTransform {
    pub fn of(node: &doc::Node) -> Self {
        NodeTransform {
            matrix: node.matrix.clone(),
            translation: node.translation,
            rotation: node.rotation,
            scale: node.scale,
        }
    }
    pub fn write(self, node: &mut doc::Node) {
        node.matrix = self.matrix;
        node.translation = self.translation;
        node.rotation = self.rotation;
        node.scale = self.scale;
    }
}

pub(crate) fn undo_heap_bytes(undo: &Undo) -> usize {
    match undo {
        Undo::Transform { .. } => std::mem::size_of::<NodeTransform>(),
        Undo::Visibility { old, .. } => old.as_ref().map_or(0, |v| v.to_string().len()),
        Undo::Light { old, .. } => old.to_string().len(),
        Undo::Camera { .. } => std::mem::size_of::<doc::Camera>(),
        Undo::Rename { old, .. } => old.as_ref().map_or(0, String::capacity),
        Undo::Material { old, .. } => serde_json::to_vec(old).map_or(0, |v| v.len()),
        Undo::AddNode { scenes, .. } => scenes.capacity() * 8,
        Undo::Reparent(u) => std::mem::size_of_val(&**u) + u.old_children.capacity() * 4,
        Undo::Appended(u) => u.approx_bytes(),
        Undo::Delete(u) => u.approx_bytes(),
        Undo::Mesh(u) => std::mem::size_of_val(&**u) + u.removed.as_ref().map_or(0, |_| 256),
        Undo::Snapshot(m) => {
            m.buffers.iter().map(Vec::len).sum::<usize>()
                + m.doc.nodes.len() * std::mem::size_of::<doc::Node>()
        }
    }
}

/// A node's current local transform as TRS: a `matrix` is decomposed. Returns `None` when the
/// matrix has no exact TRS form (shear, projection, zero scale).
pub(crate) fn current_trs(node: &doc::Node) -> Option<Trs> {
    match &node.matrix {
        None => Some(Trs::of_node(node)),
        Some(m) => decompose(&crate::flatten::node_matrix(m)),
    }
}

/// TRS of a 4×4 matrix, if it is exactly representable (within a small tolerance).
pub(crate) fn decompose(m: &Mat4) -> Option<Trs> {
    if !m.row(3).abs_diff_eq(glam::Vec4::W, 1e-6) {
        return None;
    }
    let (s, r, t) = m.to_scale_rotation_translation();
    if !s.is_finite() || !r.is_finite() || !t.is_finite() || s.min_element().abs() < 1e-12 {
        return None;
    }
    let rebuilt = Mat4::from_scale_rotation_translation(s, r, t);
    let scale = m.to_cols_array().iter().fold(1.0f32, |a, v| a.max(v.abs()));
    if !rebuilt.abs_diff_eq(*m, 1e-5 * scale) {
        return None;
    }
    Some(Trs {
        translation: t.to_array(),
        rotation: r.to_array(),
        scale: s.to_array(),
    })
}

pub(crate) fn check_node(scene: &Scene, node: usize) -> Result<()> {
    if node >= scene.model.doc.nodes.len() {
        return Err(SceneError::Edit(format!("node {node} does not exist")));
    }
    Ok(())
}

impl Scene {
    pub(super) fn edit_trs(
        &mut self,
        node: usize,
        translation: Option<[f32; 3]>,
        rotation: Option<[f32; 4]>,
        scale: Option<[f32; 3]>,
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let n = &self.model.doc.nodes[node];
        let old = NodeTransform::of(n);
        let mut report = EditReport::default();
        let base = match current_trs(n) {
            Some(t) => t,
            None => {
                // Keep the matrix when the edit cannot be expressed on top of it.
                let m = n
                    .matrix
                    .as_deref()
                    .map_or(Mat4::IDENTITY, crate::flatten::node_matrix);
                if translation.is_some() && rotation.is_none() && scale.is_none() {
                    let mut m = m;
                    m.w_axis = Vec3::from(translation.unwrap_or_default()).extend(1.0);
                    report.notes.push(format!(
                        "node {node}: matrix is not decomposable; kept it and set its translation"
                    ));
                    self.set_node_matrix(node, m.to_cols_array())?;
                    self.update_world_matrices();
                    return Ok((
                        report,
                        Undo::Transform {
                            node,
                            old: Box::new(old),
                        },
                    ));
                }
                report.notes.push(format!(
                    "node {node}: matrix is not decomposable; replaced by TRS"
                ));
                let (s, r, t) = m.to_scale_rotation_translation();
                Trs {
                    translation: t.to_array(),
                    rotation: r.to_array(),
                    scale: s.to_array(),
                }
            }
        };
        let trs = Trs {
            translation: translation.unwrap_or(base.translation),
            rotation: rotation
                .map(|r| Quat::from_array(r).normalize().to_array())
                .unwrap_or(base.rotation),
            scale: scale.unwrap_or(base.scale),
        };
        self.set_node_trs(node, trs)?;
        self.update_world_matrices();
        Ok((
            report,
            Undo::Transform {
                node,
                old: Box::new(old),
            },
        ))
    }

    pub(super) fn edit_translate(
        &mut self,
        node: usize,
        offset: [f32; 3],
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let n = &self.model.doc.nodes[node];
        let t = match current_trs(n) {
            Some(trs) => trs.translation,
            None => n
                .matrix
                .as_deref()
                .map_or(Mat4::IDENTITY, crate::flatten::node_matrix)
                .w_axis
                .truncate()
                .to_array(),
        };
        let moved = (Vec3::from(t) + Vec3::from(offset)).to_array();
        self.edit_trs(node, Some(moved), None, None)
    }

    pub(super) fn edit_matrix(
        &mut self,
        node: usize,
        matrix: [f32; 16],
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let old = NodeTransform::of(&self.model.doc.nodes[node]);
        let mut report = EditReport::default();
        if decompose(&Mat4::from_cols_array(&matrix)).is_none() {
            report.notes.push(format!(
                "node {node}: the matrix is not decomposable into TRS; kept as a matrix"
            ));
        }
        self.set_node_matrix(node, matrix)?;
        self.update_world_matrices();
        Ok((
            report,
            Undo::Transform {
                node,
                old: Box::new(old),
            },
        ))
    }

    pub(super) fn revert_transform(&mut self, node: usize, old: NodeTransform) -> Result<()> {
        old.write(&mut self.model.doc.nodes[node]);
        self.mark_node_dirty(node);
        self.update_world_matrices();
        Ok(())
    }

    pub(super) fn edit_visible(
        &mut self,
        node: usize,
        visible: bool,
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let old = doc::extension(
            &self.model.doc.nodes[node].extensions,
            extensions::KHR_NODE_VISIBILITY,
        )
        .cloned();
        let used_before = self
            .model
            .doc
            .extensions_used
            .iter()
            .any(|e| e == extensions::KHR_NODE_VISIBILITY);
        self.set_node_visible(node, visible)?;
        self.update_world_matrices();
        Ok((
            EditReport::default(),
            Undo::Visibility {
                node,
                old,
                used_before,
            },
        ))
    }

    pub(super) fn revert_visibility(
        &mut self,
        node: usize,
        old: Option<serde_json::Value>,
        used_before: bool,
    ) -> Result<()> {
        let n = &mut self.model.doc.nodes[node];
        match old {
            Some(v) => {
                n.extensions
                    .get_or_insert_with(Default::default)
                    .insert(extensions::KHR_NODE_VISIBILITY.into(), v);
            }
            None => {
                doc::remove_extension(&mut n.extensions, extensions::KHR_NODE_VISIBILITY);
            }
        }
        if !used_before {
            self.model
                .doc
                .extensions_used
                .retain(|e| e != extensions::KHR_NODE_VISIBILITY);
        }
        self.mark_node_dirty(node);
        self.update_world_matrices();
        Ok(())
    }

    pub(super) fn edit_rename(
        &mut self,
        node: usize,
        name: Option<String>,
    ) -> Result<(EditReport, Undo)> {
        check_node(self, node)?;
        let old = std::mem::replace(&mut self.model.doc.nodes[node].name, name);
        Ok((EditReport::default(), Undo::Rename { node, old }))
    }
}

/// World transform of a node of the flattened scene, or identity.
pub(crate) fn world_of(scene: &Scene, node: Option<usize>) -> Affine3A {
    node.and_then(|n| scene.node_world(n))
        .unwrap_or(Affine3A::IDENTITY)
}
