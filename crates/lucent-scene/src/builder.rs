//! Building models in memory: the demo scene, synthetic benchmark scenes and tests.

use crate::doc;
use serde_json::json;

use crate::flatten::Trs;
use crate::model::Model;

/// Accessors of one primitive's geometry, ready to be used by meshes.
#[derive(Debug, Clone, Copy)]
pub struct GeometryAccessors {
    pub position: u32,
    pub normal: Option<u32>,
    pub uv: Option<u32>,
    pub indices: Option<u32>,
}

/// Appends geometry, materials, meshes and nodes to a document with one binary buffer.
#[derive(Debug, Default)]
pub struct ModelBuilder {
    doc: doc::Root,
    bin: Vec<u8>,
}

fn from_json<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> T {
    serde_json::from_value(v).expect("the builder writes valid glTF JSON")
}

/// A node with only a name: no mesh, no transform, no children.
pub fn empty_node(name: Option<String>) -> doc::Node {
    doc::Node::named(name)
}

impl ModelBuilder {
    pub fn new() -> Self {
        let mut doc: doc::Root =
            from_json(json!({ "asset": { "version": "2.0", "generator": "Lucent" } }));
        doc.buffers.push(from_json(json!({ "byteLength": 0 })));
        ModelBuilder {
            doc,
            bin: Vec::new(),
        }
    }

    pub fn doc_mut(&mut self) -> &mut doc::Root {
        &mut self.doc
    }

    fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> u32 {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.doc.buffer_views.push(from_json(view));
        (self.doc.buffer_views.len() - 1) as u32
    }

    fn push_float_accessor<const N: usize>(&mut self, data: &[[f32; N]], with_bounds: bool) -> u32 {
        self.push_floats(data, with_bounds, Some(34962))
    }

    fn push_floats<const N: usize>(
        &mut self,
        data: &[[f32; N]],
        with_bounds: bool,
        target: Option<u32>,
    ) -> u32 {
        let view = self.push_view(bytemuck::cast_slice(data.as_flattened()), target);
        let kind = match N {
            2 => "VEC2",
            3 => "VEC3",
            4 => "VEC4",
            _ => "SCALAR",
        };
        let mut acc =
            json!({ "bufferView": view, "componentType": 5126, "count": data.len(), "type": kind });
        if with_bounds && !data.is_empty() {
            let mut min = [f32::INFINITY; N];
            let mut max = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    min[k] = min[k].min(v[k]);
                    max[k] = max[k].max(v[k]);
                }
            }
            acc["min"] = json!(min.to_vec());
            acc["max"] = json!(max.to_vec());
        }
        self.doc.accessors.push(from_json(acc));
        (self.doc.accessors.len() - 1) as u32
    }

    /// Adds vertex data (and optional u32 indices) and returns its accessors.
    pub fn add_geometry(
        &mut self,
        positions: &[[f32; 3]],
        normals: Option<&[[f32; 3]]>,
        uvs: Option<&[[f32; 2]]>,
        indices: Option<&[u32]>,
    ) -> GeometryAccessors {
        let position = self.push_float_accessor(positions, true);
        let normal = normals.map(|n| self.push_float_accessor(n, false));
        let uv = uvs.map(|u| self.push_float_accessor(u, false));
        let indices = indices.map(|idx| {
            let view = self.push_view(bytemuck::cast_slice(idx), Some(34963));
            self.doc.accessors.push(from_json(json!({
                "bufferView": view, "componentType": 5125, "count": idx.len(), "type": "SCALAR"
            })));
            (self.doc.accessors.len() - 1) as u32
        });
        GeometryAccessors {
            position,
            normal,
            uv,
            indices,
        }
    }

    /// Adds an animation sampler's keyframes (input times with bounds, output values; no
    /// buffer-view target, as animation data is written) and returns the sampler.
    pub fn add_sampler<const N: usize>(
        &mut self,
        times: &[f32],
        values: &[[f32; N]],
        interpolation: &str,
    ) -> doc::AnimationSampler {
        let times: Vec<[f32; 1]> = times.iter().map(|&t| [t]).collect();
        let input = self.push_floats(&times, true, None);
        let output = self.push_floats(values, false, None);
        from_json(json!({ "input": input, "output": output, "interpolation": interpolation }))
    }

    pub fn add_mesh_geometry(&mut self, mesh: &crate::builder::MeshData) -> GeometryAccessors {
        self.add_geometry(
            &mesh.positions,
            Some(&mesh.normals),
            Some(&mesh.uvs),
            Some(&mesh.indices),
        )
    }

    pub fn add_material(
        &mut self,
        name: &str,
        base_color: [f32; 4],
        metallic: f32,
        roughness: f32,
    ) -> u32 {
        self.doc.materials.push(from_json(json!({
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorFactor": base_color, "metallicFactor": metallic, "roughnessFactor": roughness
            }
        })));
        (self.doc.materials.len() - 1) as u32
    }

    /// Adds a mesh whose primitives are (geometry, material).
    pub fn add_mesh(&mut self, name: &str, primitives: &[(GeometryAccessors, Option<u32>)]) -> u32 {
        let prims: Vec<serde_json::Value> = primitives
            .iter()
            .map(|(g, material)| {
                let mut attributes = json!({ "POSITION": g.position });
                if let Some(n) = g.normal {
                    attributes["NORMAL"] = json!(n);
                }
                if let Some(u) = g.uv {
                    attributes["TEXCOORD_0"] = json!(u);
                }
                let mut p = json!({ "attributes": attributes });
                if let Some(i) = g.indices {
                    p["indices"] = json!(i);
                }
                if let Some(m) = material {
                    p["material"] = json!(m);
                }
                p
            })
            .collect();
        self.doc
            .meshes
            .push(from_json(json!({ "name": name, "primitives": prims })));
        (self.doc.meshes.len() - 1) as u32
    }

    /// Adds a node with an optional mesh and a TRS (identity TRS is left implicit).
    pub fn add_node(&mut self, name: &str, mesh: Option<u32>, trs: Trs) -> u32 {
        let mut node = empty_node(Some(name.to_owned()));
        node.mesh = mesh.map(doc::Index::new);
        let d = Trs::default();
        if trs.translation != d.translation {
            node.translation = Some(doc::number::f64s(trs.translation));
        }
        if trs.rotation != d.rotation {
            node.rotation = Some(doc::number::f64s(trs.rotation));
        }
        if trs.scale != d.scale {
            node.scale = Some(doc::number::f64s(trs.scale));
        }
        self.doc.nodes.push(node);
        (self.doc.nodes.len() - 1) as u32
    }

    pub fn add_child(&mut self, parent: u32, child: u32) {
        self.doc.nodes[parent as usize]
            .children
            .push(doc::Index::new(child));
    }

    pub fn add_scene(&mut self, name: &str, roots: &[u32]) -> u32 {
        self.doc
            .scenes
            .push(from_json(json!({ "name": name, "nodes": roots })));
        if self.doc.scene.is_none() {
            self.doc.scene = Some(doc::Index::new(0));
        }
        (self.doc.scenes.len() - 1) as u32
    }

    pub fn build(mut self) -> Model {
        self.doc.buffers[0].byte_length = self.bin.len() as u64;
        Model::from_parts(self.doc, vec![self.bin])
    }
}

