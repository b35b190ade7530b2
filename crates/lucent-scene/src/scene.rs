//! [`Scene`]: a model plus everything derived from it by flattening.

use std::path::Path;
use std::sync::Arc;

use glam::Affine3A;

use crate::error::Result;
use crate::flatten::view::Flattened;
use crate::flatten::{
    CameraInstance, DirtyFlags, LightInstance, RenderNode, RenderNodeRegistry, RenderPrimitive,
};
use crate::geometry::PrimitiveGeometry;
use crate::load::{self, LoadOptions};
use crate::model::Model;

/// Which scene is flattened, and which `KHR_materials_variants` variant is active.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FlattenOptions {
    /// The scene to flatten; `None` uses the default (`scene`, else 0).
    pub scene: Option<usize>,
    /// The active material variant; `None` uses each primitive's own material.
    pub active_variant: Option<usize>,
}

/// A glTF model and its flattening. The model is the source of truth: edit it, then call
/// [`Scene::parse_scene`] (or, for transform edits, [`Scene::update_world_matrices`]).
#[derive(Debug, Clone)]
pub struct Scene {
    /// The document: the only source of truth.
    pub(crate) model: Model,
    pub(crate) options: FlattenOptions,
    /// Everything derived from the document by flattening, and the dirty flags.
    pub(crate) view: Flattened,
    pub(crate) history: crate::editor::History,
    /// The model may have changed outside the editor ([`Scene::model_mut`]) or was never
    /// checked: the next flattening validates it first.
    pub(crate) unvalidated: bool,
    /// Animated values over the model (empty when nothing plays): see [`crate::anim`].
    pub(crate) pose: crate::anim::Pose,
}

impl Scene {
    /// Validates a model ([`crate::validate::validate_model`]) and flattens its default scene.
    pub fn new(model: Model) -> Result<Scene> {
        Self::with_options(model, FlattenOptions::default())
    }

    pub fn with_options(model: Model, options: FlattenOptions) -> Result<Scene> {
        let mut scene = Scene {
            model,
            options,
            view: Flattened::default(),
            history: Default::default(),
            unvalidated: true,
            pose: crate::anim::Pose::default(),
        };
        scene.parse_scene()?;
        Ok(scene)
    }

