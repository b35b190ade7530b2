//! Steps 5–7 of flattening for the render nodes: a depth-first traversal of the scene, run
//! in parallel over independent subtrees, writing each render node straight into its final
//! slot and diffing it against the previous flattening on the way.
//!
//! The top of the hierarchy is split into ordered tasks, and consecutive tasks are grouped.
//! A first pass counts each group's render nodes (reading only children, mesh and instance
//! counts) so that every group knows its output range; the second pass walks again,
//! computing world matrices. Render-node order is exactly the sequential pre-order.

use std::sync::Arc;

use glam::Affine3A;
use gltf::json;
use rayon::prelude::*;

use super::local::local_affine;
use super::parse::{instance_count, instance_transforms};
use super::render::{Affine, CameraInstance, LightInstance, RenderNode, NONE};
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::model::Model;
use crate::scene::PrimTable;
use crate::validate::NO_PARENT;

/// Splitting the top of the hierarchy stops once there are this many tasks per thread…
const TASKS_PER_THREAD: usize = 16;
/// …or after this many levels have been split.
const MAX_SPLIT_DEPTH: usize = 8;

/// One ordered piece of the traversal.
#[derive(Clone, Copy)]
struct Task {
    node: u32,
    parent: u32,
    parent_world: Affine3A,
    parent_visible: bool,
    /// Walk the subtree, or emit only this node (its children are tasks of their own).
    descend: bool,
}

/// What one group of tasks produced. Kept between flattenings so that its buffers are
/// already allocated next time.
#[derive(Debug, Clone, Default)]
pub(crate) struct GroupOutput {
    count: usize,
    /// (node, parent) of every visited node, in pre-order.
    visited: Vec<(u32, u32)>,
    /// (node, first render node, count) of nodes with a mesh; the start is global.
    ranges: Vec<(u32, u32, u32)>,
    lights: Vec<LightInstance>,
    cameras: Vec<CameraInstance>,
    instancing: Vec<(u32, Arc<[Affine3A]>)>,
    /// (render node, SSBO changed, TLAS changed), ascending.
    changed: Vec<(u32, bool, bool)>,
}

impl GroupOutput {
    fn clear(&mut self) {
        self.count = 0;
        self.visited.clear();
        self.ranges.clear();
        self.lights.clear();
        self.cameras.clear();
        self.instancing.clear();
        self.changed.clear();
    }
}

/// What the diff needs to know of the previous flattening.
pub(crate) struct Previous<'a> {
    /// The previous render nodes, when their count equals the new one (else all are dirty).
    pub nodes: Option<&'a [RenderNode]>,
    pub class: &'a [u8],
    pub current_class: &'a [u8],
}

/// Per-node outputs written by [`traverse`].
pub(crate) struct NodeOutputs<'a> {
    pub parent: &'a mut Vec<u32>,
    pub in_scene: &'a mut Vec<bool>,
    pub node_start: &'a mut Vec<u32>,
    pub node_count: &'a mut Vec<u32>,
}

/// Everything else the traversal derives from the model.
#[derive(Default)]
pub(crate) struct Traversal {
    pub lights: Vec<LightInstance>,
    pub cameras: Vec<CameraInstance>,
    pub instancing: Vec<(u32, Arc<[Affine3A]>)>,
    /// (render node, SSBO changed, TLAS changed), ascending; empty when counts differ.
    pub changed: Vec<(u32, bool, bool)>,
}

fn cycle(n: u32) -> SceneError {
    SceneError::Node {
        index: n as usize,
        problem: "is part of a cycle in the node hierarchy".into(),
    }
}

fn node_at(doc: &json::Root, n: u32) -> Result<&json::Node> {
    doc.nodes.get(n as usize).ok_or_else(|| SceneError::Node {
        index: n as usize,
        problem: "does not exist".into(),
    })
}

/// Render nodes a node produces: primitives × instances.
#[inline]
fn render_count(model: &Model, table: &PrimTable, n: u32, node: &json::Node) -> usize {
    let Some(mesh) = node.mesh else { return 0 };
    let m = mesh.value();
    let prims = (table.mesh_first[m + 1] - table.mesh_first[m]) as usize;
    match extensions::gpu_instancing(node) {
        None => prims,
        Some(_) => prims * instance_count(model, n as usize),
    }
}

/// Pass 1: visit the group's nodes, recording (node, parent) and counting render nodes.
fn count_group(
    model: &Model,
    table: &PrimTable,
    tasks: &[Task],
    out: &mut GroupOutput,
) -> Result<()> {
    let doc = &model.doc;
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for task in tasks {
        let first_visit = out.visited.len();
        stack.push((task.node, task.parent));
        while let Some((n, parent)) = stack.pop() {
            if out.visited.len() - first_visit > doc.nodes.len() {
                return Err(cycle(n));
            }
            let node = node_at(doc, n)?;
            out.visited.push((n, parent));
            out.count += render_count(model, table, n, node);
            if task.descend || n != task.node {
                if let Some(children) = &node.children {
                    stack.extend(children.iter().rev().map(|c| (c.value() as u32, n)));
                }
            }
        }
    }
    Ok(())
}

