//! Property tests on random hierarchies: flattened world matrices match a naive recursive
//! reference, and the incremental transform path lands on exactly the state of a full
//! flattening, with dirty sets that are exactly the changed render nodes.

use glam::{Affine3A, Mat4, Quat, Vec3};
use lucent_scene::builder::{empty_node, MeshData, ModelBuilder};
use lucent_scene::doc::number::f64s;
use lucent_scene::flatten::local_affine;
use lucent_scene::{doc, Model, RenderNode, Scene, Trs};
use proptest::prelude::*;
use serde_json::json as js;

#[derive(Debug, Clone)]
struct NodeSpec {
    /// Parent among earlier nodes (in generation order), or none for a root.
    parent: Option<usize>,
    mesh: Option<usize>,
    matrix: bool,
    t: [f32; 3],
    r: [f32; 4],
    s: f32,
    instanced: bool,
}

#[derive(Debug, Clone)]
struct HierarchySpec {
    nodes: Vec<NodeSpec>,
    /// Roots left out of the scene (their subtrees are outside it).
    excluded_roots: Vec<bool>,
    /// A permutation of node indices, so that the file order is not the traversal order.
    order: Vec<usize>,
}

fn node_spec(index: usize) -> impl Strategy<Value = NodeSpec> {
    (
        proptest::option::weighted(0.85, 0..index.max(1)),
        proptest::option::weighted(0.6, 0..3usize),
        proptest::bool::weighted(0.15),
        proptest::array::uniform3(-4.0f32..4.0),
        proptest::array::uniform4(-1.0f32..1.0),
        0.5f32..2.0,
        proptest::bool::weighted(0.1),
    )
        .prop_map(move |(parent, mesh, matrix, t, r, s, instanced)| NodeSpec {
            parent: if index == 0 { None } else { parent },
            mesh,
            matrix,
            t,
            r,
            s,
            instanced,
        })
}

fn hierarchy() -> impl Strategy<Value = HierarchySpec> {
    (1usize..40).prop_flat_map(|n| {
        let nodes: Vec<_> = (0..n).map(node_spec).collect();
        (
            nodes,
            proptest::collection::vec(proptest::bool::weighted(0.2), n),
            Just((0..n).collect::<Vec<_>>()).prop_shuffle(),
        )
            .prop_map(|(nodes, excluded_roots, order)| HierarchySpec {
                nodes,
                excluded_roots,
                order,
            })
    })
}

fn quat(r: [f32; 4]) -> [f32; 4] {
    let q = Quat::from_array(r);
    if q.length_squared() < 1e-4 {
        [0.0, 0.0, 0.0, 1.0]
    } else {
        q.normalize().to_array()
    }
}

fn build(spec: &HierarchySpec) -> Model {
    let mut b = ModelBuilder::new();
    let geos = [
        b.add_mesh_geometry(&MeshData::cuboid([0.5; 3])),
        b.add_mesh_geometry(&MeshData::plane(1.0)),
        b.add_mesh_geometry(&MeshData::cylinder_x(0.5, 0.2, 6)),
    ];
    let mat = b.add_material("M", [1.0; 4], 0.0, 1.0);
    b.add_mesh("One", &[(geos[0], Some(mat))]);
    b.add_mesh("Two", &[(geos[1], None), (geos[2], Some(mat))]);
    b.add_mesh("Shared", &[(geos[0], None)]);
    // Two instance translations for instanced nodes.
    let inst: [f32; 6] = [0.0, 1.0, 0.0, 2.0, 0.0, -1.0];
    let mut model_doc_nodes = Vec::new();
    let n = spec.nodes.len();
    // file index of generated node i
    let file_index = |i: usize| spec.order[i];
    for _ in 0..n {
        model_doc_nodes.push(empty_node(None));
    }
    let mut roots = Vec::new();
    for (i, ns) in spec.nodes.iter().enumerate() {
        let node = &mut model_doc_nodes[file_index(i)];
        node.mesh = ns.mesh.map(|m| doc::Index::new(m as u32));
        if ns.matrix {
            let m = Mat4::from_scale_rotation_translation(
                Vec3::splat(ns.s),
                Quat::from_array(quat(ns.r)),
                Vec3::from(ns.t),
            );
            node.matrix = Some(Box::new(f64s(m.to_cols_array())));
        } else {
            node.translation = Some(f64s(ns.t));
            node.rotation = Some(f64s(quat(ns.r)));
            node.scale = Some(f64s([ns.s; 3]));
        }
        match ns.parent {
            Some(p) => model_doc_nodes[file_index(p)]
                .children
                .push(doc::Index::new(file_index(i) as u32)),
            None if !spec.excluded_roots[i] => roots.push(file_index(i) as u32),
            None => {}
        }
    }
    let doc = b.doc_mut();
    doc.nodes = model_doc_nodes;
    let mut model = b.build();
    let offset = model.buffers[0].len();
    model.buffers[0].extend(bytemuck::cast_slice::<f32, u8>(&inst));
    model.doc.buffers[0].byte_length = model.buffers[0].len() as u64;
    model.doc.buffer_views.push(
        serde_json::from_value(js!({"buffer": 0, "byteOffset": offset, "byteLength": 24})).unwrap(),
    );
    model.doc.accessors.push(
        serde_json::from_value(js!({"bufferView": model.doc.buffer_views.len() - 1, "componentType": 5126, "count": 2, "type": "VEC3"}))
            .unwrap(),
    );
    let acc = model.doc.accessors.len() - 1;
    for (i, ns) in spec.nodes.iter().enumerate() {
        if ns.instanced && ns.mesh.is_some() {
            model.doc.nodes[file_index(i)].extensions = Some(
                serde_json::from_value(
                    js!({"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": acc}}}),
                )
                .unwrap(),
            );
        }
    }
    model
        .doc
        .scenes
        .push(serde_json::from_value(js!({"nodes": roots})).unwrap());
    model.doc.scene = Some(doc::Index::new(0));
    model
}

