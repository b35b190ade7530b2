//! The std430 layout of the Rust mirrors equals the GLSL structs' as the SPIR-V says.

use std::mem::{offset_of, size_of};

use lucent_render::{
    GltfLight, GltfMaterial, GltfRenderNode, GltfRenderPrimitive, GltfSceneTable, GltfTextureInfo,
};
use spirq::prelude::*;
use spirq::ty::StructType;

fn probe() -> Vec<Variable> {
    let words = lucent_vk::spirv_words(include_bytes!(concat!(
        env!("OUT_DIR"),
        "/layout_probe.comp.spv"
    )))
    .expect("SPIR-V");
    let eps = ReflectConfig::new()
        .spv(words)
        .ref_all_rscs(true)
        .reflect()
        .expect("reflect");
    assert_eq!(eps.len(), 1);
    eps[0].vars.clone()
}

/// The struct of binding `b`'s block: (block member 0 type, its array stride if any).
fn block(vars: &[Variable], b: u32) -> (Type, Option<usize>) {
    let ty = vars
        .iter()
        .find_map(|v| match v {
            Variable::Descriptor { desc_bind, ty, .. } if desc_bind.bind() == b => Some(ty.clone()),
            _ => None,
        })
        .unwrap_or_else(|| panic!("binding {b} not reflected"));
    let Type::Struct(s) = ty else {
        panic!("binding {b} is not a block")
    };
    match &s.members[0].ty {
        Type::Array(a) => ((*a.element_ty).clone(), a.stride),
        other => (other.clone(), None),
    }
}

fn as_struct(t: &Type) -> &StructType {
    match t {
        Type::Struct(s) => s,
        other => panic!("expected a struct, got {other:?}"),
    }
}

fn offset(s: &StructType, name: &str) -> usize {
    s.members
        .iter()
        .find(|m| m.name.as_deref() == Some(name))
        .and_then(|m| m.offset)
        .unwrap_or_else(|| panic!("member {name} missing in {:?}", s.name))
}

fn member<'a>(s: &'a StructType, name: &str) -> &'a Type {
    &s.members
        .iter()
        .find(|m| m.name.as_deref() == Some(name))
        .expect("member")
        .ty
}

#[test]
fn render_node_layout_matches_spirv() {
    let vars = probe();
    let (ty, stride) = block(&vars, 0);
    let s = as_struct(&ty);
    assert_eq!(
        stride,
        Some(size_of::<GltfRenderNode>()),
        "array stride of renderNodes[]"
    );
    assert_eq!(
        offset(s, "objectToWorld"),
        offset_of!(GltfRenderNode, object_to_world)
    );
    assert_eq!(
        offset(s, "worldToObject"),
        offset_of!(GltfRenderNode, world_to_object)
    );
    assert_eq!(
        offset(s, "materialID"),
        offset_of!(GltfRenderNode, material_id)
    );
    assert_eq!(
        offset(s, "renderPrimID"),
        offset_of!(GltfRenderNode, render_prim_id)
    );
    assert_eq!(s.members.len(), 4);
}

