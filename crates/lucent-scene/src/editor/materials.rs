//! Material edits: parameters (a JSON merge patch), per-node assignment by splitting a
//! shared mesh, and merging a split mesh back.

use crate::doc;
use serde_json::Value;

use super::ops::check_node;
use super::{EditReport, Undo};
use crate::error::{Result, SceneError};
use crate::extensions::normal_uv_set;
use crate::scene::Scene;

#[derive(Debug, Clone)]
pub(crate) struct MeshUndo {
    node: usize,
    old_mesh: usize,
    /// A mesh was appended by the split.
    appended: bool,
    /// In-place assignment: (mesh, primitive, old material).
    in_place: Option<(usize, usize, Option<doc::Index<doc::Material>>)>,
    /// A mesh removed as an orphan by a merge: (index, mesh).
    pub removed: Option<(usize, doc::Mesh)>,
}

/// RFC 7386 JSON merge patch.
pub(super) fn merge_patch(target: &mut Value, patch: &Value) {
    match patch {
        Value::Object(p) => {
            if !target.is_object() {
                *target = Value::Object(Default::default());
            }
            let t = target.as_object_mut().expect("object");
            for (k, v) in p {
                if v.is_null() {
                    t.shift_remove(k);
                } else {
                    merge_patch(t.entry(k.clone()).or_insert(Value::Null), v);
                }
            }
        }
        _ => *target = patch.clone(),
    }
}

impl Scene {
    /// After a material definition changed: refresh its snapshot and instance-flag class,
    /// mark it for upload, and mark the TLAS instances of its render nodes when the class
    /// (opaque / no-cull) changed. No traversal.
    pub(crate) fn refresh_material(&mut self, material: usize) {
        self.view.material_edited(&self.model.doc, material);
    }

    pub(super) fn edit_material(
        &mut self,
        material: usize,
        patch: &Value,
    ) -> Result<(EditReport, Undo)> {
        let doc = &mut self.model.doc;
        let Some(m) = doc.materials.get(material) else {
            return Err(SceneError::Edit(format!(
                "material {material} does not exist"
            )));
        };
        let old = m.clone();
        let mut value = serde_json::to_value(m)
            .map_err(|e| SceneError::Edit(format!("material {material}: {e}")))?;
        merge_patch(&mut value, patch);
        let new: doc::Material = serde_json::from_value(value).map_err(|e| {
            SceneError::Edit(format!("material {material}: invalid after the patch: {e}"))
        })?;
        crate::extensions::decode_material_extensions(&new)
            .map_err(|e| SceneError::Edit(format!("material {material}: {e}")))?;
        for (slot, info) in crate::extensions::material_textures(&new) {
            if info.index.value() >= doc.textures.len() {
                return Err(SceneError::Edit(format!(
                    "material {material}: {slot}: texture {} does not exist",
                    info.index
                )));
            }
        }
        // Tangents are generated for normal-mapped primitives from the normal texture's UV
        // set: when that changes, the derived geometry must be regenerated.
        let geometry_changed = normal_uv_set(&old) != normal_uv_set(&new);
        doc.materials[material] = new;
        if geometry_changed {
            self.parse_scene()?;
        } else {
            self.refresh_material(material);
        }
        Ok((
            EditReport::default(),
            Undo::Material {
                material,
                old: Box::new(old),
            },
        ))
    }

    pub(super) fn revert_material(&mut self, material: usize, old: doc::Material) -> Result<()> {
        let current = std::mem::replace(&mut self.model.doc.materials[material], old);
        if normal_uv_set(&current) != normal_uv_set(&self.model.doc.materials[material]) {
            return self.parse_scene();
        }
        self.refresh_material(material);
        Ok(())
    }

    fn node_mesh(&self, node: usize) -> Result<usize> {
        check_node(self, node)?;
        self.model.doc.nodes[node]
            .mesh
            .map(|m| m.value())
            .ok_or_else(|| SceneError::Edit(format!("node {node} has no mesh")))
    }

