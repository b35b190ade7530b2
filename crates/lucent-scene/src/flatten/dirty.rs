//! Dirty flags: what changed in the derived data since the GPU last consumed it.

/// Above this share of changed render nodes, a set switches to "all dirty": a full upload
/// is then cheaper than tracking and scattering individual indices.
pub const ALL_DIRTY_FRACTION: f64 = 0.30;

/// A set of dirty render-node indices with an all-dirty switch. Insertion is O(1) and
/// deduplicated; clearing costs only what was inserted.
#[derive(Debug, Clone, Default)]
pub struct DirtySet {
    all: bool,
    indices: Vec<u32>,
    marks: Vec<u64>,
    /// The render-node count the set refers to.
    len: usize,
}

impl DirtySet {
    /// True when every index must be treated as dirty.
    pub fn is_all(&self) -> bool {
        self.all
    }

    /// The dirty indices in insertion order (empty when [`is_all`](Self::is_all)).
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Dirty indices in ascending order.
    pub fn sorted_indices(&self) -> Vec<u32> {
        let mut v = self.indices.clone();
        v.sort_unstable();
        v
    }

    pub fn is_empty(&self) -> bool {
        !self.all && self.indices.is_empty()
    }

    pub fn contains(&self, index: u32) -> bool {
        self.all
            || self
                .marks
                .get(index as usize / 64)
                .is_some_and(|w| w >> (index % 64) & 1 == 1)
    }

    /// Number of dirty indices (`len` when all are dirty).
    pub fn count(&self) -> usize {
        if self.all {
            self.len
        } else {
            self.indices.len()
        }
    }

    /// Marks everything dirty for a render-node array of `len` entries.
    pub fn set_all(&mut self, len: usize) {
        self.clear();
        self.all = true;
        self.len = len;
    }

    /// Adopts a new render-node count; a change of count makes everything dirty.
    pub fn resize(&mut self, len: usize) {
        if len != self.len {
            self.set_all(len);
        }
    }

    /// The render-node array grew to `len` by appending: the new indices become dirty, the
    /// old ones keep their state (the all-dirty rule still applies).
    pub fn grow(&mut self, len: usize) {
        let old = self.len;
        if len <= old {
            return;
        }
        self.len = len;
        for i in old..len {
            self.insert(i as u32);
        }
    }

    /// The render-node array was cut to `len` (its last entries removed): their marks go.
    pub fn truncate(&mut self, len: usize) {
        if len >= self.len {
            return;
        }
        self.len = len;
        if self.all {
            return;
        }
        let marks = &mut self.marks;
        self.indices.retain(|&i| {
            let keep = (i as usize) < len;
            if !keep {
                marks[i as usize / 64] &= !(1u64 << (i % 64));
            }
            keep
        });
    }

    pub fn insert(&mut self, index: u32) {
        if self.all {
            return;
        }
        let word = index as usize / 64;
        if self.marks.len() <= word {
            self.marks.resize(self.len.div_ceil(64).max(word + 1), 0);
        }
        let bit = 1u64 << (index % 64);
        if self.marks[word] & bit == 0 {
            self.marks[word] |= bit;
            self.indices.push(index);
            if self.indices.len() as f64 > ALL_DIRTY_FRACTION * self.len as f64 {
                let len = self.len;
                self.set_all(len);
            }
        }
    }

    /// Empties the set, keeping the render-node count.
    pub fn clear(&mut self) {
        if self.indices.len() * 8 < self.marks.len() {
            for &i in &self.indices {
                self.marks[i as usize / 64] = 0;
            }
        } else {
            self.marks.iter_mut().for_each(|w| *w = 0);
        }
        self.indices.clear();
        self.all = false;
    }
}

/// Everything the GPU sync needs to know, accumulated over edits until it is taken.
#[derive(Debug, Clone, Default)]
pub struct DirtyFlags {
    /// Render nodes whose SSBO entry changed (world matrix, material, primitive, visibility).
    pub ssbo: DirtySet,
    /// Render nodes whose TLAS instance changed (transform, BLAS, visibility, instance flags).
    pub tlas: DirtySet,
    /// Material definitions changed; `changed_materials` lists which (all when the count changed).
    pub materials: bool,
    pub changed_materials: Vec<u32>,
    /// Lights (definitions or placements) changed.
    pub lights: bool,
    /// The render-primitive list changed in count, order or content: BLAS must be rebuilt.
    pub primitives: bool,
    /// Deformations (indices into `Scene::deformations`) whose joint matrices or morph
    /// weights changed: their vertices must be deformed again.
    pub deformed: DirtySet,
    /// The deformation list itself changed (count, primitives, skins or render nodes).
    pub deformations: bool,
}

impl DirtyFlags {
    pub fn is_clean(&self) -> bool {
        self.ssbo.is_empty()
            && self.tlas.is_empty()
            && !self.materials
            && !self.lights
            && !self.primitives
            && self.deformed.is_empty()
            && !self.deformations
    }

    /// Clears every flag, keeping the render-node count the sets refer to.
    pub fn clear(&mut self) {
        self.ssbo.clear();
        self.tlas.clear();
        self.materials = false;
        self.changed_materials.clear();
        self.lights = false;
        self.primitives = false;
        self.deformed.clear();
        self.deformations = false;
    }

    pub(crate) fn mark_material(&mut self, m: u32) {
        self.materials = true;
        if !self.changed_materials.contains(&m) {
            self.changed_materials.push(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_dedups_and_switches_to_all_past_the_threshold() {
        let mut s = DirtySet::default();
        s.resize(10);
        assert!(s.is_all(), "a new count makes everything dirty");
        s.clear();
        assert!(s.is_empty());
        s.insert(3);
        s.insert(3);
        s.insert(7);
        assert_eq!(s.sorted_indices(), vec![3, 7]);
        assert!(s.contains(7) && !s.contains(2));
        s.insert(1); // 3 of 10 = 30%: not above the threshold
        assert!(!s.is_all());
        s.insert(2); // 40%
        assert!(s.is_all());
        assert_eq!(s.count(), 10);
        s.clear();
        assert!(s.is_empty() && !s.contains(3));
    }
}