    /// Loads a file and flattens its default scene.
    pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Scene> {
        Scene::new(load::load(path, options)?)
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Mutable access to the model. After changing it, call [`Scene::parse_scene`], which
    /// validates the model again before deriving anything from it.
    pub fn model_mut(&mut self) -> &mut Model {
        self.unvalidated = true;
        &mut self.model
    }

    pub fn options(&self) -> FlattenOptions {
        self.options
    }

    /// Changes which scene or variant is flattened, and re-flattens.
    pub fn set_options(&mut self, options: FlattenOptions) -> Result<()> {
        self.options = options;
        self.parse_scene()
    }

    /// The scene index flattened last (`None` when the model has no scene).
    pub fn scene_index(&self) -> Option<usize> {
        self.view.scene_index()
    }

    pub fn registry(&self) -> &RenderNodeRegistry {
        self.view.registry()
    }

    pub fn render_nodes(&self) -> &[RenderNode] {
        self.view.render_nodes()
    }

    pub fn render_primitives(&self) -> &[RenderPrimitive] {
        self.view.primitives()
    }

    pub fn lights(&self) -> &[LightInstance] {
        self.view.lights()
    }

    pub fn cameras(&self) -> &[CameraInstance] {
        self.view.cameras()
    }

    /// World matrix of a node of the flattened scene (`None` for nodes outside it).
    pub fn node_world(&self, node: usize) -> Option<Affine3A> {
        self.view
            .nodes()
            .in_scene(node)
            .then(|| self.view.nodes().world[node].to_affine3a())
    }

    /// Effective (inherited) visibility of a node of the flattened scene.
    pub fn node_visible(&self, node: usize) -> Option<bool> {
        self.view
            .nodes()
            .in_scene(node)
            .then(|| self.view.nodes().visible(node))
    }

    /// The parent of a node in the flattened scene (`None` for roots and nodes outside it).
    pub fn node_parent(&self, node: usize) -> Option<usize> {
        let p = *self.view.nodes().parent.get(node)?;
        (p != crate::flatten::NONE && self.view.nodes().in_scene(node)).then_some(p as usize)
    }

    /// World-space bounds (min, max) of the visible render nodes, from each primitive's
    /// POSITION min/max (which glTF requires) — for deformed geometry, from its vertices as
    /// deformed now; `None` when nothing is visible.
    pub fn world_bounds(&self) -> Option<(glam::Vec3, glam::Vec3)> {
        let mut lo = glam::Vec3::splat(f32::INFINITY);
        let mut hi = glam::Vec3::splat(f32::NEG_INFINITY);
        let deformed = self.deformed_bounds();
        for (i, rn) in self.render_nodes().iter().enumerate() {
            if !rn.is_visible() {
                continue;
            }
            let bounds = match self.deformation_of(i as u32) {
                Some(d) => deformed[d as usize],
                None => self.primitive_bounds(rn.render_prim as usize),
            };
            let Some((pmin, pmax)) = bounds else {
                continue;
            };
            let world = rn.world.to_affine3a();
            for corner in 0..8 {
                let p = glam::Vec3::new(
                    if corner & 1 == 0 { pmin.x } else { pmax.x },
                    if corner & 2 == 0 { pmin.y } else { pmax.y },
                    if corner & 4 == 0 { pmin.z } else { pmax.z },
                );
                let w = world.transform_point3(p);
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        lo.cmple(hi).all().then_some((lo, hi))
    }

    /// Object-space bounds of a render primitive from its POSITION accessor's min/max
    /// (decoding the positions when the file omits them).
    pub fn primitive_bounds(&self, render_prim: usize) -> Option<(glam::Vec3, glam::Vec3)> {
        let p = self.view.primitives().get(render_prim)?;
        let (_, accessor) = p
            .key
            .attributes
            .iter()
            .find(|(name, _)| name == "POSITION")?;
        let acc = self.model.doc.accessors.get(*accessor as usize)?;
        let as_vec3 = |v: &Option<Vec<f64>>| -> Option<glam::Vec3> {
            match v.as_deref()? {
                [x, y, z] => Some(glam::DVec3::new(*x, *y, *z).as_vec3()),
                _ => None,
            }
        };
        if let (Some(lo), Some(hi)) = (as_vec3(&acc.min), as_vec3(&acc.max)) {
            return Some((lo, hi));
        }
        let positions = crate::accessor::read_vecs::<3>(&self.model, *accessor as usize).ok()?;
        let lo = positions
            .iter()
            .fold(glam::Vec3::splat(f32::INFINITY), |m, p| {
                m.min(glam::Vec3::from(*p))
            });
        let hi = positions
            .iter()
            .fold(glam::Vec3::splat(f32::NEG_INFINITY), |m, p| {
                m.max(glam::Vec3::from(*p))
            });
        lo.cmple(hi).all().then_some((lo, hi))
    }

    /// The render primitive (BLAS index) of primitive `primitive` of mesh `mesh`.
    pub fn render_primitive_of(&self, mesh: usize, primitive: usize) -> Option<usize> {
        let first = *self.view.prim_table().mesh_first.get(mesh)? as usize;
        let last = *self.view.prim_table().mesh_first.get(mesh + 1)? as usize;
        (first + primitive < last)
            .then(|| self.view.prim_table().render_prim[first + primitive] as usize)
    }

    /// Generated geometry (flat normals, tangents) of a render primitive, if it has any.
    pub fn generated_geometry(&self, render_prim: usize) -> Option<&Arc<PrimitiveGeometry>> {
        let p = self.view.primitives().get(render_prim)?;
        self.view.generated(&(p.key.clone(), p.tangent_tag))
    }

    /// The dirty flags accumulated since they were last taken.
    pub fn dirty(&self) -> &DirtyFlags {
        self.view.dirty()
    }

    /// Hands the accumulated dirty flags to the caller (the GPU sync) and starts clean.
    pub fn take_dirty(&mut self) -> DirtyFlags {
        self.view.take_dirty()
    }

    /// Clears the dirty flags without handing them out.
    pub fn clear_dirty(&mut self) {
        self.view.dirty_mut().clear();
    }
}
