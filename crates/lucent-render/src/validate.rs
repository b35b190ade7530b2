//! The GPU-sync validator: reads the mirror back from the GPU and compares it with what the
//! CPU scene says it must hold.

use lucent_scene::Scene;
use lucent_vk::Context;
use serde::Serialize;

use crate::accel::{instance_of, material_flag_table};
use crate::error::Result;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::{GltfLight, GltfRenderNode, GltfSceneTable};
use crate::lights;

/// Matrix entries may differ by this much (they are bit-identical when nothing is wrong).
pub const MATRIX_TOLERANCE: f32 = 1e-5;

/// Stop listing after this many mismatches: one wrong upload can break every entry.
const MAX_REPORTED: usize = 200;

/// Which part of the mirror disagrees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum MismatchKind {
    /// The render-node SSBO.
    RenderNode,
    /// The TLAS instance buffer or the TLAS itself.
    TlasInstance,
    /// The material SSBO.
    Material,
    /// The lights SSBO.
    Light,
    /// The scene table or the primitive table.
    Table,
    /// The readback itself failed.
    Readback,
}

/// One disagreement between the GPU and the CPU.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    /// Where.
    pub kind: MismatchKind,
    /// Entry index, when the mismatch is about one entry.
    pub index: Option<usize>,
    /// What differs, for people.
    pub message: String,
}

impl Mismatch {
    fn new(kind: MismatchKind, index: Option<usize>, message: String) -> Self {
        Self {
            kind,
            index,
            message,
        }
    }

    pub(crate) fn readback(message: String) -> Self {
        Self::new(MismatchKind::Readback, None, message)
    }
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.index {
            Some(i) => write!(f, "{:?}[{i}]: {}", self.kind, self.message),
            None => write!(f, "{:?}: {}", self.kind, self.message),
        }
    }
}

fn close(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x - y).abs() <= MATRIX_TOLERANCE)
}

struct Collector(Vec<Mismatch>);

impl Collector {
    fn push(&mut self, kind: MismatchKind, index: Option<usize>, message: String) {
        if self.0.len() < MAX_REPORTED {
            self.0.push(Mismatch::new(kind, index, message));
        }
    }
}

impl GpuScene {
    /// Read back the render-node SSBO, the TLAS instance buffer, materials, lights and the
    /// scene table, and list every way they differ from `scene` (counts, IDs, matrices within
    /// [`MATRIX_TOLERANCE`], custom index, BLAS address, flags, mask). Empty means in sync.
    pub fn validate(&self, ctx: &Context, scene: &Scene) -> Result<Vec<Mismatch>> {
        let mut out = Collector(Vec::new());
        self.validate_render_nodes(ctx, scene, &mut out)?;
        self.validate_tlas(ctx, scene, &mut out)?;
        self.validate_materials_and_lights(ctx, scene, &mut out)?;
        self.validate_tables(ctx, scene, &mut out)?;
        Ok(out.0)
    }

