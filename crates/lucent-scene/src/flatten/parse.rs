//! `parse_scene`: the full flattening, in the seven steps of the design.

use std::collections::HashMap;
use std::sync::Arc;

use crate::doc;
use glam::{Affine3A, Quat, Vec3};

use super::render::{Affine, LightInstance, PrimitiveKey, RenderPrimitive, NONE};
use super::traverse;
use super::view::{Flattened, PrimTable, Source};
use crate::accessor;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::geometry;
use crate::scene::Scene;

/// TLAS instance-flag classes a material puts its instances in.
pub const CLASS_OPAQUE: u8 = 1;
pub const CLASS_NO_CULL: u8 = 2;

/// The instance-flag class of a material (`None` is the default material: opaque, culled):
/// opaque (no any-hit: FORCE_OPAQUE) exactly when its alphaMode is OPAQUE, no facing cull
/// when it is double-sided or transmissive. The GPU's TLAS instance flags are derived from
/// this one definition, so a change of class is a change of flags and the reverse.
pub fn material_class(doc: &doc::Root, material: u32) -> u8 {
    let Some(m) = doc.materials.get(material as usize) else {
        return CLASS_OPAQUE;
    };
    let ext = extensions::material_extensions(m);
    let transmissive = ext.transmission.is_some() || ext.volume.is_some();
    let mut class = 0;
    if m.alpha_mode() == doc::AlphaMode::Opaque {
        class |= CLASS_OPAQUE;
    }
    if m.double_sided() || transmissive {
        class |= CLASS_NO_CULL;
    }
    class
}

pub(crate) fn primitive_key(prim: &doc::Primitive) -> PrimitiveKey {
    PrimitiveKey {
        attributes: prim
            .attributes
            .iter()
            .map(|(s, a)| (s.clone(), a.get()))
            .collect(),
        indices: prim.indices.map(|i| i.get()),
        mode: prim.mode().gl(),
        targets: prim
            .targets
            .iter()
            .map(|t| t.iter().map(|(s, a)| (s.clone(), a.get())).collect())
            .collect(),
    }
}

/// Which generated tangents a primitive's geometry carries: the UV set its material's
/// normal texture reads when tangents must be generated, else `u32::MAX`. Geometry shared by
/// primitives with different tags is different render primitives (different tangents).
pub(crate) fn tangent_tag(doc: &doc::Root, prim: &doc::Primitive, variant: Option<usize>) -> u32 {
    let material = resolve_material(prim, variant);
    let material = (material != NONE).then_some(material as usize);
    if !geometry::needs_tangents(doc, prim, material) {
        return u32::MAX;
    }
    material
        .and_then(|i| doc.materials.get(i))
        .and_then(extensions::normal_uv_set)
        .unwrap_or(0)
}

/// The material a primitive uses under the active variant.
fn resolve_material(prim: &doc::Primitive, variant: Option<usize>) -> u32 {
    if let Some(m) = variant.and_then(|v| extensions::variant_material(prim, v)) {
        return m;
    }
    prim.material.map_or(NONE, |m| m.value() as u32)
}

/// Decodes a node's EXT_mesh_gpu_instancing transforms.
pub(crate) fn instance_transforms(
    model: &crate::Model,
    node_index: usize,
) -> Result<Option<Arc<[Affine3A]>>> {
    let node = &model.doc.nodes[node_index];
    let Some(inst) = extensions::gpu_instancing(node) else {
        return Ok(None);
    };
    let inst = inst.map_err(|e| SceneError::Node {
        index: node_index,
        problem: format!("malformed EXT_mesh_gpu_instancing: {e}"),
    })?;
    let a = &inst.attributes;
    let t = a
        .translation
        .map(|i| accessor::read_vecs::<3>(model, i as usize))
        .transpose()?;
    let r = a
        .rotation
        .map(|i| accessor::read_vecs::<4>(model, i as usize))
        .transpose()?;
    let s = a
        .scale
        .map(|i| accessor::read_vecs::<3>(model, i as usize))
        .transpose()?;
    let count = [
        t.as_ref().map(Vec::len),
        r.as_ref().map(Vec::len),
        s.as_ref().map(Vec::len),
    ]
    .into_iter()
    .flatten()
    .max();
    let Some(count) = count else { return Ok(None) };
    let out: Vec<Affine3A> = (0..count)
        .map(|i| {
            let tr = t
                .as_ref()
                .and_then(|v| v.get(i))
                .map_or(Vec3::ZERO, |v| Vec3::from(*v));
            let rot = r
                .as_ref()
                .and_then(|v| v.get(i))
                .map_or(Quat::IDENTITY, |v| {
                    let q = Quat::from_array(*v);
                    if q.length_squared() > 0.0 {
                        q.normalize()
                    } else {
                        Quat::IDENTITY
                    }
                });
            let sc = s
                .as_ref()
                .and_then(|v| v.get(i))
                .map_or(Vec3::ONE, |v| Vec3::from(*v));
            Affine3A::from_scale_rotation_translation(sc, rot, tr)
        })
        .collect();
    Ok(Some(out.into()))
}