/// Indexed triangle geometry with normals and UVs.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
}

impl MeshData {
    /// An axis-aligned box centred on the origin with the given half extents.
    pub fn cuboid(half: [f32; 3]) -> MeshData {
        let mut m = MeshData::default();
        // (normal, u axis, v axis) of each face
        let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
            ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
            ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ];
        for (n, u, v) in faces {
            let base = m.positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = [0, 1, 2].map(|k| (n[k] + su * u[k] + sv * v[k]) * half[k]);
                m.positions.push(p);
                m.normals.push(n);
                m.uvs.push([(su + 1.0) * 0.5, 1.0 - (sv + 1.0) * 0.5]);
            }
            m.indices
                .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        m
    }

    /// A closed cylinder along the X axis (a wheel), radius `r`, half width `hw`.
    pub fn cylinder_x(r: f32, hw: f32, segments: u32) -> MeshData {
        let mut m = MeshData::default();
        let seg = segments.max(3);
        // Side.
        for i in 0..=seg {
            let a = i as f32 / seg as f32 * std::f32::consts::TAU;
            let (s, c) = a.sin_cos();
            for x in [-hw, hw] {
                m.positions.push([x, c * r, s * r]);
                m.normals.push([0.0, c, s]);
                m.uvs
                    .push([i as f32 / seg as f32, if x < 0.0 { 0.0 } else { 1.0 }]);
            }
        }
        for i in 0..seg {
            let b = i * 2;
            m.indices.extend([b, b + 2, b + 1, b + 1, b + 2, b + 3]);
        }
        // Caps.
        for (x, nx) in [(-hw, -1.0f32), (hw, 1.0)] {
            let centre = m.positions.len() as u32;
            m.positions.push([x, 0.0, 0.0]);
            m.normals.push([nx, 0.0, 0.0]);
            m.uvs.push([0.5, 0.5]);
            for i in 0..seg {
                let a = i as f32 / seg as f32 * std::f32::consts::TAU;
                let (s, c) = a.sin_cos();
                m.positions.push([x, c * r, s * r]);
                m.normals.push([nx, 0.0, 0.0]);
                m.uvs.push([0.5 + 0.5 * c, 0.5 + 0.5 * s]);
            }
            for i in 0..seg {
                let a = centre + 1 + i;
                let b = centre + 1 + (i + 1) % seg;
                if nx > 0.0 {
                    m.indices.extend([centre, a, b]);
                } else {
                    m.indices.extend([centre, b, a]);
                }
            }
        }
        m
    }

    /// A square in the XZ plane facing +Y.
    pub fn plane(half: f32) -> MeshData {
        MeshData {
            positions: vec![
                [-half, 0.0, half],
                [half, 0.0, half],
                [half, 0.0, -half],
                [-half, 0.0, -half],
            ],
            normals: vec![[0.0, 1.0, 0.0]; 4],
            uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }
}
