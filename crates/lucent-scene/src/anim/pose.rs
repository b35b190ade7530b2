//! [`Pose`]: the animated values laid over the authored document. Playing is not editing:
//! the model keeps its authored values and the flattening asks the pose first.

use glam::Affine3A;
use rayon::prelude::*;

use super::json::PosedDoc;
use super::program::{self, NodeEntry, Program};
use crate::doc;
use crate::extensions;
use crate::flatten::{local_affine, node_matrix, Trs, NONE};

/// Samplers evaluated on one thread below this count; above, in parallel chunks.
const PARALLEL_SAMPLERS: usize = 4096;

/// The posed components of one node (only those in its entry's mask are meaningful).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct NodeValues {
    pub t: [f32; 3],
    pub r: [f32; 4],
    pub s: [f32; 3],
    pub visible: bool,
}

/// Bitwise comparison, so that an unchanged NaN is unchanged.
fn same<const N: usize>(a: &[f32; N], b: &[f32; N]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl NodeValues {
    fn same_as(&self, other: &NodeValues, mask: u8) -> bool {
        (mask & program::TRANSLATION == 0 || same(&self.t, &other.t))
            && (mask & program::ROTATION == 0 || same(&self.r, &other.r))
            && (mask & program::SCALE == 0 || same(&self.s, &other.s))
            && (mask & program::VISIBLE == 0 || self.visible == other.visible)
    }
}

/// Animated values over the authored model: sparse (only what the selected animations
/// drive) and empty — costing one branch per lookup — when nothing is posed.
#[derive(Debug, Clone, Default)]
pub struct Pose {
    pub(crate) program: Option<Program>,
    time: f32,
    scratch: Vec<f32>,
    /// Current values, and the next frame's being evaluated (swapped on commit).
    values: Vec<NodeValues>,
    next_values: Vec<NodeValues>,
    weights: Vec<f32>,
    next_weights: Vec<f32>,
    pub(crate) fields: Vec<f32>,
    next_fields: Vec<f32>,
    /// Posed copy of the document, when materials, lights or cameras are animated.
    pub(crate) doc: Option<PosedDoc>,
    /// What the last commit changed (reused buffers).
    pub(crate) changed_nodes: Vec<u32>,
    pub(crate) changed_weights: Vec<u32>,
    pub(crate) changed_objects: Vec<u32>,
    object_marks: Vec<bool>,
}

impl Pose {
    /// True when nothing is posed (no selection, or one that drives nothing).
    pub fn is_empty(&self) -> bool {
        self.program
            .as_ref()
            .is_none_or(|p| p.entries.is_empty() && p.objects.is_empty())
    }

    /// The animations posed, in order (later ones win on a shared target).
    pub fn animations(&self) -> &[usize] {
        self.program.as_ref().map_or(&[], |p| &p.animations)
    }

    /// The time posed (`None` when nothing is).
    pub fn time(&self) -> Option<f32> {
        self.program.as_ref().map(|_| self.time)
    }

    /// Channels the selection holds that animate nothing, and why.
    pub fn warnings(&self) -> &[String] {
        self.program.as_ref().map_or(&[], |p| &p.warnings)
    }

    /// The nodes whose transform, visibility or weights are posed, in first-posed order.
    pub fn posed_nodes(&self) -> impl Iterator<Item = usize> + '_ {
        self.entries().iter().map(|e| e.node as usize)
    }

    fn entries(&self) -> &[NodeEntry] {
        self.program.as_ref().map_or(&[], |p| &p.entries)
    }

    #[inline]
    fn entry(&self, node: usize) -> Option<(&NodeEntry, &NodeValues)> {
        let p = self.program.as_ref()?;
        let e = *p.slot.get(node)?;
        if e == NONE {
            return None;
        }
        Some((&p.entries[e as usize], &self.values[e as usize]))
    }

    /// The posed morph weights of a node (`None` when its weights are not animated).
    pub fn weights(&self, node: usize) -> Option<&[f32]> {
        let (e, _) = self.entry(node)?;
        (e.mask & program::WEIGHTS != 0).then(|| {
            let (start, len) = e.weights;
            &self.weights[start as usize..(start + len) as usize]
        })
    }

    /// The document as rendered: `doc` (the authored one), or the posed copy of it while
    /// materials, lights or cameras are posed.
    pub fn render_doc<'a>(&'a self, doc: &'a doc::Root) -> &'a doc::Root {
        self.doc.as_ref().map_or(doc, |d| &d.root)
    }

    /// A node's translation, rotation and scale under the pose (`None` when none of them
    /// is posed): posed components replace the authored ones, the others come from the
    /// node (a `matrix` is decomposed for them).
    pub fn posed_trs(&self, node: usize, n: &doc::Node) -> Option<Trs> {
        const TRS: u8 = program::TRANSLATION | program::ROTATION | program::SCALE;
        let (e, v) = self.entry(node).filter(|(e, _)| e.mask & TRS != 0)?;
        let mut trs = match &n.matrix {
            Some(m) => {
                let (s, r, t) = Affine3A::from_mat4(node_matrix(m)).to_scale_rotation_translation();
                Trs {
                    translation: t.to_array(),
                    rotation: r.to_array(),
                    scale: s.to_array(),
                }
            }
            None => Trs::of_node(n),
        };
        if e.mask & program::TRANSLATION != 0 {
            trs.translation = v.t;
        }
        if e.mask & program::ROTATION != 0 {
            trs.rotation = v.r;
        }
        if e.mask & program::SCALE != 0 {
            trs.scale = v.s;
        }
        Some(trs)
    }

    /// A node's local transform under the pose (the flattening's one source of it).
    #[inline]
    pub fn local_affine(&self, node: usize, n: &doc::Node) -> Affine3A {
        match self.posed_trs(node, n) {
            Some(trs) => trs.to_affine(),
            None => local_affine(n),
        }
    }

    /// A node's own `KHR_node_visibility` flag under the pose.
    #[inline]
    pub fn node_visible(&self, node: usize, n: &doc::Node) -> bool {
        match self.entry(node) {
            Some((e, v)) if e.mask & program::VISIBLE != 0 => v.visible,
            _ => extensions::node_visible(n),
        }
    }

    /// Installs a freshly compiled program; its first commit reports everything changed.
    pub(crate) fn install(&mut self, program: Program) {
        self.values.clear();
        self.values
            .resize(program.entries.len(), NodeValues::default());
        self.weights.clear();
        self.weights.resize(program.weight_len, 0.0);
        self.fields.clear();
        self.fields.resize(program.field_len, 0.0);
        self.program = Some(program);
    }

    /// Replaces the program by one of the same layout, keeping the current values to
    /// diff the next evaluation against.
    pub(crate) fn replace(&mut self, program: Program) {
        self.program = Some(program);
    }

    /// Drops everything posed.
    pub(crate) fn clear(&mut self) {
        self.program = None;
        self.doc = None;
        self.values.clear();
        self.weights.clear();
        self.fields.clear();
    }

    /// Evaluates every sampler once at `time` and routes the values to their targets.
    pub(crate) fn evaluate(&mut self, time: f32) {
        let Some(p) = self.program.as_ref() else {
            return;
        };
        self.time = time;
        self.scratch.resize(p.scratch_len, 0.0);
        eval_samplers(p, time, &mut self.scratch);
        self.next_values
            .resize(p.entries.len(), NodeValues::default());
        self.next_weights.resize(p.weight_len, 0.0);
        self.next_fields.resize(p.field_len, 0.0);
        for w in &p.writes {
            let src = &self.scratch[p.offsets[w.sampler as usize] as usize..];
            match w.dest {
                program::Dest::Translation(e) => {
                    self.next_values[e as usize].t.copy_from_slice(&src[..3])
                }
                program::Dest::Rotation(e) => {
                    self.next_values[e as usize].r.copy_from_slice(&src[..4])
                }
                program::Dest::Scale(e) => {
                    self.next_values[e as usize].s.copy_from_slice(&src[..3])
                }
                // The animation pointer specification: 0 is false, anything else true.
                program::Dest::Visible(e) => self.next_values[e as usize].visible = src[0] != 0.0,
                program::Dest::Weights(start, len) => {
                    let (start, len) = (start as usize, len as usize);
                    self.next_weights[start..start + len].copy_from_slice(&src[..len]);
                }
                program::Dest::Field(start, len) => {
                    let (start, len) = (start as usize, len as usize);
                    self.next_fields[start..start + len].copy_from_slice(&src[..len]);
                }
            }
        }
    }

    /// Makes the evaluated values current and lists what changed since the last commit
    /// (everything when `all`, after a new program was installed).
    pub(crate) fn commit(&mut self, all: bool) {
        self.changed_nodes.clear();
        self.changed_weights.clear();
        self.changed_objects.clear();
        let Some(p) = self.program.as_ref() else {
            return;
        };
        for (i, e) in p.entries.iter().enumerate() {
            let (old, new) = (&self.values[i], &self.next_values[i]);
            if all || !old.same_as(new, e.mask) {
                self.changed_nodes.push(e.node);
            }
            if e.mask & program::WEIGHTS != 0 {
                let r = e.weights.0 as usize..(e.weights.0 + e.weights.1) as usize;
                let same = self.weights[r.clone()]
                    .iter()
                    .zip(&self.next_weights[r])
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                if all || !same {
                    self.changed_weights.push(e.node);
                }
            }
        }
        self.object_marks.clear();
        self.object_marks.resize(p.objects.len(), all);
        for f in &p.fields {
            let r = f.offset as usize..(f.offset + f.width) as usize;
            let same = self.fields[r.clone()]
                .iter()
                .zip(&self.next_fields[r])
                .all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                self.object_marks[f.object as usize] = true;
            }
        }
        for (o, &changed) in self.object_marks.iter().enumerate() {
            if changed {
                self.changed_objects.push(o as u32);
            }
        }
        std::mem::swap(&mut self.values, &mut self.next_values);
        std::mem::swap(&mut self.weights, &mut self.next_weights);
        std::mem::swap(&mut self.fields, &mut self.next_fields);
    }
}

