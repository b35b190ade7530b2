//! Steps 5–7 of flattening for the render nodes, in three parallel passes.
//!
//! Render nodes are ordered by **node index, then primitive, then instance** — not by
//! traversal order — so that edits which keep the node list (transforms, visibility,
//! reparenting, material assignment) keep every render node at its index and the GPU sync
//! stays surgical. The traversal decides which nodes are in the scene and where they are.
//!
//! 1. *Visit*: the top of the hierarchy is split into ordered tasks, grouped per thread;
//!    each group walks its subtrees depth first (children in array order) computing world
//!    matrices and inherited visibility into a list of visits.
//! 2. *Scatter*: each thread owns a range of node indices and copies the visits that fall in
//!    it into the per-node table; a node reached twice is an error (two parents or a cycle).
//! 3. *Emit*: a prefix sum over node indices gives every node its render-node range; chunks of
//!    nodes write their render nodes straight into their slots and diff them against the
//!    previous flattening on the way.

use std::sync::Arc;

use crate::doc;
use glam::Affine3A;
use rayon::prelude::*;

use super::parse::{instance_transforms, CLASS_OPAQUE};
use super::render::{Affine, CameraInstance, LightInstance, RenderNode, NONE};
use super::view::{NodeTable, PrimTable, HAS_VIEW, INSTANCED, IN_SCENE, VISIBLE};
use crate::anim::Pose;
use crate::error::{Result, SceneError};
use crate::extensions;
use crate::model::Model;

/// Splitting the top of the hierarchy stops once there are this many tasks per thread…
const TASKS_PER_THREAD: usize = 16;
/// …or after this many levels have been split.
const MAX_SPLIT_DEPTH: usize = 8;
/// Nodes per chunk of the emit pass.
const EMIT_CHUNK: usize = 1 << 14;

/// One ordered piece of the traversal.
#[derive(Clone, Copy)]
pub(super) struct Task {
    pub node: u32,
    pub parent: u32,
    pub parent_world: Affine3A,
    pub parent_visible: bool,
    /// Walk the subtree, or visit only this node (its children are tasks of their own).
    pub descend: bool,
}

/// A visited node: what the per-node table needs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Visit {
    pub node: u32,
    pub parent: u32,
    /// Mesh and skin (`NONE` when absent), so later passes never read the node again.
    pub mesh: u32,
    pub skin: u32,
    pub visible: bool,
    pub instanced: bool,
    /// The node has a light or a camera.
    pub has_view: bool,
    pub world: Affine,
}

impl Visit {
    /// The node table's flags for this visit.
    pub fn flags(&self) -> u8 {
        IN_SCENE
            | if self.visible { VISIBLE } else { 0 }
            | if self.instanced { INSTANCED } else { 0 }
            | if self.has_view { HAS_VIEW } else { 0 }
    }
}

/// What one group of tasks produced. Kept between flattenings so that its buffers are
/// already allocated next time.
#[derive(Debug, Clone, Default)]
pub(crate) struct GroupOutput {
    pub(super) visits: Vec<Visit>,
    pub(super) lights: Vec<LightInstance>,
    pub(super) cameras: Vec<CameraInstance>,
}

/// What the diff needs to know of the previous flattening.
pub(super) struct Previous<'a> {
    /// The previous render nodes, when their count equals the new one (else all are dirty).
    pub nodes: Option<&'a [RenderNode]>,
    pub class: &'a [u8],
    pub current_class: &'a [u8],
}

/// Everything else the traversal derives from the model.
#[derive(Default)]
pub(crate) struct Traversal {
    pub lights: Vec<LightInstance>,
    pub cameras: Vec<CameraInstance>,
    pub instancing: Vec<(u32, Arc<[Affine3A]>)>,
    /// (render node, SSBO changed, TLAS changed), ascending; only when counts are equal.
    pub changed: Vec<(u32, bool, bool)>,
}

fn node_at(doc: &doc::Root, n: u32) -> Result<&doc::Node> {
    doc.nodes.get(n as usize).ok_or_else(|| SceneError::Node {
        index: n as usize,
        problem: "does not exist".into(),
    })
}