#[test]
fn material_layout_matches_spirv() {
    let vars = probe();
    let (ty, stride) = block(&vars, 1);
    let s = as_struct(&ty);
    assert_eq!(stride, Some(size_of::<GltfMaterial>()));
    let fields = [
        (
            "baseColorFactor",
            offset_of!(GltfMaterial, base_color_factor),
        ),
        ("emissiveFactor", offset_of!(GltfMaterial, emissive_factor)),
        (
            "emissiveStrength",
            offset_of!(GltfMaterial, emissive_strength),
        ),
        ("metallicFactor", offset_of!(GltfMaterial, metallic_factor)),
        (
            "roughnessFactor",
            offset_of!(GltfMaterial, roughness_factor),
        ),
        ("normalScale", offset_of!(GltfMaterial, normal_scale)),
        (
            "occlusionStrength",
            offset_of!(GltfMaterial, occlusion_strength),
        ),
        ("alphaCutoff", offset_of!(GltfMaterial, alpha_cutoff)),
        ("alphaMode", offset_of!(GltfMaterial, alpha_mode)),
        ("doubleSided", offset_of!(GltfMaterial, double_sided)),
        ("flags", offset_of!(GltfMaterial, flags)),
        (
            "baseColorTexture",
            offset_of!(GltfMaterial, base_color_texture),
        ),
        (
            "metallicRoughnessTexture",
            offset_of!(GltfMaterial, metallic_roughness_texture),
        ),
        ("normalTexture", offset_of!(GltfMaterial, normal_texture)),
        (
            "occlusionTexture",
            offset_of!(GltfMaterial, occlusion_texture),
        ),
        (
            "emissiveTexture",
            offset_of!(GltfMaterial, emissive_texture),
        ),
        ("ior", offset_of!(GltfMaterial, ior)),
        ("specularFactor", offset_of!(GltfMaterial, specular_factor)),
        (
            "transmissionFactor",
            offset_of!(GltfMaterial, transmission_factor),
        ),
        (
            "clearcoatFactor",
            offset_of!(GltfMaterial, clearcoat_factor),
        ),
        (
            "specularColorFactor",
            offset_of!(GltfMaterial, specular_color_factor),
        ),
        (
            "clearcoatRoughnessFactor",
            offset_of!(GltfMaterial, clearcoat_roughness_factor),
        ),
        (
            "sheenColorFactor",
            offset_of!(GltfMaterial, sheen_color_factor),
        ),
        (
            "sheenRoughnessFactor",
            offset_of!(GltfMaterial, sheen_roughness_factor),
        ),
        (
            "clearcoatNormalScale",
            offset_of!(GltfMaterial, clearcoat_normal_scale),
        ),
        (
            "iridescenceFactor",
            offset_of!(GltfMaterial, iridescence_factor),
        ),
        ("iridescenceIor", offset_of!(GltfMaterial, iridescence_ior)),
        (
            "iridescenceThicknessMin",
            offset_of!(GltfMaterial, iridescence_thickness_min),
        ),
        (
            "iridescenceThicknessMax",
            offset_of!(GltfMaterial, iridescence_thickness_max),
        ),
        (
            "specularTexture",
            offset_of!(GltfMaterial, specular_texture),
        ),
        (
            "specularColorTexture",
            offset_of!(GltfMaterial, specular_color_texture),
        ),
        (
            "transmissionTexture",
            offset_of!(GltfMaterial, transmission_texture),
        ),
        (
            "clearcoatTexture",
            offset_of!(GltfMaterial, clearcoat_texture),
        ),
        (
            "clearcoatRoughnessTexture",
            offset_of!(GltfMaterial, clearcoat_roughness_texture),
        ),
        (
            "clearcoatNormalTexture",
            offset_of!(GltfMaterial, clearcoat_normal_texture),
        ),
        (
            "sheenColorTexture",
            offset_of!(GltfMaterial, sheen_color_texture),
        ),
        (
            "sheenRoughnessTexture",
            offset_of!(GltfMaterial, sheen_roughness_texture),
        ),
        (
            "iridescenceTexture",
            offset_of!(GltfMaterial, iridescence_texture),
        ),
        (
            "iridescenceThicknessTexture",
            offset_of!(GltfMaterial, iridescence_thickness_texture),
        ),
        ("dispersion", offset_of!(GltfMaterial, dispersion)),
        (
            "thicknessTexture",
            offset_of!(GltfMaterial, thickness_texture),
        ),
        (
            "diffuseTransmissionColorFactor",
            offset_of!(GltfMaterial, diffuse_transmission_color_factor),
        ),
        (
            "diffuseTransmissionFactor",
            offset_of!(GltfMaterial, diffuse_transmission_factor),
        ),
        (
            "diffuseTransmissionTexture",
            offset_of!(GltfMaterial, diffuse_transmission_texture),
        ),
        (
            "diffuseTransmissionColorTexture",
            offset_of!(GltfMaterial, diffuse_transmission_color_texture),
        ),
    ];
    for (name, want) in fields {
        assert_eq!(offset(s, name), want, "GltfMaterial.{name}");
    }
    let t = as_struct(member(s, "baseColorTexture"));
    for (name, want) in [
        ("index", offset_of!(GltfTextureInfo, index)),
        ("texCoord", offset_of!(GltfTextureInfo, tex_coord)),
        ("rotation", offset_of!(GltfTextureInfo, rotation)),
        ("offset", offset_of!(GltfTextureInfo, offset)),
        ("scale", offset_of!(GltfTextureInfo, scale)),
    ] {
        assert_eq!(offset(t, name), want, "GltfTextureInfo.{name}");
    }
}