    pub(super) fn edit_assign_material(
        &mut self,
        node: usize,
        primitive: usize,
        material: Option<usize>,
    ) -> Result<(EditReport, Undo)> {
        let mesh = self.node_mesh(node)?;
        let doc = &mut self.model.doc;
        if primitive >= doc.meshes[mesh].primitives.len() {
            return Err(SceneError::Edit(format!(
                "node {node}: mesh {mesh} has no primitive {primitive}"
            )));
        }
        if let Some(m) = material {
            if m >= doc.materials.len() {
                return Err(SceneError::Edit(format!("material {m} does not exist")));
            }
        }
        let new_material = material.map(|m| doc::Index::new(m as u32));
        let shared = doc
            .nodes
            .iter()
            .enumerate()
            .any(|(i, n)| i != node && n.mesh.map(|m| m.value()) == Some(mesh));
        let undo = if shared {
            // Split: a copy of the mesh that reuses the same accessors (no new geometry).
            let mut copy = doc.meshes[mesh].clone();
            copy.primitives[primitive].material = new_material;
            copy.name = copy.name.as_deref().map(|n| unique_mesh_name(doc, n));
            doc.meshes.push(copy);
            doc.nodes[node].mesh = Some(doc::Index::new(doc.meshes.len() as u32 - 1));
            MeshUndo {
                node,
                old_mesh: mesh,
                appended: true,
                in_place: None,
                removed: None,
            }
        } else {
            let old = std::mem::replace(
                &mut doc.meshes[mesh].primitives[primitive].material,
                new_material,
            );
            MeshUndo {
                node,
                old_mesh: mesh,
                appended: false,
                in_place: Some((mesh, primitive, old)),
                removed: None,
            }
        };
        self.parse_scene()?;
        Ok((EditReport::default(), Undo::Mesh(Box::new(undo))))
    }

    pub(super) fn edit_merge_mesh(&mut self, node: usize) -> Result<(EditReport, Undo)> {
        let mesh = self.node_mesh(node)?;
        let doc = &mut self.model.doc;
        let key = |m: &doc::Mesh| serde_json::to_value(&m.primitives).ok();
        let own = key(&doc.meshes[mesh]);
        let target = (0..doc.meshes.len())
            .find(|&m| m != mesh && key(&doc.meshes[m]) == own)
            .ok_or_else(|| {
                SceneError::Edit(format!(
                    "node {node}: no other mesh is equivalent to mesh {mesh}"
                ))
            })?;
        doc.nodes[node].mesh = Some(doc::Index::new(target as u32));
        let orphan = !doc
            .nodes
            .iter()
            .any(|n| n.mesh.map(|m| m.value()) == Some(mesh));
        let mut undo = MeshUndo {
            node,
            old_mesh: mesh,
            appended: false,
            in_place: None,
            removed: None,
        };
        if orphan {
            let removed = doc.meshes.remove(mesh);
            for n in &mut doc.nodes {
                if let Some(m) = n.mesh {
                    if m.value() > mesh {
                        n.mesh = Some(doc::Index::new(m.value() as u32 - 1));
                    }
                }
            }
            undo.removed = Some((mesh, removed));
        }
        self.parse_scene()?;
        Ok((EditReport::default(), Undo::Mesh(Box::new(undo))))
    }

    pub(super) fn revert_mesh(&mut self, u: MeshUndo) -> Result<()> {
        let doc = &mut self.model.doc;
        if let Some((index, mesh)) = u.removed {
            for n in &mut doc.nodes {
                if let Some(m) = n.mesh {
                    if m.value() >= index {
                        n.mesh = Some(doc::Index::new(m.value() as u32 + 1));
                    }
                }
            }
            doc.meshes.insert(index, mesh);
        }
        if let Some((mesh, primitive, old)) = u.in_place {
            doc.meshes[mesh].primitives[primitive].material = old;
        }
        doc.nodes[u.node].mesh = Some(doc::Index::new(u.old_mesh as u32));
        if u.appended {
            doc.meshes.pop();
        }
        self.parse_scene()
    }
}

fn unique_mesh_name(doc: &doc::Root, name: &str) -> String {
    let taken: std::collections::HashSet<&str> = doc
        .meshes
        .iter()
        .filter_map(|m| m.name.as_deref())
        .collect();
    let stem = name;
    (1..)
        .map(|k| format!("{stem}.{k:03}"))
        .find(|c| !taken.contains(c.as_str()))
        .unwrap_or_else(|| name.to_owned())
}
