// The vertex stage of every mesh pipeline (colour, AOV, shadow): programmable vertex pulling.
// Render node gl_InstanceIndex (draw i has firstInstance i, as TLAS instance i) names its
// render primitive, whose streams are read through device addresses. The index buffer bound
// by the draw is that primitive's u32 index stream, so gl_VertexIndex is the vertex number.
#ifndef LUCENT_RASTER_MESH_VERTEX_GLSL
#define LUCENT_RASTER_MESH_VERTEX_GLSL

#include "common.glsl"

layout(location = 0) out vec3 vWorldPos;
layout(location = 1) out vec3 vNormal;
layout(location = 2) out vec4 vTangent;
layout(location = 3) out vec4 vUv;     // xy: UV0, zw: UV1
layout(location = 4) out vec4 vColor;  // COLOR_0 (white when absent)
layout(location = 5) flat out uint vNode;
layout(location = 6) flat out uint vFlags; // bit 0 normals, bit 1 tangents, bit 2 unlit

vec3 load3(LucentFloats s, uint i) {
    return vec3(s.v[3u * i], s.v[3u * i + 1u], s.v[3u * i + 2u]);
}

vec4 load4(LucentFloats s, uint i) {
    return vec4(s.v[4u * i], s.v[4u * i + 1u], s.v[4u * i + 2u], s.v[4u * i + 3u]);
}

vec2 load2(LucentFloats s, uint i) {
    return vec2(s.v[2u * i], s.v[2u * i + 1u]);
}

// Writes every varying and gl_Position = viewProj * world position.
void lucentMeshVertex(mat4 viewProj) {
    uint node = uint(gl_InstanceIndex);
    LucentRenderNodes nodes = frame.scene.renderNodes;
    mat4 world = nodes.renderNodes[node].objectToWorld;
    mat3 inv = mat3(nodes.renderNodes[node].worldToObject);
    int primID = nodes.renderNodes[node].renderPrimID;
    GltfRenderPrimitive prim = frame.scene.primitives.renderPrimitives[primID];
    uint v = uint(gl_VertexIndex);

    vec4 wp = world * vec4(load3(prim.positions, v), 1.0);
    uint flags = 0u;
    vec3 n = vec3(0.0, 1.0, 0.0);
    if (present(prim.normals)) {
        // Normals transform with the inverse transpose (non-uniform scale, mirroring).
        vec3 wn = transpose(inv) * load3(prim.normals, v);
        if (dot(wn, wn) > 0.0) {
            n = normalize(wn);
            flags |= 1u;
        }
    }
    vec4 t = vec4(1.0, 0.0, 0.0, 1.0);
    if (present(prim.tangents)) {
        vec4 ot = load4(prim.tangents, v);
        vec3 wt = mat3(world) * ot.xyz;
        if (dot(wt, wt) > 0.0) {
            // A mirroring world matrix flips the handedness of the tangent frame.
            float mirror = determinant(mat3(world)) < 0.0 ? -1.0 : 1.0;
            t = vec4(normalize(wt), ot.w * mirror);
            flags |= 2u;
        }
    }
    vec2 uv0 = present(prim.uv0) ? load2(prim.uv0, v) : vec2(0.0);
    vec2 uv1 = present(prim.uv1) ? load2(prim.uv1, v) : uv0;
    vec4 color = present(prim.colors) ? load4(prim.colors, v) : vec4(1.0);
    if (prim.topology != 2u) {
        flags |= 4u; // points and lines have no normals: unlit base colour
    }

    vWorldPos = wp.xyz;
    vNormal = n;
    vTangent = t;
    vUv = vec4(uv0, uv1);
    vColor = color;
    vNode = node;
    vFlags = flags;
    gl_Position = viewProj * wp;
    gl_PointSize = 1.0;
}

#endif
