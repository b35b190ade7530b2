// Reading a glTF material at a surface point into the material model's LucentLayers: the
// extension factors times their textures. Shared by both renderers.
//
// Include after material_model.glsl, shading_normal.glsl and a definition of
//   vec4 lucent_material_texture(GltfTextureInfo t)   // the renderer's texture read
// which returns vec4(1.0) when t.index < 0.
#ifndef LUCENT_MATERIAL_LAYERS_GLSL
#define LUCENT_MATERIAL_LAYERS_GLSL

// The layers of material `m` at a point whose core values (base colour with vertex colour,
// metallic, roughness) the renderer has read already. `coatNormal` is the coat's shading
// normal (see lucent_coat_normal).
LucentLayers lucent_material_layers(GltfMaterial m, vec3 baseColor, float metallic,
                                    float roughness, vec3 coatNormal) {
    LucentLayers l;
    l.baseColor = baseColor;
    l.metallic = clamp(metallic, 0.0, 1.0);
    l.roughness = clamp(roughness, 0.0, 1.0);
    l.transmission = clamp(m.transmissionFactor * lucent_material_texture(m.transmissionTexture).r, 0.0, 1.0);
    l.specularWeight = m.specularFactor * lucent_material_texture(m.specularTexture).a;
    vec3 tint = m.specularColorFactor * lucent_material_texture(m.specularColorTexture).rgb;
    l.dielectricF0 = min(vec3(lucent_ior_to_f0(m.ior, 1.0)) * tint, vec3(1.0)) * l.specularWeight;
    l.clearcoat = 0.0;
    l.clearcoatRoughness = 0.0;
    l.clearcoatNormal = coatNormal;
    if (m.clearcoatFactor > 0.0) {
        l.clearcoat = clamp(m.clearcoatFactor * lucent_material_texture(m.clearcoatTexture).r, 0.0, 1.0);
        l.clearcoatRoughness = clamp(m.clearcoatRoughnessFactor * lucent_material_texture(m.clearcoatRoughnessTexture).g, 0.0, 1.0);
    }
    l.sheenColor = vec3(0.0);
    l.sheenRoughness = LUCENT_MIN_SHEEN_ROUGHNESS;
    if (lucent_max3(m.sheenColorFactor) > 0.0) {
        l.sheenColor = m.sheenColorFactor * lucent_material_texture(m.sheenColorTexture).rgb;
        l.sheenRoughness = lucent_sheen_roughness(m.sheenRoughnessFactor * lucent_material_texture(m.sheenRoughnessTexture).a);
    }
    l.iridescence = 0.0;
    l.iridescenceIor = m.iridescenceIor;
    l.iridescenceThickness = m.iridescenceThicknessMax;
    if (m.iridescenceFactor > 0.0) {
        l.iridescence = clamp(m.iridescenceFactor * lucent_material_texture(m.iridescenceTexture).r, 0.0, 1.0);
        if (m.iridescenceThicknessTexture.index >= 0) {
            l.iridescenceThickness = mix(m.iridescenceThicknessMin, m.iridescenceThicknessMax,
                                         lucent_material_texture(m.iridescenceThicknessTexture).g);
        }
    }
    return l;
}

// The clearcoat's shading normal: its own normal map over the interpolated normal `n`, or `n`
// itself (the base's normal map does not bend the coat).
vec3 lucent_coat_normal(GltfMaterial m, vec3 n, vec4 tangent, bool hasTangent) {
    if (m.clearcoatFactor > 0.0 && m.clearcoatNormalTexture.index >= 0 && hasTangent) {
        return lucent_normal_mapped(n, tangent, lucent_material_texture(m.clearcoatNormalTexture).xyz,
                                    m.clearcoatNormalScale);
    }
    return n;
}

#endif