fn class_of(table: &[u8], material: u32) -> u8 {
    if material == NONE {
        super::parse::CLASS_OPAQUE
    } else {
        table
            .get(material as usize)
            .copied()
            .unwrap_or(super::parse::CLASS_OPAQUE)
    }
}

/// Writes one render node at `slot`, recording how it differs from the previous one.
#[inline]
fn put(
    dst: &mut [RenderNode],
    base: usize,
    slot: usize,
    rn: RenderNode,
    prev: &Previous<'_>,
    changed: &mut Vec<(u32, bool, bool)>,
) {
    dst[slot] = rn;
    let Some(old_nodes) = prev.nodes else { return };
    let index = base + slot;
    let old = &old_nodes[index];
    let same_class = prev.class == prev.current_class;
    if bytemuck::bytes_of(&rn) == bytemuck::bytes_of(old) && same_class {
        return;
    }
    let class_changed =
        class_of(prev.current_class, rn.material) != class_of(prev.class, old.material);
    let moved =
        rn.world != old.world || rn.render_prim != old.render_prim || rn.visible != old.visible;
    let ssbo = moved || rn.material != old.material;
    let tlas = moved || class_changed;
    if ssbo || tlas {
        changed.push((index as u32, ssbo, tlas));
    }
}

/// Pass 2: walk the group again, writing its render nodes into `dst` (which starts at
/// global index `base`).
fn write_group(
    model: &Model,
    table: &PrimTable,
    tasks: &[Task],
    dst: &mut [RenderNode],
    base: usize,
    prev: &Previous<'_>,
    out: &mut GroupOutput,
) -> Result<()> {
    let doc = &model.doc;
    let mut stack: Vec<(u32, u32, Affine3A, bool)> = Vec::new();
    let mut cursor = 0usize;
    for task in tasks {
        stack.push((
            task.node,
            task.parent,
            task.parent_world,
            task.parent_visible,
        ));
        while let Some((n, parent, parent_world, parent_visible)) = stack.pop() {
            let node = node_at(doc, n)?;
            let local = local_affine(node);
            let world = if parent == NO_PARENT {
                local
            } else {
                parent_world * local
            };
            let visible = parent_visible && extensions::node_visible(node);
            if let Some(mesh) = node.mesh {
                let m = mesh.value();
                let instances = match extensions::gpu_instancing(node) {
                    None => None,
                    Some(_) => instance_transforms(model, n as usize)?,
                };
                let first = table.mesh_first[m] as usize;
                let last = table.mesh_first[m + 1] as usize;
                let count = (last - first) * instances.as_ref().map_or(1, |l| l.len());
                if cursor + count > dst.len() {
                    return Err(SceneError::Node {
                        index: n as usize,
                        problem: "changed while it was flattened".into(),
                    });
                }
                let start = cursor;
                let skin = node.skin.map_or(NONE, |s| s.value() as u32);
                let world_affine = Affine::from_affine3a(&world);
                for k in first..last {
                    let rn = RenderNode {
                        world: world_affine,
                        material: table.material[k],
                        render_prim: table.render_prim[k],
                        node: n,
                        primitive: (k - first) as u32,
                        instance: 0,
                        skin,
                        visible: visible as u32,
                    };
                    match &instances {
                        None => {
                            put(dst, base, cursor, rn, prev, &mut out.changed);
                            cursor += 1;
                        }
                        Some(list) => {
                            for (i, t) in list.iter().enumerate() {
                                let inst = RenderNode {
                                    world: Affine::from_affine3a(&(world * *t)),
                                    instance: i as u32,
                                    ..rn
                                };
                                put(dst, base, cursor, inst, prev, &mut out.changed);
                                cursor += 1;
                            }
                        }
                    }
                }
                out.ranges.push((n, (base + start) as u32, count as u32));
                if let Some(list) = instances {
                    out.instancing.push((n, list));
                }
            }
            if let Some(light) = extensions::node_light(node) {
                out.lights.push(LightInstance {
                    light: light as u32,
                    node: n,
                    world: Affine::from_affine3a(&world),
                    visible,
                });
            }
            if let Some(camera) = node.camera {
                out.cameras.push(CameraInstance {
                    camera: camera.value() as u32,
                    node: n,
                    world: Affine::from_affine3a(&world),
                });
            }
            if task.descend || n != task.node {
                if let Some(children) = &node.children {
                    stack.extend(
                        children
                            .iter()
                            .rev()
                            .map(|c| (c.value() as u32, n, world, visible)),
                    );
                }
            }
        }
    }
    if cursor != dst.len() {
        return Err(SceneError::Scene {
            index: 0,
            problem: "render-node count changed while flattening".into(),
        });
    }
    Ok(())
}

