//! The draw lists of a frame, built on the CPU: one draw per visible render node (draw of node
//! `i` has `firstInstance = i`), opaque and masked first, then opaque and masked ones with
//! transmission (they see a copy of the first), blended ones last, sorted back to front by the
//! view depth of their world-bounds centre.

use std::collections::HashMap;

use glam::Vec3;
use lucent_render::gpu_types::{alpha_mode, topology};
use lucent_render::{GltfMaterial, GpuScene};
use lucent_scene::Scene;
use lucent_vk::vk;

use crate::error::{RasterError, Result};
use crate::uniforms::CameraMatrices;

/// One `vkCmdDrawIndexed` of one render node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Draw {
    /// Render node index = firstInstance = `gl_InstanceIndex`.
    pub node: u32,
    /// 0 points, 1 lines, 2 triangles (pipeline index).
    pub topology: usize,
    pub index_count: u32,
    /// Geometry chunk holding the primitive's indices, and their offset.
    pub index_buffer: vk::Buffer,
    pub index_offset: u64,
    pub cull: vk::CullModeFlags,
    pub front: vk::FrontFace,
}

/// The frame's draws.
#[derive(Debug, Default)]
pub(crate) struct DrawLists {
    pub opaque: Vec<Draw>,
    /// Opaque and masked draws whose material has KHR_materials_transmission.
    pub transmissive: Vec<Draw>,
    /// Back to front.
    pub blend: Vec<Draw>,
    /// Whether any draw (of any list) has a transmissive material: the frame then copies the
    /// opaque scene for it to see through.
    pub has_transmission: bool,
}

impl DrawLists {
    /// Opaque, then transmissive draws: everything that writes depth.
    pub fn depth_writers(&self) -> impl Iterator<Item = &Draw> {
        self.opaque.iter().chain(&self.transmissive)
    }

    /// List `i`: 0 opaque, 1 transmissive, 2 blend.
    pub fn list(&self, i: usize) -> &[Draw] {
        [&self.opaque, &self.transmissive, &self.blend][i]
    }
}

/// What decides how a material is drawn, read off the GPU material (the mirror's last entry
/// is glTF's default material).
#[derive(Debug, Clone, Copy)]
struct MaterialClass {
    blend: bool,
    double_sided: bool,
    /// Transmission is factor × texture: a zero factor transmits nothing.
    transmissive: bool,
}

impl MaterialClass {
    fn of(m: &GltfMaterial) -> Self {
        Self {
            blend: m.alpha_mode == alpha_mode::BLEND,
            double_sided: m.double_sided != 0,
            transmissive: m.transmission_factor > 0.0,
        }
    }
}

impl DrawLists {
    pub fn build(scene: &Scene, gpu: &GpuScene, camera: &CameraMatrices) -> Result<Self> {
        let nodes = scene.render_nodes();
        let table = gpu.scene_table_contents();
        if table.render_node_count as usize != nodes.len() {
            return Err(RasterError::OutOfSync(format!(
                "{} render nodes on the GPU, {} in the scene",
                table.render_node_count,
                nodes.len()
            )));
        }
        let geometry = gpu.geometry();
        let layouts = geometry.layouts();
        let mut lists = DrawLists::default();
        let materials = gpu.materials();
        let Some(default_class) = materials.len().checked_sub(1) else {
            return Err(RasterError::OutOfSync("no materials on the GPU".into()));
        };
        let mut blend_depth: Vec<(f32, Draw)> = Vec::new();
        let mut centres: HashMap<u32, Vec3> = HashMap::new();
        for (i, rn) in nodes.iter().enumerate() {
            if !rn.is_visible() {
                continue;
            }
            let Some(layout) = layouts.get(rn.render_prim as usize) else {
                return Err(RasterError::OutOfSync(format!(
                    "render node {i} uses render primitive {} of {}",
                    rn.render_prim,
                    layouts.len()
                )));
            };
            let min_indices = match layout.topology {
                topology::POINTS => 1,
                topology::LINES => 2,
                _ => 3,
            };
            if layout.index_count < min_indices || layout.vertex_count == 0 {
                continue;
            }
            let Some(chunk) = geometry.chunk(layout.chunk as usize) else {
                continue;
            };
            let class = MaterialClass::of(
                &materials[rn
                    .material()
                    .map_or(default_class, |m| (m as usize).min(default_class))],
            );
            let (blend, double_sided) = (class.blend, class.double_sided);
            lists.has_transmission |= class.transmissive;
            let triangles = layout.topology == topology::TRIANGLES;
            let draw = Draw {
                node: i as u32,
                topology: (layout.topology as usize).min(2),
                index_count: layout.index_count,
                index_buffer: chunk.raw(),
                index_offset: layout.indices,
                cull: if double_sided || !triangles {
                    vk::CullModeFlags::NONE
                } else {
                    vk::CullModeFlags::BACK
                },
                // Facing is decided in object space: a mirroring world matrix turns glTF's
                // counter-clockwise front faces clockwise on screen.
                front: if rn.world.determinant() < 0.0 {
                    vk::FrontFace::CLOCKWISE
                } else {
                    vk::FrontFace::COUNTER_CLOCKWISE
                },
            };
            if blend {
                let local = *centres.entry(rn.render_prim).or_insert_with(|| {
                    scene
                        .primitive_bounds(rn.render_prim as usize)
                        .map_or(Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5)
                });
                let world = rn.world.to_affine3a().transform_point3(local);
                blend_depth.push((camera.depth(world), draw));
            } else if class.transmissive {
                lists.transmissive.push(draw);
            } else {
                lists.opaque.push(draw);
            }
        }
        // Fewer pipeline switches; stable, so render-node order is kept within a topology.
        lists.opaque.sort_by_key(|d| d.topology);
        lists.transmissive.sort_by_key(|d| d.topology);
        blend_depth.sort_by(|a, b| b.0.total_cmp(&a.0));
        lists.blend = blend_depth.into_iter().map(|(_, d)| d).collect();
        Ok(lists)
    }
}

