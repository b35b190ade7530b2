//! Generated tangents belong to a render primitive: geometry whose primitives need
//! tangents from different UV sets is registered once per set.

use glam::Vec3;
use lucent_scene::{LoadOptions, Scene};

/// One geometry drawn by two primitives whose normal textures read different UV sets
/// needs two sets of generated tangents: two render primitives. On a quad in the XY plane
/// with UV0 = (x, y) and UV1 = (y, x), MikkTSpace's tangent follows +U: +X for UV0, +Y for
/// UV1.
#[test]
fn shared_geometry_with_different_tangent_uv_sets_is_two_render_primitives() {
    use base64::Engine as _;
    let positions: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
    let normals = [[0f32, 0., 1.]; 4];
    let uv0: Vec<[f32; 2]> = positions.iter().map(|p| [p[0], p[1]]).collect();
    let uv1: Vec<[f32; 2]> = positions.iter().map(|p| [p[1], p[0]]).collect();
    let indices: [u32; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = Vec::new();
    for bytes in [
        bytemuck::cast_slice::<_, u8>(&positions),
        bytemuck::cast_slice(&normals),
        bytemuck::cast_slice(&uv0),
        bytemuck::cast_slice(&uv1),
        bytemuck::cast_slice(&indices),
    ] {
        bin.extend_from_slice(bytes);
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    let view = |offset: usize, len: usize| serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": len});
    let primitive = |material: u32| {
        serde_json::json!({"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TEXCOORD_1": 3},
                           "indices": 4, "material": material})
    };
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": uri, "byteLength": bin.len()}],
        "bufferViews": [view(0, 48), view(48, 48), view(96, 32), view(128, 32), view(160, 24)],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 4, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "textures": [{}],
        "materials": [
            {"normalTexture": {"index": 0, "texCoord": 0}},
            {"normalTexture": {"index": 0, "texCoord": 1}}
        ],
        "meshes": [{"primitives": [primitive(0)]}, {"primitives": [primitive(1)]}],
        "nodes": [{"mesh": 0}, {"mesh": 1}],
        "scenes": [{"nodes": [0, 1]}]
    });
    let bytes = serde_json::to_vec(&gltf).unwrap();
    let model =
        lucent_scene::load_from_slice(&bytes, std::path::Path::new("."), &LoadOptions::default())
            .unwrap();
    let scene = Scene::new(model).unwrap();
    assert_eq!(scene.render_primitives().len(), 2);
    let rp = |node: u32| {
        scene
            .render_nodes()
            .iter()
            .find(|r| r.node == node)
            .unwrap()
            .render_prim
    };
    assert_ne!(rp(0), rp(1));
    for (node, axis) in [(0, Vec3::X), (1, Vec3::Y)] {
        let g = scene.primitive_geometry(rp(node)).unwrap();
        assert!(g.generated_tangents);
        for t in &g.tangents {
            let t = Vec3::new(t[0], t[1], t[2]);
            assert!(
                (t - axis).length() < 1e-4,
                "node {node}: tangent {t:?}, expected {axis:?}"
            );
        }
    }
}