/// Evaluates each sampler into its scratch range; in parallel chunks for big selections
/// (each chunk owns a disjoint slice of the scratch buffer).
fn eval_samplers(p: &Program, time: f32, scratch: &mut [f32]) {
    let n = p.samplers.len();
    if n < PARALLEL_SAMPLERS {
        for (s, &o) in p.samplers.iter().zip(&p.offsets) {
            s.view(&p.data).eval(time, &mut scratch[o as usize..]);
        }
        return;
    }
    let offset = |i: usize| {
        if i == n {
            p.scratch_len
        } else {
            p.offsets[i] as usize
        }
    };
    let chunk = n.div_ceil(rayon::current_num_threads() * 4).max(1);
    let mut parts = Vec::with_capacity(n.div_ceil(chunk));
    let mut rest = scratch;
    for first in (0..n).step_by(chunk) {
        let last = (first + chunk).min(n);
        let (head, tail) = rest.split_at_mut(offset(last) - offset(first));
        parts.push((first, last, head));
        rest = tail;
    }
    parts.into_par_iter().for_each(|(first, last, out)| {
        let base = offset(first);
        for i in first..last {
            p.samplers[i]
                .view(&p.data)
                .eval(time, &mut out[offset(i) - base..]);
        }
    });
}

/// Prefetch hints for the transform fast path (see `flatten::prefetch`).
impl Pose {
    /// The slot of `node`, read first by every lookup.
    #[inline]
    pub(crate) fn prefetch(&self, node: usize) {
        if let Some(p) = &self.program {
            crate::flatten::prefetch(&p.slot, node);
        }
    }

    /// The entry and values of `node` (its slot should be cached by now).
    #[inline]
    pub(crate) fn prefetch_values(&self, node: usize) {
        let Some(p) = &self.program else { return };
        if let Some(&e) = p.slot.get(node).filter(|&&e| e != NONE) {
            crate::flatten::prefetch(&p.entries, e as usize);
            crate::flatten::prefetch(&self.values, e as usize);
        }
    }
}