    fn validate_render_nodes(
        &self,
        ctx: &Context,
        scene: &Scene,
        out: &mut Collector,
    ) -> Result<()> {
        use MismatchKind::RenderNode as K;
        let nodes = scene.render_nodes();
        let gpu: Vec<GltfRenderNode> = self.render_nodes.read(ctx)?;
        if gpu.len() != nodes.len() {
            out.push(
                K,
                None,
                format!(
                    "GPU holds {} render nodes, the scene {}",
                    gpu.len(),
                    nodes.len()
                ),
            );
        }
        for (i, (g, rn)) in gpu.iter().zip(nodes).enumerate() {
            let want = GltfRenderNode::from_render_node(rn);
            if g.material_id != want.material_id {
                out.push(
                    K,
                    Some(i),
                    format!("materialID {} != {}", g.material_id, want.material_id),
                );
            }
            if g.render_prim_id != want.render_prim_id {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "renderPrimID {} != {}",
                        g.render_prim_id, want.render_prim_id
                    ),
                );
            }
            if !close(&g.object_to_world, &want.object_to_world) {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "objectToWorld {:?} != {:?}",
                        g.object_to_world, want.object_to_world
                    ),
                );
            }
            if !close(&g.world_to_object, &want.world_to_object) {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "worldToObject {:?} != {:?}",
                        g.world_to_object, want.world_to_object
                    ),
                );
            }
        }
        Ok(())
    }

    fn validate_tlas(&self, ctx: &Context, scene: &Scene, out: &mut Collector) -> Result<()> {
        use MismatchKind::TlasInstance as K;
        let Some(rt) = &self.rt else { return Ok(()) };
        let nodes = scene.render_nodes();
        let gpu = rt.tlas.read_instances(ctx)?;
        if gpu.len() != nodes.len() || rt.tlas.gpu_len() != nodes.len() {
            out.push(
                K,
                None,
                format!(
                    "GPU holds {} instances, the scene has {} render nodes",
                    gpu.len(),
                    nodes.len()
                ),
            );
        }
        if rt.tlas.tlas().built_count() != Some(nodes.len() as u32) {
            out.push(
                K,
                None,
                format!(
                    "TLAS was built for {:?} instances, the scene has {}",
                    rt.tlas.tlas().built_count(),
                    nodes.len()
                ),
            );
        }
        let flags = material_flag_table(&scene.model().doc);
        for (i, (g, rn)) in gpu.iter().zip(nodes).enumerate() {
            let want = instance_of(rn, rt.blas.address(rn.render_prim as usize), &flags);
            if g.custom_index() != want.custom_index() {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "custom index {} != renderPrimID {}",
                        g.custom_index(),
                        want.custom_index()
                    ),
                );
            }
            if g.blas_address != want.blas_address {
                out.push(
                    K,
                    Some(i),
                    format!(
                        "BLAS address {:#x} != {:#x} (visible: {})",
                        g.blas_address,
                        want.blas_address,
                        rn.is_visible()
                    ),
                );
            }
            if g.flags() != want.flags() {
                out.push(
                    K,
                    Some(i),
                    format!("flags {:?} != {:?}", g.flags(), want.flags()),
                );
            }
            if g.mask() != want.mask() {
                out.push(
                    K,
                    Some(i),
                    format!("mask {:#x} != {:#x}", g.mask(), want.mask()),
                );
            }
            if g.sbt_offset() != want.sbt_offset() {
                out.push(
                    K,
                    Some(i),
                    format!("SBT offset {} != {}", g.sbt_offset(), want.sbt_offset()),
                );
            }
            if !close(&g.transform, &want.transform) {
                out.push(
                    K,
                    Some(i),
                    format!("transform {:?} != {:?}", g.transform, want.transform),
                );
            }
        }
        Ok(())
    }

    fn validate_materials_and_lights(
        &self,
        ctx: &Context,
        scene: &Scene,
        out: &mut Collector,
    ) -> Result<()> {
        let want = self.materials.expected(scene.model());
        let gpu = self.materials.read(ctx)?;
        if gpu.len() != want.len() {
            out.push(
                MismatchKind::Material,
                None,
                format!(
                    "GPU holds {} materials, the model calls for {} (with the default)",
                    gpu.len(),
                    want.len()
                ),
            );
        }
        for (i, (g, w)) in gpu.iter().zip(&want).enumerate() {
            if g != w {
                out.push(MismatchKind::Material, Some(i), format!("{g:?} != {w:?}"));
            }
        }
        let want = lights::gpu_lights(scene);
        let gpu: Vec<GltfLight> = self.lights.read(ctx)?;
        if gpu.len() != want.len() {
            out.push(
                MismatchKind::Light,
                None,
                format!("GPU holds {} lights, the scene {}", gpu.len(), want.len()),
            );
        }
        for (i, (g, w)) in gpu.iter().zip(&want).enumerate() {
            if g != w {
                out.push(MismatchKind::Light, Some(i), format!("{g:?} != {w:?}"));
            }
        }
        Ok(())
    }

    fn validate_tables(&self, ctx: &Context, scene: &Scene, out: &mut Collector) -> Result<()> {
        let want = self.expected_table(scene);
        let bytes = ctx.read_buffer(
            &self.scene_table,
            0,
            std::mem::size_of::<GltfSceneTable>() as u64,
        )?;
        let gpu: GltfSceneTable = bytemuck::pod_read_unaligned(&bytes);
        if gpu != want {
            out.push(
                MismatchKind::Table,
                None,
                format!("scene table {gpu:?} != {want:?}"),
            );
        }
        let prims = scene.render_primitives().len();
        if self.geometry.records().len() != prims {
            out.push(
                MismatchKind::Table,
                None,
                format!(
                    "primitive table has {} entries, the scene {} render primitives",
                    self.geometry.records().len(),
                    prims
                ),
            );
        }
        Ok(())
    }
}
