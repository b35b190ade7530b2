//! The cheap path for transform and visibility edits: the model changes, the node is marked
//! dirty, and `update_world_matrices` recomputes only the dirty subtrees — O(subtree), not
//! O(scene) — marking exactly the render nodes whose state changed.
//!
//! Many dirty roots none of which lies under another (a pose moving thousands of nodes) are
//! handled in two steps: each subtree is *walked* in parallel, read only (the nodes and render
//! nodes whose state changes, with their new values), then the findings are *applied*.

use glam::Affine3A;
use rayon::prelude::*;

use super::prefetch::prefetch;
use super::render::{Affine, RenderNode, NONE};
use super::view::{Flattened, Source, HAS_VIEW, INSTANCED, IN_SCENE, VISIBLE};
use crate::extensions;

/// Flags a world update keeps (it recomputes only visibility).
const KEPT_FLAGS: u8 = INSTANCED | HAS_VIEW;
/// Fewer updates than this are written back on one thread.
const SERIAL_WRITE_BACK: usize = 4096;

/// From this many dirty roots on, the walks run in parallel (fewer are cheaper on one thread).
const PARALLEL_ROOTS: usize = 2048;

/// Dirty roots walked by one parallel task.
const ROOTS_PER_TASK: usize = 512;

/// What walks found: the changed nodes and render nodes with their new state.
#[derive(Debug, Clone, Default)]
pub(crate) struct Walked {
    nodes: Vec<(u32, Affine, bool)>,
    render_nodes: Vec<(u32, Affine, bool)>,
    /// The walk's stack (kept for its allocation).
    stack: Vec<(u32, Affine3A, bool)>,
}

impl Walked {
    fn clear(&mut self) {
        self.nodes.clear();
        self.render_nodes.clear();
    }
}

impl Flattened {
    /// Recomputes world matrices and visibility of the dirty nodes' subtrees, updates their
    /// render nodes, lights and cameras, and marks exactly the changed render nodes dirty.
    /// Cost: O(subtree) per dirty node; a subtree whose root did not move is skipped.
    pub(crate) fn update_world_matrices(&mut self, src: &Source) {
        let dirty = std::mem::take(&mut self.dirty_nodes);
        let lights_changed = if self.independent_roots(&dirty) {
            for &d in &dirty {
                self.dirty_node_marks[d as usize] = false;
            }
            self.update_in_parallel(src, &dirty)
        } else {
            self.update_in_order(src, &dirty)
        };
        if lights_changed {
            self.dirty.lights = true;
        }
        self.refresh_moved_skins(src);
    }

    /// Walks the subtrees of `dirty` in parallel (disjoint: walking one never reads what
    /// applying another writes), then applies what was found; returns whether a light changed.
    fn update_in_parallel(&mut self, src: &Source, dirty: &[u32]) -> bool {
        let mut pool = std::mem::take(&mut self.walk_pool);
        pool.resize_with(dirty.len().div_ceil(ROOTS_PER_TASK), Walked::default);
        pool.par_iter_mut()
            .zip(dirty.par_chunks(ROOTS_PER_TASK))
            .for_each(|(w, roots)| {
                w.clear();
                for (k, &root) in roots.iter().enumerate() {
                    self.prefetch_ahead(src, roots, k);
                    self.walk(src, root as usize, w);
                }
            });
        // Write back in parallel, each task owning an index range (the walks are disjoint:
        // every index is written once), then what is shared, in walk order.
        let nodes: Vec<&[(u32, Affine, bool)]> = pool.iter().map(|w| w.nodes.as_slice()).collect();
        let render: Vec<&[(u32, Affine, bool)]> =
            pool.iter().map(|w| w.render_nodes.as_slice()).collect();
        scatter(&mut self.nodes.world, &nodes, |w, &(_, world, _)| {
            *w = world
        });
        scatter(&mut self.nodes.flags, &nodes, |f, &(_, _, visible)| {
            *f = moved_flags(*f, visible);
        });
        scatter(
            &mut self.registry.nodes,
            &render,
            |rn, &(_, world, visible)| {
                set_render_node(rn, world, visible);
            },
        );
        let mut lights_changed = false;
        for w in &pool {
            lights_changed |= self.apply_shared(src, w);
        }
        self.walk_pool = pool;
        lights_changed
    }

