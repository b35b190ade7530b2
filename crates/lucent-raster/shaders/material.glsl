// Material evaluation shared by the colour and the AOV fragment shaders: textures with
// KHR_texture_transform, vertex colour, alpha, normal mapping.
#ifndef LUCENT_RASTER_MATERIAL_GLSL
#define LUCENT_RASTER_MATERIAL_GLSL

#include "common.glsl"
#include "shading_normal.glsl"
#include "texture_transform.glsl"
#include "material_model.glsl"

layout(set = 0, binding = 1) uniform sampler2D textures[];

layout(location = 0) in vec3 vWorldPos;
layout(location = 1) in vec3 vNormal;
layout(location = 2) in vec4 vTangent;
layout(location = 3) in vec4 vUv;
layout(location = 4) in vec4 vColor;
layout(location = 5) flat in uint vNode;
layout(location = 6) flat in uint vFlags;

struct Surface {
    vec4 baseColor;   // factor x texture x COLOR_0; alpha as authored
    float metallic;
    float roughness;
    float occlusion;  // 1 - strength + strength * texture (ambient light only)
    vec3 emissive;
    vec3 N;           // shading normal (world), facing the viewer's side for back faces
    LucentLayers layers; // the extensions' layers (clearcoat normal facing like N)
    bool unlit;
    int materialIndex; // into materials[] (default material resolved)
    int alphaMode;
    float alphaCutoff;
};

vec2 transformedUv(GltfTextureInfo t) {
    return lucent_transform_uv(t, t.texCoord == 1 ? vUv.zw : vUv.xy);
}

vec4 sampleSlot(GltfTextureInfo t) {
    if (t.index < 0) {
        return vec4(1.0);
    }
#ifdef LUCENT_BASE_LOD
    // The AOV pass reads the finest level, as the path tracer's rays do, so alpha cut-outs
    // (and with them the id AOV) agree between the two renderers.
    return textureLod(textures[nonuniformEXT(t.index)], transformedUv(t), 0.0);
#else
    return texture(textures[nonuniformEXT(t.index)], transformedUv(t));
#endif
}

vec4 lucent_material_texture(GltfTextureInfo t) {
    return sampleSlot(t);
}

#include "material_layers.glsl"

Surface evalSurface(bool frontFacing) {
    Surface s;
    int matID = frame.scene.renderNodes.renderNodes[vNode].materialID;
    // -1 is glTF's default material, stored after the file's materials.
    s.materialIndex = matID < 0 ? int(frame.scene.materialCount) : matID;
    GltfMaterial m = frame.scene.materials.materials[s.materialIndex];

    s.baseColor = m.baseColorFactor * sampleSlot(m.baseColorTexture) * vColor;
    lucent_metallic_roughness(m, s.metallic, s.roughness);
    float ao = sampleSlot(m.occlusionTexture).r;
    s.occlusion = m.occlusionTexture.index < 0 ? 1.0 : 1.0 + m.occlusionStrength * (ao - 1.0);
    s.emissive = m.emissiveFactor * m.emissiveStrength * sampleSlot(m.emissiveTexture).rgb;
    s.alphaMode = m.alphaMode;
    s.alphaCutoff = m.alphaCutoff;
    s.unlit = (vFlags & 4u) != 0u || (m.flags & 1) != 0;

    vec3 interpolated = normalize(vNormal);
    bool hasTangent = (vFlags & 3u) == 3u;
    vec3 n = interpolated;
    if (m.normalTexture.index >= 0 && hasTangent) {
        n = lucent_normal_mapped(n, vTangent, sampleSlot(m.normalTexture).xyz, m.normalScale);
    }
    s.layers = lucent_material_layers(m, s.baseColor.rgb, s.metallic, s.roughness, interpolated,
                                      n, vTangent, hasTangent);
    // Double-sided back faces shade with the whole frame flipped (single-sided ones are
    // culled before they get here).
    if (!frontFacing) {
        n = -n;
        s.layers.clearcoatNormal = -s.layers.clearcoatNormal;
    }
    s.N = n;
    return s;
}

#endif
