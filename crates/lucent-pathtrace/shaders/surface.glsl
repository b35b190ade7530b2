// Reading a hit surface: vertex attributes through the primitive table's device addresses,
// materials, textures with KHR_texture_transform, and the alpha test. Used by the
// closest-hit and any-hit stages.
#ifndef LUCENT_PT_SURFACE_GLSL
#define LUCENT_PT_SURFACE_GLSL

#include "common.glsl"
#include "texture_transform.glsl"

bool present(LucentFloats stream) {
    return uvec2(stream) != uvec2(0u);
}

vec2 load2(LucentFloats s, uint i) {
    return vec2(s.v[2u * i], s.v[2u * i + 1u]);
}
vec3 load3(LucentFloats s, uint i) {
    return vec3(s.v[3u * i], s.v[3u * i + 1u], s.v[3u * i + 2u]);
}
vec4 load4(LucentFloats s, uint i) {
    return vec4(s.v[4u * i], s.v[4u * i + 1u], s.v[4u * i + 2u], s.v[4u * i + 3u]);
}

// Vertex indices of triangle `tri` (triangle primitives with a BLAS always have indices).
uvec3 triangleIndices(GltfRenderPrimitive prim, uint tri) {
    return uvec3(prim.indices.v[3u * tri], prim.indices.v[3u * tri + 1u],
                 prim.indices.v[3u * tri + 2u]);
}

vec3 barycentricWeights(vec2 b) {
    return vec3(1.0 - b.x - b.y, b.x, b.y);
}

vec2 interp2(LucentFloats s, uvec3 i, vec3 w) {
    return load2(s, i.x) * w.x + load2(s, i.y) * w.y + load2(s, i.z) * w.z;
}
vec3 interp3(LucentFloats s, uvec3 i, vec3 w) {
    return load3(s, i.x) * w.x + load3(s, i.y) * w.y + load3(s, i.z) * w.z;
}
vec4 interp4(LucentFloats s, uvec3 i, vec3 w) {
    return load4(s, i.x) * w.x + load4(s, i.y) * w.y + load4(s, i.z) * w.z;
}

uint materialIndex(int materialID) {
    // -1: glTF's default material, stored after the file's materials.
    return materialID < 0 ? scene.materialCount : uint(materialID);
}

GltfMaterial loadMaterial(int materialID) {
    return scene.materials.materials[materialIndex(materialID)];
}

// Rays have no screen-space derivatives: textures are read at their finest level.
vec4 sampleTexture(GltfTextureInfo info, vec2 uv0, vec2 uv1) {
    vec2 uv = lucent_transform_uv(info, info.texCoord == 1 ? uv1 : uv0);
    return textureLod(textures[nonuniformEXT(info.index)], uv, 0.0);
}

// Base colour (factor x texture x COLOR_0), alpha included, at barycentrics `w`.
vec4 surfaceBaseColor(GltfMaterial m, GltfRenderPrimitive prim, uvec3 idx, vec3 w,
                      out vec2 uv0, out vec2 uv1) {
    uv0 = present(prim.uv0) ? interp2(prim.uv0, idx, w) : vec2(0.0);
    uv1 = present(prim.uv1) ? interp2(prim.uv1, idx, w) : uv0;
    vec4 c = m.baseColorFactor;
    if (m.baseColorTexture.index >= 0) {
        c *= sampleTexture(m.baseColorTexture, uv0, uv1);
    }
    if (present(prim.colors)) {
        c *= interp4(prim.colors, idx, w);
    }
    return c;
}

// The alpha test of MASK and BLEND materials. BLEND keeps a hit with probability alpha, from a
// hash of the ray's key (pixel, sample, depth) and the surface hit, so it is deterministic and
// uncorrelated between the layers a ray crosses.
bool alphaAccepts(GltfMaterial m, float alpha, uint key) {
    if (m.alphaMode == 1) {
        return alpha >= m.alphaCutoff;
    }
    if (m.alphaMode == 2 && key == BLEND_AOV_KEY) {
        return alpha >= 0.5;
    }
    if (m.alphaMode == 2) {
        uint h = pcg(key ^ pcg(uint(gl_InstanceID) * 9781u + uint(gl_PrimitiveID) * 6271u));
        return float(h >> 8) * (1.0 / 16777216.0) < alpha;
    }
    return true;
}

#endif