#[test]
fn light_primitive_and_table_layouts_match_spirv() {
    let vars = probe();
    let (ty, stride) = block(&vars, 2);
    let s = as_struct(&ty);
    assert_eq!(stride, Some(size_of::<GltfLight>()));
    for (name, want) in [
        ("position", offset_of!(GltfLight, position)),
        ("intensity", offset_of!(GltfLight, intensity)),
        ("direction", offset_of!(GltfLight, direction)),
        ("range", offset_of!(GltfLight, range)),
        ("color", offset_of!(GltfLight, color)),
        ("type", offset_of!(GltfLight, light_type)),
        ("innerConeAngle", offset_of!(GltfLight, inner_cone_angle)),
        ("outerConeAngle", offset_of!(GltfLight, outer_cone_angle)),
        ("visible", offset_of!(GltfLight, visible)),
    ] {
        assert_eq!(offset(s, name), want, "GltfLight.{name}");
    }

    let (ty, stride) = block(&vars, 3);
    let s = as_struct(&ty);
    assert_eq!(stride, Some(size_of::<GltfRenderPrimitive>()));
    for (name, want) in [
        ("positions", offset_of!(GltfRenderPrimitive, positions)),
        ("normals", offset_of!(GltfRenderPrimitive, normals)),
        ("tangents", offset_of!(GltfRenderPrimitive, tangents)),
        ("uv0", offset_of!(GltfRenderPrimitive, uv0)),
        ("uv1", offset_of!(GltfRenderPrimitive, uv1)),
        ("colors", offset_of!(GltfRenderPrimitive, colors)),
        ("indices", offset_of!(GltfRenderPrimitive, indices)),
        ("vertexCount", offset_of!(GltfRenderPrimitive, vertex_count)),
        ("indexCount", offset_of!(GltfRenderPrimitive, index_count)),
        ("topology", offset_of!(GltfRenderPrimitive, topology)),
        ("flags", offset_of!(GltfRenderPrimitive, flags)),
    ] {
        assert_eq!(offset(s, name), want, "GltfRenderPrimitive.{name}");
    }

    let (ty, stride) = block(&vars, 4);
    assert_eq!(stride, None);
    let s = as_struct(&ty);
    for (name, want) in [
        ("renderNodes", offset_of!(GltfSceneTable, render_nodes)),
        ("materials", offset_of!(GltfSceneTable, materials)),
        ("lights", offset_of!(GltfSceneTable, lights)),
        ("primitives", offset_of!(GltfSceneTable, primitives)),
        (
            "renderNodeCount",
            offset_of!(GltfSceneTable, render_node_count),
        ),
        ("materialCount", offset_of!(GltfSceneTable, material_count)),
        ("lightCount", offset_of!(GltfSceneTable, light_count)),
        (
            "primitiveCount",
            offset_of!(GltfSceneTable, primitive_count),
        ),
    ] {
        assert_eq!(offset(s, name), want, "GltfSceneTable.{name}");
    }
    assert_eq!(ty.nbyte(), Some(size_of::<GltfSceneTable>()));
}