/// Pass 1 for one group: depth-first visits with world matrices.
pub(super) fn visit_group(
    model: &Model,
    pose: &Pose,
    tasks: &[Task],
    out: &mut GroupOutput,
) -> Result<()> {
    let doc = &model.doc;
    let mut stack: Vec<(u32, u32, Affine3A, bool)> = Vec::new();
    for task in tasks {
        let first_visit = out.visits.len();
        stack.push((
            task.node,
            task.parent,
            task.parent_world,
            task.parent_visible,
        ));
        while let Some((n, parent, parent_world, parent_visible)) = stack.pop() {
            if out.visits.len() - first_visit > doc.nodes.len() {
                return Err(SceneError::Node {
                    index: n as usize,
                    problem: "is part of a cycle in the node hierarchy".into(),
                });
            }
            let node = node_at(doc, n)?;
            // The pose overrides the animated components (see `crate::anim`).
            let local = pose.local_affine(n as usize, node);
            let world = if parent == NONE {
                local
            } else {
                parent_world * local
            };
            let visible = parent_visible && pose.node_visible(n as usize, node);
            let world_affine = Affine::from_affine3a(&world);
            let light = extensions::node_light(node);
            out.visits.push(Visit {
                node: n,
                parent,
                mesh: node.mesh.map_or(NONE, |m| m.value() as u32),
                skin: node.skin.map_or(NONE, |s| s.value() as u32),
                visible,
                instanced: node.mesh.is_some() && extensions::gpu_instancing(node).is_some(),
                has_view: light.is_some() || node.camera.is_some(),
                world: world_affine,
            });
            if let Some(light) = light {
                out.lights.push(LightInstance {
                    light: light as u32,
                    node: n,
                    world: world_affine,
                    visible,
                });
            }
            if let Some(camera) = node.camera {
                out.cameras.push(CameraInstance {
                    camera: camera.value() as u32,
                    node: n,
                    world: world_affine,
                });
            }
            if task.descend || n != task.node {
                if let children @ [_, ..] = node.children.as_slice() {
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
    Ok(())
}

/// Splits the top of the hierarchy into ordered tasks: a subtree task becomes a visit-only
/// task for its root followed by one subtree task per child.
fn split(doc: &doc::Root, pose: &Pose, roots: &[doc::Index<doc::Node>]) -> Vec<Task> {
    let mut tasks: Vec<Task> = roots
        .iter()
        .map(|r| Task {
            node: r.value() as u32,
            parent: NONE,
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
            let children = node.map(|n| &n.children).filter(|c| !c.is_empty());
            match (t.descend, node, children) {
                (true, Some(node), Some(children)) => {
                    changed = true;
                    let local = pose.local_affine(t.node as usize, node);
                    let world = if t.parent == NONE {
                        local
                    } else {
                        t.parent_world * local
                    };
                    let visible = t.parent_visible && pose.node_visible(t.node as usize, node);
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

/// Pass 2: copies the visits whose node lies in `first..first + world.len()` into the
/// per-node table slices.
/// One thread's node-index range of the node table.
struct TableSlice<'a> {
    world: &'a mut [Affine],
    parent: &'a mut [u32],
    mesh: &'a mut [u32],
    skin: &'a mut [u32],
    flags: &'a mut [u8],
}

fn scatter_range(outputs: &[GroupOutput], first: usize, t: TableSlice<'_>) -> Result<()> {
    let TableSlice {
        world,
        parent,
        mesh,
        skin,
        flags,
    } = t;
    let end = first + world.len();
    for out in outputs {
        for v in &out.visits {
            let n = v.node as usize;
            if n < first || n >= end {
                continue;
            }
            let k = n - first;
            if flags[k] & IN_SCENE != 0 {
                return Err(SceneError::Node {
                    index: n,
                    problem: "is reached twice in the scene (two parents or a cycle)".into(),
                });
            }
            flags[k] = v.flags();
            world[k] = v.world;
            parent[k] = v.parent;
            mesh[k] = v.mesh;
            skin[k] = v.skin;
        }
    }
    Ok(())
}

fn class_of(table: &[u8], material: u32) -> u8 {
    if material == NONE {
        CLASS_OPAQUE
    } else {
        table
            .get(material as usize)
            .copied()
            .unwrap_or(CLASS_OPAQUE)
    }
}

/// Writes one render node at `slot` of `dst` (global index `base + slot`), recording how it
/// differs from the previous one.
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
    if bytemuck::bytes_of(&rn) == bytemuck::bytes_of(old) && prev.class == prev.current_class {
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

/// A node with a mesh, as the emit pass sees it (from the node table).
pub(super) struct NodeAt<'a> {
    pub n: u32,
    pub mesh: usize,
    pub skin: u32,
    pub world: &'a Affine,
    pub visible: bool,
}

/// Render nodes of one node: primitive-major, then instance.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn emit_node(
    dst: &mut [RenderNode],
    base: usize,
    mut cursor: usize,
    table: &PrimTable,
    at: &NodeAt<'_>,
    instances: Option<&[Affine3A]>,
    prev: &Previous<'_>,
    changed: &mut Vec<(u32, bool, bool)>,
) -> usize {
    let NodeAt {
        n,
        mesh: m,
        skin,
        world,
        visible,
    } = *at;
    let first = table.mesh_first[m] as usize;
    let last = table.mesh_first[m + 1] as usize;
    let world3a = instances.map(|_| world.to_affine3a());
    for k in first..last {
        // Skinned vertices come out in world space: the node's transform does not apply.
        let skin = if table.skinnable[k] { skin } else { NONE };
        let rn = RenderNode {
            world: if skin == NONE {
                *world
            } else {
                Affine::IDENTITY
            },
            material: table.material[k],
            render_prim: table.render_prim[k],
            node: n,
            primitive: (k - first) as u32,
            instance: 0,
            skin,
            visible: visible as u32,
        };
        match (instances, world3a) {
            (Some(list), Some(w)) => {
                for (i, t) in list.iter().enumerate() {
                    let inst = RenderNode {
                        world: if skin == NONE {
                            Affine::from_affine3a(&(w * *t))
                        } else {
                            Affine::IDENTITY
                        },
                        instance: i as u32,
                        ..rn
                    };
                    put(dst, base, cursor, inst, prev, changed);
                    cursor += 1;
                }
            }
            _ => {
                put(dst, base, cursor, rn, prev, changed);
                cursor += 1;
            }
        }
    }
    cursor
}

/// Traverses scene `roots`, fills the node table and the registry ranges, and writes the
/// render nodes (reusing the allocation of `render_nodes`) diffed against `previous`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn traverse(
    model: &Model,
    pose: &Pose,
    table: &PrimTable,
    roots: &[doc::Index<doc::Node>],
    nodes: &mut NodeTable,
    node_start: &mut [u32],
    node_count: &mut [u32],
    render_nodes: &mut Vec<RenderNode>,
    previous: &[RenderNode],
    previous_class: &[u8],
    current_class: &[u8],
    pool: &mut Vec<GroupOutput>,
) -> Result<Traversal> {
    let doc = &model.doc;
    let node_total = doc.nodes.len();

    // Pass 1: visits.
    let tasks = split(doc, pose, roots);
    let groups = rayon::current_num_threads() * TASKS_PER_THREAD;
    let group_len = tasks.len().div_ceil(groups).max(1);
    let group_count = tasks.len().div_ceil(group_len);
    pool.resize_with(group_count, GroupOutput::default);
    let outputs = &mut pool[..group_count];
    let error = tasks
        .par_chunks(group_len)
        .zip(outputs.par_iter_mut())
        .filter_map(|(group, out)| {
            out.visits.clear();
            out.lights.clear();
            out.cameras.clear();
            visit_group(model, pose, group, out).err()
        })
        .reduce_with(|a, _| a);
    if let Some(e) = error {
        return Err(e);
    }

    // Pass 2: scatter into the node table, one node range per thread.
    let threads = rayon::current_num_threads().max(1);
    let range_len = node_total.div_ceil(threads).max(1);
    let outputs: &[GroupOutput] = outputs;
    let error = nodes
        .world
        .par_chunks_mut(range_len)
        .zip(nodes.parent.par_chunks_mut(range_len))
        .zip(nodes.mesh.par_chunks_mut(range_len))
        .zip(nodes.skin.par_chunks_mut(range_len))
        .zip(nodes.flags.par_chunks_mut(range_len))
        .enumerate()
        .filter_map(|(i, ((((world, parent), mesh), skin), flags))| {
            let slice = TableSlice {
                world,
                parent,
                mesh,
                skin,
                flags,
            };
            scatter_range(outputs, i * range_len, slice).err()
        })
        .reduce_with(|a, _| a);
    if let Some(e) = error {
        return Err(e);
    }

    // Instancing transforms (few nodes): decoded once per flattening.
    let mut instancing: Vec<(u32, Arc<[Affine3A]>)> = Vec::new();
    // Render-node ranges by node index.
    let mut total = 0u32;
    for n in 0..node_total {
        let mut count = 0;
        let m = nodes.mesh[n];
        if nodes.flags[n] & IN_SCENE != 0 && m != NONE {
            {
                let m = m as usize;
                let prims = table.mesh_first[m + 1] - table.mesh_first[m];
                let instances = match nodes.flags[n] & INSTANCED {
                    0 => 1,
                    _ => match instance_transforms(model, n)? {
                        Some(list) => {
                            let c = list.len() as u32;
                            instancing.push((n as u32, list));
                            c
                        }
                        None => 1,
                    },
                };
                count = prims * instances;
            }
        }
        node_start[n] = total;
        node_count[n] = count;
        total += count;
    }

    // Pass 3: emit in node order, chunk by chunk, into disjoint slices.
    let total = total as usize;
    // Only growth is written twice; in the steady state the old allocation is overwritten.
    render_nodes.truncate(total);
    render_nodes.resize(total, bytemuck::Zeroable::zeroed());
    let prev = Previous {
        nodes: (previous.len() == total).then_some(previous),
        class: previous_class,
        current_class,
    };
    let chunks = node_total.div_ceil(EMIT_CHUNK);
    let mut slices = Vec::with_capacity(chunks);
    let mut rest = render_nodes.as_mut_slice();
    for c in 0..chunks {
        let first = c * EMIT_CHUNK;
        let last = ((c + 1) * EMIT_CHUNK).min(node_total);
        let start = node_start[first] as usize;
        let end = if last == node_total {
            total
        } else {
            node_start[last] as usize
        };
        let (head, tail) = rest.split_at_mut(end - start);
        slices.push((first, last, start, head));
        rest = tail;
    }
    let instancing_ref = &instancing;
    let flags = &nodes.flags;
    let world = &nodes.world;
    let meshes = &nodes.mesh;
    let skins = &nodes.skin;
    let node_start_ref: &[u32] = node_start;
    let changed: Vec<Vec<(u32, bool, bool)>> = slices
        .into_par_iter()
        .map(|(first, last, base, dst)| {
            let mut changed = Vec::new();
            for n in first..last {
                if flags[n] & IN_SCENE == 0 || meshes[n] == NONE {
                    continue;
                }
                let instances = if flags[n] & INSTANCED != 0 {
                    // Built in node order, so a binary search finds it.
                    instancing_ref
                        .binary_search_by_key(&(n as u32), |(i, _)| *i)
                        .ok()
                        .map(|k| &instancing_ref[k].1[..])
                } else {
                    None
                };
                let cursor = node_start_ref[n] as usize - base;
                let at = NodeAt {
                    n: n as u32,
                    mesh: meshes[n] as usize,
                    skin: skins[n],
                    world: &world[n],
                    visible: flags[n] & VISIBLE != 0,
                };
                emit_node(
                    dst,
                    base,
                    cursor,
                    table,
                    &at,
                    instances,
                    &prev,
                    &mut changed,
                );
            }
            changed
        })
        .collect();

    let mut t = Traversal {
        instancing,
        ..Default::default()
    };
    for out in outputs {
        t.lights.extend_from_slice(&out.lights);
        t.cameras.extend_from_slice(&out.cameras);
    }
    // Node order, like the render nodes, so indices survive hierarchy edits.
    t.lights.sort_by_key(|l| l.node);
    t.cameras.sort_by_key(|c| c.node);
    t.changed = changed.into_iter().flatten().collect();
    Ok(t)
}