    /// One subtree after the other, each written as it is walked: a root under another one
    /// sees its parent's new world. Returns whether a light changed.
    fn update_in_order(&mut self, src: &Source, dirty: &[u32]) -> bool {
        let mut stack: Vec<(u32, Affine3A, bool)> = Vec::new();
        let mut changes: Vec<(u32, Affine, bool)> = Vec::new();
        let mut lights_changed = false;
        for (k, &start) in dirty.iter().enumerate() {
            self.prefetch_ahead(src, dirty, k);
            let start = start as usize;
            self.dirty_node_marks[start] = false;
            if !self.nodes.in_scene(start) {
                continue;
            }
            let (parent_world, parent_visible) = self.parent_state(start);
            stack.clear();
            stack.push((start as u32, parent_world, parent_visible));
            while let Some((n, parent_world, parent_visible)) = stack.pop() {
                let n = n as usize;
                let (world3a, world, visible) =
                    self.node_state(src, n, &parent_world, parent_visible);
                if n != start && world == self.nodes.world[n] && visible == self.nodes.visible(n) {
                    continue; // nothing below can change either
                }
                self.nodes.world[n] = world;
                self.nodes.flags[n] = moved_flags(self.nodes.flags[n], visible);
                if self.deform.has_joints() {
                    self.deform.note_moved_joint(n);
                }
                changes.clear();
                self.render_node_changes(n, &world3a, visible, &mut changes);
                for &(i, world, visible) in &changes {
                    set_render_node(&mut self.registry.nodes[i as usize], world, visible);
                    self.dirty.ssbo.insert(i);
                    self.dirty.tlas.insert(i);
                }
                if self.nodes.flags[n] & HAS_VIEW != 0 {
                    lights_changed |= self.refresh_lights_and_cameras(src, n, &world3a, visible);
                }
                if let children @ [_, ..] = src.model.doc.nodes[n].children.as_slice() {
                    stack.extend(
                        children
                            .iter()
                            .map(|c| (c.value() as u32, world3a, visible)),
                    );
                }
            }
        }
        lights_changed
    }

    /// Whether the dirty roots are many, and none lies under another (checked with the dirty
    /// marks, still set: a walk up from each root, given up past a few steps per root).
    fn independent_roots(&self, dirty: &[u32]) -> bool {
        if dirty.len() < PARALLEL_ROOTS || rayon::current_num_threads() < 2 {
            return false;
        }
        let mut budget = 16 * dirty.len();
        for &root in dirty {
            let mut n = self.nodes.parent[root as usize];
            while n != NONE {
                if self.dirty_node_marks[n as usize] || budget == 0 {
                    return false;
                }
                budget -= 1;
                n = self.nodes.parent[n as usize];
            }
        }
        true
    }

    /// Finds what changes in the subtree of `start` (read only): every node whose world or
    /// visibility differs from what is stored, below `start` only where its parent changed.
    fn walk(&self, src: &Source, start: usize, out: &mut Walked) {
        if !self.nodes.in_scene(start) {
            return;
        }
        let (parent_world, parent_visible) = self.parent_state(start);
        let mut stack = std::mem::take(&mut out.stack);
        stack.clear();
        stack.push((start as u32, parent_world, parent_visible));
        while let Some((n, parent_world, parent_visible)) = stack.pop() {
            let n = n as usize;
            let (world3a, world, visible) = self.node_state(src, n, &parent_world, parent_visible);
            if n != start && world == self.nodes.world[n] && visible == self.nodes.visible(n) {
                continue; // nothing below can change either
            }
            out.nodes.push((n as u32, world, visible));
            self.render_node_changes(n, &world3a, visible, &mut out.render_nodes);
            stack.extend(
                src.model.doc.nodes[n]
                    .children
                    .iter()
                    .map(|c| (c.value() as u32, world3a, visible)),
            );
        }
        out.stack = stack;
    }

    /// What a walk found that other state shares (once its worlds are written): moved
    /// joints, lights and cameras, and the dirty sets; returns whether a light changed.
    fn apply_shared(&mut self, src: &Source, walked: &Walked) -> bool {
        let mut lights_changed = false;
        let joints = self.deform.has_joints();
        if joints || !self.lights.is_empty() || !self.cameras.is_empty() {
            for &(n, world, visible) in &walked.nodes {
                let n = n as usize;
                if joints {
                    self.deform.note_moved_joint(n);
                }
                if self.nodes.flags[n] & HAS_VIEW != 0 {
                    lights_changed |=
                        self.refresh_lights_and_cameras(src, n, &world.to_affine3a(), visible);
                }
            }
        }
        for &(i, ..) in &walked.render_nodes {
            self.dirty.ssbo.insert(i);
            self.dirty.tlas.insert(i);
        }
        lights_changed
    }

    /// The stored world and visibility of `n`'s parent (identity and visible for a root).
    fn parent_state(&self, n: usize) -> (Affine3A, bool) {
        match self.nodes.parent[n] {
            NONE => (Affine3A::IDENTITY, true),
            p => (
                self.nodes.world[p as usize].to_affine3a(),
                self.nodes.visible(p as usize),
            ),
        }
    }

    /// A node's world (both forms) and visibility under a parent's.
    #[inline]
    fn node_state(
        &self,
        src: &Source,
        n: usize,
        parent_world: &Affine3A,
        parent_visible: bool,
    ) -> (Affine3A, Affine, bool) {
        let node = &src.model.doc.nodes[n];
        // The pose overrides the animated components (see `crate::anim`).
        let local = src.pose.local_affine(n, node);
        let world3a = if self.nodes.parent[n] == NONE {
            local
        } else {
            *parent_world * local
        };
        let visible = parent_visible && src.pose.node_visible(n, node);
        (world3a, Affine::from_affine3a(&world3a), visible)
    }