impl Scene {
    /// Flattens the chosen scene into render nodes and render primitives and sets the dirty
    /// flags from a diff against the previous flattening. On error the derived arrays are
    /// left empty (and everything marked dirty); the model is untouched.
    pub fn parse_scene(&mut self) -> Result<()> {
        if self.unvalidated {
            crate::validate::validate_model(&self.model)?;
            self.unvalidated = false;
        }
        // Indices may have moved since the pose was evaluated: pose the model as it is now.
        self.repose_for_flattening();
        let src = Source {
            model: &self.model,
            pose: &self.pose,
            options: self.options,
        };
        self.view.parse(&src)
    }
}

impl Flattened {
    /// The full flattening of `src` (see [`Scene::parse_scene`]).
    pub(crate) fn parse(&mut self, src: &Source) -> Result<()> {
        // 1. Keep the previous render-node state (its allocation becomes the snapshot).
        std::mem::swap(&mut self.previous, &mut self.registry.nodes);
        let previous_primitives = std::mem::take(&mut self.primitives);
        let previous_class = std::mem::take(&mut self.material_class);
        let previous_lights = std::mem::take(&mut self.lights);
        let result = self.flatten_into_registry(src, &previous_class);
        if let Err(e) = result {
            self.registry.nodes.clear();
            self.registry.node_start.clear();
            self.registry.node_count.clear();
            self.dirty.ssbo.set_all(0);
            self.dirty.tlas.set_all(0);
            self.dirty.primitives = true;
            return Err(e);
        }
        // 7. Diff against the snapshot (the render nodes were diffed during traversal).
        if self.primitives != previous_primitives {
            self.dirty.primitives = true;
        }
        self.diff_materials(src);
        self.diff_lights(src, &previous_lights);
        self.rebuild_deformations(src)?;
        self.dirty_nodes.clear();
        self.dirty_node_marks.iter_mut().for_each(|m| *m = false);
        Ok(())
    }

    fn flatten_into_registry(&mut self, src: &Source, previous_class: &[u8]) -> Result<()> {
        // 2. Clear derived data.
        let node_count = src.model.doc.nodes.len();
        // Every entry is rewritten by the traversal.
        self.registry.node_start.resize(node_count, 0);
        self.registry.node_count.resize(node_count, 0);
        self.cameras.clear();
        self.instancing.clear();
        // Per-node entries are only read for nodes flagged in the scene: only flags are reset.
        let nodes = &mut self.nodes;
        nodes.world.resize(node_count, Affine::IDENTITY);
        nodes.parent.resize(node_count, NONE);
        nodes.mesh.resize(node_count, NONE);
        nodes.skin.resize(node_count, NONE);
        nodes.flags.clear();
        nodes.flags.resize(node_count, 0);
        self.material_class = (0..src.model.doc.materials.len() as u32)
            .map(|m| material_class(&src.model.doc, m))
            .collect();

        // 3. Tangents (and flat normals) for primitives that need them.
        self.ensure_generated_attributes(src)?;
        // 4. Register render primitives in mesh/primitive order, before any traversal.
        self.register_primitives(src);
        // 5–7. Traverse the chosen scene depth first, fill the registry, diff the render nodes.
        self.traverse(src, previous_class)
    }