/// Splits the top of the hierarchy into ordered tasks: a subtree task becomes an
/// emit-only task for its root followed by one subtree task per child.
fn split(doc: &json::Root, roots: &[json::Index<json::Node>]) -> Vec<Task> {
    let mut tasks: Vec<Task> = roots
        .iter()
        .map(|r| Task {
            node: r.value() as u32,
            parent: NO_PARENT,
            parent_world: Affine3A::IDENTITY,
            parent_visible: true,
            descend: true,
        })
        .collect();
    let target = rayon::current_num_threads() * TASKS_PER_THREAD;
    for _ in 0..MAX_SPLIT_DEPTH {
        if tasks.len() >= target || rayon::current_num_threads() == 1 {
            break;
        }
        let mut next = Vec::with_capacity(tasks.len() * 2);
        let mut changed = false;
        for t in tasks {
            let node = doc.nodes.get(t.node as usize);
            let children = node
                .and_then(|n| n.children.as_ref())
                .filter(|c| !c.is_empty());
            match (t.descend, node, children) {
                (true, Some(node), Some(children)) => {
                    changed = true;
                    let local = local_affine(node);
                    let world = if t.parent == NO_PARENT {
                        local
                    } else {
                        t.parent_world * local
                    };
                    let visible = t.parent_visible && extensions::node_visible(node);
                    next.push(Task {
                        descend: false,
                        ..t
                    });
                    next.extend(children.iter().map(|c| Task {
                        node: c.value() as u32,
                        parent: t.node,
                        parent_world: world,
                        parent_visible: visible,
                        descend: true,
                    }));
                }
                _ => next.push(t),
            }
        }
        tasks = next;
        if !changed {
            break;
        }
    }
    tasks
}

/// Traverses scene `roots` into `render_nodes` (whose allocation is reused), fills the
/// per-node outputs and diffs against `previous`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn traverse(
    model: &Model,
    table: &PrimTable,
    roots: &[json::Index<json::Node>],
    nodes: NodeOutputs<'_>,
    render_nodes: &mut Vec<RenderNode>,
    previous: &[RenderNode],
    previous_class: &[u8],
    current_class: &[u8],
    pool: &mut Vec<GroupOutput>,
) -> Result<Traversal> {
    let tasks = split(&model.doc, roots);
    let groups = rayon::current_num_threads() * TASKS_PER_THREAD;
    let group_len = tasks.len().div_ceil(groups).max(1);
    let group_count = tasks.len().div_ceil(group_len);
    pool.resize_with(group_count, GroupOutput::default);
    let outputs = &mut pool[..group_count];

    // Pass 1: counts and visits.
    let error = tasks
        .par_chunks(group_len)
        .zip(outputs.par_iter_mut())
        .filter_map(|(group, out)| {
            out.clear();
            count_group(model, table, group, out).err()
        })
        .reduce_with(|a, _| a);
    if let Some(e) = error {
        return Err(e);
    }

    // Per-node outputs; a node reached twice means two parents or a cycle.
    for out in outputs.iter() {
        for &(n, parent) in &out.visited {
            let n = n as usize;
            if nodes.in_scene[n] {
                return Err(SceneError::Node {
                    index: n,
                    problem: "is reached twice in the scene (two parents or a cycle)".into(),
                });
            }
            nodes.in_scene[n] = true;
            nodes.parent[n] = parent;
        }
    }

    // Pass 2: each group writes its own slice of the final array.
    let total: usize = outputs.iter().map(|o| o.count).sum();
    // Only growth is written twice; in the steady state the old allocation is overwritten.
    render_nodes.truncate(total);
    render_nodes.resize(total, bytemuck::Zeroable::zeroed());
    let prev = Previous {
        nodes: (previous.len() == total).then_some(previous),
        class: previous_class,
        current_class,
    };
    let mut slices = Vec::with_capacity(group_count);
    let mut rest = render_nodes.as_mut_slice();
    let mut base = 0;
    for out in outputs.iter() {
        let (head, tail) = rest.split_at_mut(out.count);
        slices.push((head, base));
        base += out.count;
        rest = tail;
    }
    let error = tasks
        .par_chunks(group_len)
        .zip(slices.into_par_iter())
        .zip(outputs.par_iter_mut())
        .filter_map(|((group, (dst, base)), out)| {
            write_group(model, table, group, dst, base, &prev, out).err()
        })
        .reduce_with(|a, _| a);
    if let Some(e) = error {
        return Err(e);
    }

    let mut t = Traversal::default();
    for out in outputs.iter_mut() {
        for &(n, start, count) in &out.ranges {
            nodes.node_start[n as usize] = start;
            nodes.node_count[n as usize] = count;
        }
        t.lights.append(&mut out.lights);
        t.cameras.append(&mut out.cameras);
        t.instancing.append(&mut out.instancing);
        t.changed.append(&mut out.changed);
    }
    Ok(t)
}