/// The naive reference: recursive world matrices from the scene roots.
fn reference_worlds(model: &Model) -> Vec<Option<Affine3A>> {
    fn visit(doc: &doc::Root, n: usize, parent: Affine3A, out: &mut Vec<Option<Affine3A>>) {
        let w = parent * local_affine(&doc.nodes[n]);
        out[n] = Some(w);
        for c in doc.nodes[n].children.iter() {
            visit(doc, c.value(), w, out);
        }
    }
    let doc = &model.doc;
    let mut out = vec![None; doc.nodes.len()];
    for r in &doc.scenes[0].nodes {
        visit(doc, r.value(), Affine3A::IDENTITY, &mut out);
    }
    out
}

fn close(a: &Affine3A, b: &Affine3A) -> bool {
    Mat4::from(*a).abs_diff_eq(
        Mat4::from(*b),
        1e-3 * (1.0
            + Mat4::from(*b)
                .to_cols_array()
                .iter()
                .fold(0.0f32, |m, v| m.max(v.abs()))),
    )
}

fn bytes(v: &[RenderNode]) -> &[u8] {
    bytemuck::cast_slice(v)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn world_matrices_match_the_recursive_reference(spec in hierarchy()) {
        let model = build(&spec);
        let reference = reference_worlds(&model);
        let scene = Scene::new(model).unwrap();
        let doc = &scene.model().doc;
        let mut expected_count = 0;
        for (n, w) in reference.iter().enumerate() {
            if let (Some(_), Some(m)) = (w, doc.nodes[n].mesh) {
                let inst = if doc.nodes[n].extensions.is_some() { 2 } else { 1 };
                expected_count += doc.meshes[m.value()].primitives.len() * inst;
            }
            prop_assert_eq!(w.is_some(), scene.node_world(n).is_some());
        }
        prop_assert_eq!(scene.render_nodes().len(), expected_count);
        for rn in scene.render_nodes() {
            let base = reference[rn.node as usize].expect("render nodes come from scene nodes");
            let inst = if doc.nodes[rn.node as usize].extensions.is_some() {
                Affine3A::from_translation(if rn.instance == 0 { Vec3::new(0.0, 1.0, 0.0) } else { Vec3::new(2.0, 0.0, -1.0) })
            } else {
                Affine3A::IDENTITY
            };
            prop_assert!(close(&rn.world.to_affine3a(), &(base * inst)), "node {} world differs", rn.node);
        }
    }

    #[test]
    fn incremental_transform_edits_equal_a_full_flattening(
        spec in hierarchy(),
        edits in proptest::collection::vec((0usize..1000, proptest::array::uniform3(-3.0f32..3.0), proptest::bool::ANY), 1..8),
    ) {
        let mut scene = Scene::new(build(&spec)).unwrap();
        scene.take_dirty();
        let before = scene.render_nodes().to_vec();
        let node_count = scene.model().doc.nodes.len();
        for (pick, t, hide) in &edits {
            let node = pick % node_count;
            scene.set_node_trs(node, Trs { translation: *t, ..Trs::default() }).unwrap();
            if *hide {
                scene.set_node_visible(node, pick % 2 == 0).unwrap();
            }
        }
        scene.update_world_matrices();
        let fresh = Scene::new(scene.model().clone()).unwrap();
        prop_assert_eq!(bytes(scene.render_nodes()), bytes(fresh.render_nodes()), "incremental state equals a full parse");

        let changed: Vec<u32> = (0..before.len() as u32)
            .filter(|&i| bytemuck::bytes_of(&before[i as usize]) != bytemuck::bytes_of(&scene.render_nodes()[i as usize]))
            .collect();
        let dirty = scene.dirty();
        if dirty.ssbo.is_all() {
            prop_assert!(changed.len() as f64 > lucent_scene::ALL_DIRTY_FRACTION * before.len() as f64);
        } else {
            prop_assert_eq!(dirty.ssbo.sorted_indices(), changed.clone(), "SSBO dirty set is exactly the changed indices");
            prop_assert_eq!(dirty.tlas.sorted_indices(), changed, "TLAS dirty set is exactly the changed indices");
        }

        // The same edits seen by a full parse_scene diff give the same sets.
        let mut reparsed = Scene::new(build(&spec)).unwrap();
        reparsed.take_dirty();
        *reparsed.model_mut() = scene.model().clone();
        reparsed.parse_scene().unwrap();
        prop_assert_eq!(bytes(reparsed.render_nodes()), bytes(scene.render_nodes()));
        prop_assert_eq!(reparsed.dirty().ssbo.is_all(), scene.dirty().ssbo.is_all());
        prop_assert_eq!(reparsed.dirty().ssbo.sorted_indices(), scene.dirty().ssbo.sorted_indices());
        prop_assert!(!reparsed.dirty().primitives, "transform edits never touch the primitives");
    }
}
