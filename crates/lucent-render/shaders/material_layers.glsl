// Reading a glTF material at a surface point into the material model's LucentLayers: the
// extension factors times their textures. Shared by both renderers.
//
// Include after material_model.glsl, shading_normal.glsl and a definition of
//   vec4 lucent_material_texture(GltfTextureInfo t)   // the renderer's texture read
// which returns vec4(1.0) when t.index < 0.
#ifndef LUCENT_MATERIAL_LAYERS_GLSL
#define LUCENT_MATERIAL_LAYERS_GLSL

// Metallic and roughness: the factors times the metallic-roughness texture's B and G, or for
// KHR_materials_pbrSpecularGlossiness (converted by lucent-render's materials.rs; flag 8) a
// dielectric with roughness = 1 - glossiness x the specular-glossiness texture's A.
void lucent_metallic_roughness(GltfMaterial m, out float metallic, out float roughness) {
    vec4 t = lucent_material_texture(m.metallicRoughnessTexture);
    if ((m.flags & 8) != 0) {
        metallic = 0.0;
        roughness = clamp(1.0 - m.roughnessFactor * t.a, 0.0, 1.0);
        return;
    }
    metallic = clamp(m.metallicFactor * t.b, 0.0, 1.0);
    roughness = clamp(m.roughnessFactor * t.g, 0.0, 1.0);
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

// The anisotropy direction in world space (unit, in the tangent plane of the shading normal
// `n`) and its strength (0 without the extension or a tangent frame).
vec3 lucent_anisotropy_direction(GltfMaterial m, vec3 n, vec4 tangent, bool hasTangent,
                                 out float strength) {
    strength = 0.0;
    if (m.anisotropyStrength <= 0.0 || !hasTangent) {
        return vec3(0.0);
    }
    vec3 t = tangent.xyz - n * dot(n, tangent.xyz);
    if (!(dot(t, t) > 1e-24)) {
        return vec3(0.0);
    }
    t = normalize(t);
    vec3 b = cross(n, t) * (tangent.w < 0.0 ? -1.0 : 1.0);
    vec2 dir = vec2(1.0, 0.0);
    float s = m.anisotropyStrength;
    if (m.anisotropyTexture.index >= 0) {
        vec3 texel = lucent_material_texture(m.anisotropyTexture).rgb;
        dir = texel.rg * 2.0 - 1.0;
        s *= texel.b;
    }
    float c = cos(m.anisotropyRotation);
    float r = sin(m.anisotropyRotation);
    dir = vec2(c * dir.x - r * dir.y, r * dir.x + c * dir.y);
    vec3 d = dir.x * t + dir.y * b;
    if (!(dot(d, d) > 1e-12)) {
        return vec3(0.0);
    }
    strength = clamp(s, 0.0, 1.0);
    return normalize(d);
}

// The layers of material `m` at a point whose core values (base colour with vertex colour,
// metallic, roughness) the renderer has read already: `interpolated` is the interpolated
// normal, `shading` the base's (normal-mapped) one, `tangent` the tangent frame (valid when
// `hasTangent`). All on the surface's front side.
LucentLayers lucent_material_layers(GltfMaterial m, vec3 baseColor, float metallic,
                                    float roughness, vec3 interpolated, vec3 shading,
                                    vec4 tangent, bool hasTangent) {
    LucentLayers l;
    vec3 coatNormal = lucent_coat_normal(m, interpolated, tangent, hasTangent);
    l.anisotropyDirection = lucent_anisotropy_direction(m, shading, tangent, hasTangent,
                                                        l.anisotropyStrength);
    l.baseColor = baseColor;
    l.metallic = clamp(metallic, 0.0, 1.0);
    l.roughness = clamp(roughness, 0.0, 1.0);
    l.dispersion = m.dispersion;
    l.diffuseTransmission = 0.0;
    l.diffuseTransmissionColor = vec3(0.0);
    if (m.diffuseTransmissionFactor > 0.0) {
        l.diffuseTransmission = clamp(m.diffuseTransmissionFactor *
                                      lucent_material_texture(m.diffuseTransmissionTexture).a, 0.0, 1.0);
        l.diffuseTransmissionColor = m.diffuseTransmissionColorFactor *
                                     lucent_material_texture(m.diffuseTransmissionColorTexture).rgb;
    }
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

#endif
