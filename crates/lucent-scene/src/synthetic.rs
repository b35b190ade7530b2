//! Synthetic scenes for benchmarks and tests: many nodes of mixed depth, shared meshes of
//! one to three primitives, about 60% of nodes with a mesh. Deterministic for a seed.

use crate::doc;

use crate::builder::{empty_node, MeshData, ModelBuilder};
use crate::model::Model;

/// A small deterministic generator (SplitMix64): reproducible scenes without a dependency.
#[derive(Debug, Clone)]
pub struct SplitMix(u64);

impl SplitMix {
    pub fn new(seed: u64) -> Self {
        SplitMix(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn unit_quat(&mut self) -> [f32; 4] {
        let q = glam::Quat::from_xyzw(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        );
        if q.length_squared() < 1e-6 {
            [0.0, 0.0, 0.0, 1.0]
        } else {
            q.normalize().to_array()
        }
    }
}

/// Parameters of [`synthetic_scene`].
#[derive(Debug, Clone)]
pub struct SyntheticParams {
    pub nodes: usize,
    pub meshes: usize,
    pub materials: usize,
    pub max_depth: usize,
    /// Share of nodes that carry a mesh.
    pub mesh_fraction: f32,
    pub seed: u64,
    /// Leaf nodes given translation and rotation channels (one animation, 32 samplers).
    pub animated_nodes: usize,
}

impl SyntheticParams {
    pub fn with_nodes(nodes: usize) -> Self {
        SyntheticParams {
            nodes,
            meshes: 64,
            materials: 16,
            max_depth: 12,
            mesh_fraction: 0.6,
            seed: 1,
            animated_nodes: 0,
        }
    }
}

/// Builds a synthetic scene. Nodes are numbered in depth-first order, as exporters write
/// them; depth wanders between 1 and `max_depth`; one node in ten uses a `matrix`.
pub fn synthetic_scene(p: &SyntheticParams) -> Model {
    let mut rng = SplitMix::new(p.seed);
    let mut b = ModelBuilder::new();
    let materials: Vec<u32> = (0..p.materials.max(1))
        .map(|i| {
            let c = [rng.unit(), rng.unit(), rng.unit(), 1.0];
            b.add_material(&format!("M{i}"), c, rng.unit(), rng.unit())
        })
        .collect();
    let shape = MeshData::cuboid([0.5, 0.5, 0.5]);
    let meshes: Vec<u32> = (0..p.meshes.max(1))
        .map(|i| {
            let prims: Vec<_> = (0..1 + rng.below(3))
                .map(|_| {
                    let g = b.add_mesh_geometry(&shape);
                    (
                        g,
                        Some(materials[rng.below(materials.len() as u64) as usize]),
                    )
                })
                .collect();
            b.add_mesh(&format!("Mesh{i}"), &prims)
        })
        .collect();

    let doc = b.doc_mut();
    doc.nodes.reserve(p.nodes);
    let mut roots = Vec::new();
    let mut path: Vec<u32> = Vec::with_capacity(p.max_depth);
    for i in 0..p.nodes as u32 {
        let depth = if path.len() < 2 {
            path.len()
        } else {
            rng.below(path.len().min(p.max_depth.saturating_sub(1)) as u64 + 1) as usize
        };
        path.truncate(depth);
        let mut node = empty_node(None);
        if rng.unit() < p.mesh_fraction {
            node.mesh = Some(doc::Index::new(
                meshes[rng.below(meshes.len() as u64) as usize],
            ));
        }
        if rng.below(10) == 0 {
            let m = glam::Mat4::from_scale_rotation_translation(
                glam::Vec3::splat(rng.range(0.5, 1.5)),
                glam::Quat::from_array(rng.unit_quat()),
                glam::Vec3::new(
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                ),
            );
            node.matrix = Some(Box::new(doc::number::f64s(m.to_cols_array())));
        } else {
            node.translation = Some(doc::number::f64s([
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
            ]));
            node.rotation = Some(doc::number::f64s(rng.unit_quat()));
            let s = doc::number::f64_of(rng.range(0.5, 1.5));
            node.scale = Some([s, s, s]);
        }
        doc.nodes.push(node);
        match path.last() {
            None => roots.push(i),
            Some(&parent) => doc.nodes[parent as usize].children.push(doc::Index::new(i)),
        }
        path.push(i);
    }
    b.add_scene("Synthetic", &roots);
    if p.animated_nodes > 0 {
        add_animation(&mut b, p.animated_nodes, &mut rng);
    }
    b.build()
}

/// Gives `count` leaf nodes with TRS (evenly spread over the node list) translation and
/// rotation channels, sharing 16 translation and 16 rotation samplers of 30 keys.
fn add_animation(b: &mut ModelBuilder, count: usize, rng: &mut SplitMix) {
    const SAMPLERS: usize = 16;
    const KEYS: usize = 30;
    let leaves: Vec<u32> = b
        .doc_mut()
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.children.is_empty() && n.matrix.is_none())
        .map(|(i, _)| i as u32)
        .collect();
    let times: Vec<f32> = (0..KEYS).map(|k| k as f32 / 10.0).collect();
    let mut samplers = Vec::new();
    for _ in 0..SAMPLERS {
        let t: Vec<[f32; 3]> = (0..KEYS)
            .map(|_| {
                [
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                ]
            })
            .collect();
        samplers.push(b.add_sampler(&times, &t, "LINEAR"));
        let r: Vec<[f32; 4]> = (0..KEYS).map(|_| rng.unit_quat()).collect();
        samplers.push(b.add_sampler(&times, &r, "LINEAR"));
    }
    let step = (leaves.len() as f64 / count.max(1) as f64).max(1.0);
    let mut channels = Vec::new();
    for k in 0..count.min(leaves.len()) {
        let node = leaves[(k as f64 * step) as usize];
        let s = 2 * (k % SAMPLERS);
        for (sampler, path) in [(s, "translation"), (s + 1, "rotation")] {
            channels.push(serde_json::json!({
                "sampler": sampler, "target": { "node": node, "path": path }
            }));
        }
    }
    let animation =
        serde_json::json!({ "name": "Synthetic", "channels": channels, "samplers": samplers });
    b.doc_mut()
        .animations
        .push(serde_json::from_value(animation).expect("valid animation JSON"));
}