    /// Prefetches what the walk from `dirty[k + AHEAD]` reads first, in two stages: the
    /// per-node entries at twice the distance, then what those entries point to.
    #[inline]
    fn prefetch_ahead(&self, src: &Source, dirty: &[u32], k: usize) {
        const AHEAD: usize = 8;
        if let Some(&far) = dirty.get(k + 2 * AHEAD) {
            let far = far as usize;
            prefetch(&self.nodes.parent, far);
            prefetch(&self.nodes.world, far);
            prefetch(&self.registry.node_start, far);
            prefetch(&src.model.doc.nodes, far);
            src.pose.prefetch(far);
        }
        if let Some(&near) = dirty.get(k + AHEAD) {
            let near = near as usize;
            if let Some(&parent) = self.nodes.parent.get(near) {
                prefetch(&self.nodes.world, parent as usize);
            }
            if let Some(&first) = self.registry.node_start.get(near) {
                prefetch(&self.registry.nodes, first as usize);
            }
            src.pose.prefetch_values(near);
        }
    }

    /// The render nodes of node `n` whose world or visibility changes, with the new values.
    fn render_node_changes(
        &self,
        n: usize,
        world: &Affine3A,
        visible: bool,
        out: &mut Vec<(u32, Affine, bool)>,
    ) {
        let range = self.registry.render_nodes_for_node(n);
        if range.is_empty() {
            return;
        }
        let instances = self.instances_of(n);
        let world_affine = Affine::from_affine3a(world);
        for i in range {
            let rn = &self.registry.nodes[i];
            let new_world = render_world(rn, world, world_affine, instances.as_deref());
            if rn.world != new_world || rn.is_visible() != visible {
                out.push((i as u32, new_world, visible));
            }
        }
    }

    /// The `EXT_mesh_gpu_instancing` transforms of node `n`, if it has them.
    fn instances_of(&self, n: usize) -> Option<std::sync::Arc<[Affine3A]>> {
        (self.nodes.flags[n] & INSTANCED != 0)
            .then(|| self.instancing.get(&(n as u32)).cloned())
            .flatten()
    }

    fn refresh_lights_and_cameras(
        &mut self,
        src: &Source,
        n: usize,
        world: &Affine3A,
        visible: bool,
    ) -> bool {
        let node = &src.model.doc.nodes[n];
        let mut changed = false;
        let w = Affine::from_affine3a(world);
        if extensions::node_light(node).is_some() {
            for l in self.lights.iter_mut().filter(|l| l.node == n as u32) {
                if l.world != w || l.visible != visible {
                    l.world = w;
                    l.visible = visible;
                    changed = true;
                }
            }
        }
        if node.camera.is_some() {
            for c in self.cameras.iter_mut().filter(|c| c.node == n as u32) {
                c.world = w;
            }
        }
        changed
    }
}

/// A moved node's table flags: visibility recomputed, the other kept.
#[inline]
fn moved_flags(old: u8, visible: bool) -> u8 {
    (old & KEPT_FLAGS) | IN_SCENE | if visible { VISIBLE } else { 0 }
}

/// Writes a render node's new world and visibility (the caller marks it dirty).
#[inline]
fn set_render_node(rn: &mut RenderNode, world: Affine, visible: bool) {
    rn.world = world;
    rn.visible = visible as u32;
}

/// The world of render node `rn` of a node whose world is `world` (`world_affine`, packed).
#[inline]
fn render_world(
    rn: &RenderNode,
    world: &Affine3A,
    world_affine: Affine,
    instances: Option<&[Affine3A]>,
) -> Affine {
    match instances {
        _ if rn.skin != NONE => Affine::IDENTITY,
        Some(list) => Affine::from_affine3a(&(*world * list[rn.instance as usize])),
        None => world_affine,
    }
}

/// Writes `updates` (every list's `(index, ..)` entries) into `target` in parallel: each task
/// owns a contiguous range of `target` and takes, from all lists, the entries inside it. The
/// indices must be distinct (a later duplicate would win only within its task).
fn scatter<T: Send>(
    target: &mut [T],
    updates: &[&[(u32, Affine, bool)]],
    write: impl Fn(&mut T, &(u32, Affine, bool)) + Sync,
) {
    let total: usize = updates.iter().map(|u| u.len()).sum();
    let tasks = rayon::current_num_threads() * 2;
    if total < SERIAL_WRITE_BACK || tasks < 4 {
        for u in updates.iter().flat_map(|u| u.iter()) {
            write(&mut target[u.0 as usize], u);
        }
        return;
    }
    let chunk = target.len().div_ceil(tasks).max(1);
    target
        .par_chunks_mut(chunk)
        .enumerate()
        .for_each(|(k, part)| {
            let range = k * chunk..k * chunk + part.len();
            for u in updates.iter().flat_map(|u| u.iter()) {
                if range.contains(&(u.0 as usize)) {
                    write(&mut part[u.0 as usize - range.start], u);
                }
            }
        });
}