    fn ensure_generated_attributes(&mut self, src: &Source) -> Result<()> {
        let doc = &src.model.doc;
        let mut wanted: Vec<(PrimitiveKey, u32, usize, usize, Option<usize>)> = Vec::new();
        for (m, mesh) in doc.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let material = resolve_material(prim, src.options.active_variant);
                let material = (material != NONE).then_some(material as usize);
                let needs_normals =
                    geometry::is_triangles(prim) && geometry::attribute(prim, "NORMAL").is_none();
                // Geometry whose bytes are absent on purpose cannot be derived; it fails
                // where it is read (the GPU upload), naming the buffer.
                let readable = prim
                    .attributes
                    .values()
                    .chain(&prim.indices)
                    .all(|a| accessor::unavailable(src.model, a.value()).is_none());
                if readable && (geometry::needs_tangents(doc, prim, material) || needs_normals) {
                    let tangent_material =
                        material.filter(|_| geometry::needs_tangents(doc, prim, material));
                    let tag = tangent_tag(doc, prim, src.options.active_variant);
                    wanted.push((primitive_key(prim), tag, m, p, tangent_material));
                }
            }
        }
        let mut keep: HashMap<(PrimitiveKey, u32), Arc<geometry::PrimitiveGeometry>> =
            HashMap::new();
        for (key, tag, m, p, tangent_material) in wanted {
            let id = (key, tag);
            if keep.contains_key(&id) {
                continue;
            }
            let g = match self.generated.remove(&id) {
                Some(g) => g,
                None => Arc::new(geometry::decode(src.model, m, p, tangent_material)?),
            };
            keep.insert(id, g);
        }
        self.generated = keep;
        Ok(())
    }

    fn register_primitives(&mut self, src: &Source) {
        let doc = &src.model.doc;
        let mut ids: HashMap<(PrimitiveKey, u32), u32> = HashMap::new();
        let table = &mut self.prim_table;
        *table = PrimTable::default();
        table.mesh_first.reserve(doc.meshes.len() + 1);
        for (m, mesh) in doc.meshes.iter().enumerate() {
            table.mesh_first.push(table.render_prim.len() as u32);
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let key = primitive_key(prim);
                let tag = tangent_tag(doc, prim, src.options.active_variant);
                let next = self.primitives.len() as u32;
                let id = *ids.entry((key.clone(), tag)).or_insert_with(|| {
                    let vertex_count = geometry::attribute(prim, "POSITION")
                        .or_else(|| prim.attributes.values().next().map(|a| a.value()))
                        .map_or(0, |a| accessor::count(src.model, a))
                        as u32;
                    let index_count = prim
                        .indices
                        .map_or(0, |i| accessor::count(src.model, i.value()))
                        as u32;
                    let generated_attributes = self.generated.contains_key(&(key.clone(), tag));
                    self.primitives.push(RenderPrimitive {
                        key,
                        tangent_tag: tag,
                        mesh: m as u32,
                        primitive: p as u32,
                        vertex_count,
                        index_count,
                        generated_attributes,
                    });
                    next
                });
                table.render_prim.push(id);
                table.skinnable.push(
                    geometry::attribute(prim, "JOINTS_0").is_some()
                        && geometry::attribute(prim, "WEIGHTS_0").is_some(),
                );
                table
                    .material
                    .push(resolve_material(prim, src.options.active_variant));
            }
        }
        table.mesh_first.push(table.render_prim.len() as u32);
    }

    /// Steps 5–7 for the render nodes: traversal, registry and diff, in one parallel pass.
    fn traverse(&mut self, src: &Source, previous_class: &[u8]) -> Result<()> {
        let doc = &src.model.doc;
        let scene_index = match src.options.scene {
            Some(s) if s >= doc.scenes.len() => return Err(SceneError::NoSuchScene(s)),
            Some(s) => Some(s),
            None => src.model.default_scene(),
        };
        self.flattened_scene = scene_index;
        let roots: &[doc::Index<doc::Node>] = match scene_index {
            Some(s) => &doc.scenes[s].nodes,
            None => &[],
        };
        let t = traverse::traverse(
            src.model,
            src.pose,
            &self.prim_table,
            roots,
            &mut self.nodes,
            &mut self.registry.node_start,
            &mut self.registry.node_count,
            &mut self.registry.nodes,
            &self.previous,
            previous_class,
            &self.material_class,
            &mut self.traversal_pool,
        )?;
        self.lights = t.lights;
        self.cameras = t.cameras;
        self.instancing = t.instancing.into_iter().collect();
        let len = self.registry.nodes.len();
        let dirty = &mut self.dirty;
        if len != self.previous.len() {
            dirty.ssbo.set_all(len);
            dirty.tlas.set_all(len);
        } else {
            dirty.ssbo.resize(len);
            dirty.tlas.resize(len);
            for (i, ssbo, tlas) in t.changed {
                if ssbo {
                    dirty.ssbo.insert(i);
                }
                if tlas {
                    dirty.tlas.insert(i);
                }
            }
        }
        Ok(())
    }

    fn diff_materials(&mut self, src: &Source) {
        // What is rendered: posed materials while a pose drives them.
        let snapshot: Vec<Vec<u8>> = src
            .render_doc()
            .materials
            .iter()
            .map(|m| serde_json::to_vec(m).unwrap_or_default())
            .collect();
        if snapshot.len() != self.material_snapshot.len() {
            self.dirty.materials = true;
            self.dirty.changed_materials = (0..snapshot.len() as u32).collect();
        } else {
            for (i, (a, b)) in snapshot.iter().zip(&self.material_snapshot).enumerate() {
                if a != b {
                    self.dirty.mark_material(i as u32);
                }
            }
        }
        self.material_snapshot = snapshot;
    }

    fn diff_lights(&mut self, src: &Source, previous: &[LightInstance]) {
        let defs = crate::anim::light_defs(src.render_doc());
        if defs != self.light_snapshot || self.lights != previous {
            self.dirty.lights = true;
        }
        self.light_snapshot = defs;
    }
}
