// Material evaluation shared by the colour and the AOV fragment shaders: textures with
// KHR_texture_transform, vertex colour, alpha, normal mapping.
#ifndef LUCENT_RASTER_MATERIAL_GLSL
#define LUCENT_RASTER_MATERIAL_GLSL

#include "common.glsl"
#include "shading_normal.glsl"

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
    bool unlit;
    int materialIndex; // into materials[] (default material resolved)
    int alphaMode;
    float alphaCutoff;
};

// KHR_texture_transform: uv' = T * R * S * uv.
vec2 transformedUv(GltfTextureInfo t) {
    vec2 uv = t.texCoord == 1 ? vUv.zw : vUv.xy;
    float c = cos(t.rotation);
    float s = sin(t.rotation);
    mat3 translation = mat3(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, t.offset.x, t.offset.y, 1.0);
    // uv' = (c·u + s·v, −s·u + c·v): the sense the Khronos TextureTransformTest model marks
    // as correct (the extension README's GLSL snippet has it transposed); the path tracer agrees.
    mat3 rotation = mat3(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    mat3 scale = mat3(t.scale.x, 0.0, 0.0, 0.0, t.scale.y, 0.0, 0.0, 0.0, 1.0);
    return (translation * rotation * scale * vec3(uv, 1.0)).xy;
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

Surface evalSurface(bool frontFacing) {
    Surface s;
    int matID = frame.scene.renderNodes.renderNodes[vNode].materialID;
    // -1 is glTF's default material, stored after the file's materials.
    s.materialIndex = matID < 0 ? int(frame.scene.materialCount) : matID;
    GltfMaterial m = frame.scene.materials.materials[s.materialIndex];

    s.baseColor = m.baseColorFactor * sampleSlot(m.baseColorTexture) * vColor;
    vec4 mr = sampleSlot(m.metallicRoughnessTexture);
    s.metallic = clamp(m.metallicFactor * mr.b, 0.0, 1.0);
    s.roughness = clamp(m.roughnessFactor * mr.g, 0.0, 1.0);
    float ao = sampleSlot(m.occlusionTexture).r;
    s.occlusion = m.occlusionTexture.index < 0 ? 1.0 : 1.0 + m.occlusionStrength * (ao - 1.0);
    s.emissive = m.emissiveFactor * m.emissiveStrength * sampleSlot(m.emissiveTexture).rgb;
    s.alphaMode = m.alphaMode;
    s.alphaCutoff = m.alphaCutoff;
    s.unlit = (vFlags & 4u) != 0u || (m.flags & 1) != 0;

    vec3 n = normalize(vNormal);
    if (m.normalTexture.index >= 0 && (vFlags & 3u) == 3u) {
        n = lucent_normal_mapped(n, vTangent, sampleSlot(m.normalTexture).xyz, m.normalScale);
    }
    // Double-sided back faces shade with the whole frame flipped (single-sided ones are
    // culled before they get here).
    if (!frontFacing) {
        n = -n;
    }
    s.N = n;
    return s;
}

#endif