/// One `VkDrawIndexedIndirectCommand`, as the device reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct IndirectCommand {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    vertex_offset: i32,
    first_instance: u32,
}

/// Consecutive draws of one list that share pipeline, raster state and index buffer: one
/// `vkCmdDrawIndexedIndirect` over commands `first..first + count`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Batch {
    pub topology: usize,
    pub cull: vk::CullModeFlags,
    pub front: vk::FrontFace,
    pub index_buffer: vk::Buffer,
    pub first: u32,
    pub count: u32,
}

/// Draws per indirect call at most: every device with `multiDrawIndirect` allows this many.
const MAX_BATCH: u32 = 65_535;

/// The batches of each list (opaque, transmissive, blend), and of the shadow pass (every
/// triangle draw of the three, raster state left to the pass).
#[derive(Debug, Default)]
pub(crate) struct ListBatches {
    pub lists: [Vec<Batch>; 3],
    pub shadow: Vec<Batch>,
}

impl DrawLists {
    /// The indirect commands of the three lists, in order, and each list's batches: the
    /// same draws in the same order as recording them one by one (each command's first index
    /// is the primitive's offset in its index buffer, which is bound at 0).
    pub fn indirect(&self) -> (Vec<IndirectCommand>, ListBatches) {
        let mut commands =
            Vec::with_capacity(self.opaque.len() + self.transmissive.len() + self.blend.len());
        let lists = [&self.opaque, &self.transmissive, &self.blend]
            .map(|list| batch_list(list, &mut commands));
        let shadow = shadow_batches(
            self.opaque
                .iter()
                .chain(&self.transmissive)
                .chain(&self.blend),
        );
        (commands, ListBatches { lists, shadow })
    }
}

/// Runs of consecutive triangle draws (command `k` is the `k`-th draw of `draws`) that share
/// an index buffer.
fn shadow_batches<'a>(draws: impl Iterator<Item = &'a Draw>) -> Vec<Batch> {
    let mut batches: Vec<Batch> = Vec::new();
    for (k, d) in draws.enumerate() {
        if d.topology != 2 {
            continue;
        }
        let k = k as u32;
        match batches.last_mut() {
            Some(b)
                if b.index_buffer == d.index_buffer
                    && b.first + b.count == k
                    && b.count < MAX_BATCH =>
            {
                b.count += 1
            }
            _ => batches.push(Batch {
                topology: 2,
                cull: vk::CullModeFlags::NONE,
                front: vk::FrontFace::COUNTER_CLOCKWISE,
                index_buffer: d.index_buffer,
                first: k,
                count: 1,
            }),
        }
    }
    batches
}

fn batch_list(draws: &[Draw], commands: &mut Vec<IndirectCommand>) -> Vec<Batch> {
    let mut batches: Vec<Batch> = Vec::new();
    for d in draws {
        let at = commands.len() as u32;
        debug_assert!(
            d.index_offset / 4 <= u64::from(u32::MAX),
            "index offset past 16 GiB"
        );
        commands.push(IndirectCommand {
            index_count: d.index_count,
            instance_count: 1,
            // Index offsets are 4-aligned (u32 indices), as binding at them required.
            first_index: (d.index_offset / 4) as u32,
            vertex_offset: 0,
            first_instance: d.node,
        });
        let same = |b: &Batch| {
            (b.topology, b.cull, b.front, b.index_buffer)
                == (d.topology, d.cull, d.front, d.index_buffer)
                && b.count < MAX_BATCH
        };
        match batches.last_mut() {
            Some(b) if same(b) => b.count += 1,
            _ => batches.push(Batch {
                topology: d.topology,
                cull: d.cull,
                front: d.front,
                index_buffer: d.index_buffer,
                first: at,
                count: 1,
            }),
        }
    }
    batches
}
