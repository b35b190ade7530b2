#version 460
// Deformation pass (src/deform.rs): one invocation per vertex of one deformation. Morph
// (base + sum of weight * target delta), then skin (sum over every JOINTS_n/WEIGHTS_n set of
// weight * jointMatrix) positions, normals and tangents into the deformation's own streams,
// which its primitive-table entry and BLAS point at. The rules are those of
// lucent_scene::deform_reference, which the validator compares the result with.
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#include "scene_types.glsl"

layout(local_size_x = 64) in;

layout(buffer_reference, std430, buffer_reference_align = 4) writeonly buffer DeformOut { float v[]; };

// Mirrored by `DeformJob` in src/deform.rs (std430, 136 bytes). Absent streams are 0.
struct DeformJob {
    LucentFloats basePositions;   // vec3 per vertex (the source primitive's stream)
    LucentFloats baseNormals;     // vec3
    LucentFloats baseTangents;    // vec4
    LucentFloats morphPositions;  // vec3 deltas, target-major: [target * vertexCount + v]
    LucentFloats morphNormals;
    LucentFloats morphTangents;
    LucentUints joints;           // 4 joint indices per (set, vertex), set-major
    LucentFloats skinWeights;     // 4 weights per (set, vertex), set-major
    LucentFloats jointMatrices;   // mat4 per joint, column-major (world(joint) x inverseBind)
    LucentFloats morphWeights;    // one weight per target
    DeformOut outPositions;
    DeformOut outNormals;
    DeformOut outTangents;
    uint vertexCount;
    uint targetCount;
    uint influenceSets;           // 0: not skinned
    uint jointCount;
    uint flags;                   // bit 0: flat normals (triangle k = vertices 3k..3k+2)
    uint _pad0;
    uint _pad1;
    uint _pad2;
};

layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer DeformJobs { DeformJob jobs[]; };

layout(push_constant) uniform Push {
    DeformJobs jobs;
    uint index;   // the deformation
    uint first;   // first vertex of this dispatch (large primitives take several)
} pc;

const uint FLAT_NORMALS = 1u;

bool has(LucentFloats s) {
    return uvec2(s) != uvec2(0u);
}

vec3 load3(LucentFloats s, uint i) {
    return vec3(s.v[3u * i], s.v[3u * i + 1u], s.v[3u * i + 2u]);
}

vec4 load4(LucentFloats s, uint i) {
    return vec4(s.v[4u * i], s.v[4u * i + 1u], s.v[4u * i + 2u], s.v[4u * i + 3u]);
}

mat4 loadMat(LucentFloats s, uint j) {
    uint o = 16u * j;
    return mat4(
        vec4(s.v[o], s.v[o + 1u], s.v[o + 2u], s.v[o + 3u]),
        vec4(s.v[o + 4u], s.v[o + 5u], s.v[o + 6u], s.v[o + 7u]),
        vec4(s.v[o + 8u], s.v[o + 9u], s.v[o + 10u], s.v[o + 11u]),
        vec4(s.v[o + 12u], s.v[o + 13u], s.v[o + 14u], s.v[o + 15u]));
}

// Sum of weight * jointMatrix over every influence of vertex v (joints past the skin's count
// are skipped, as the reference does).
mat4 skinMatrix(DeformJob j, uint v) {
    mat4 m = mat4(0.0);
    for (uint s = 0u; s < j.influenceSets; ++s) {
        uint k = s * j.vertexCount + v;
        for (uint c = 0u; c < 4u; ++c) {
            uint joint = j.joints.v[4u * k + c];
            float w = j.skinWeights.v[4u * k + c];
            if (w != 0.0 && joint < j.jointCount) {
                m += w * loadMat(j.jointMatrices, joint);
            }
        }
    }
    return m;
}

vec3 morph3(LucentFloats base, LucentFloats deltas, DeformJob j, uint v) {
    vec3 x = load3(base, v);
    if (has(deltas)) {
        for (uint t = 0u; t < j.targetCount; ++t) {
            float w = j.morphWeights.v[t];
            if (w != 0.0) {
                x += w * load3(deltas, t * j.vertexCount + v);
            }
        }
    }
    return x;
}

vec3 deformedPosition(DeformJob j, uint v) {
    vec3 p = morph3(j.basePositions, j.morphPositions, j, v);
    if (j.influenceSets > 0u) {
        p = (skinMatrix(j, v) * vec4(p, 1.0)).xyz;
    }
    return p;
}

vec3 normalizedOr(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 0.0 ? v * inversesqrt(l2) : fallback;
}

void main() {
    DeformJob j = pc.jobs.jobs[pc.index];
    uint v = pc.first + gl_GlobalInvocationID.x;
    if (v >= j.vertexCount) {
        return;
    }
    bool skinned = j.influenceSets > 0u;
    mat4 m = skinned ? skinMatrix(j, v) : mat4(1.0);
    vec3 p = morph3(j.basePositions, j.morphPositions, j, v);
    if (skinned) {
        p = (m * vec4(p, 1.0)).xyz;
    }
    j.outPositions.v[3u * v] = p.x;
    j.outPositions.v[3u * v + 1u] = p.y;
    j.outPositions.v[3u * v + 2u] = p.z;

    if (uvec2(j.outNormals) != uvec2(0u)) {
        vec3 n;
        if ((j.flags & FLAT_NORMALS) != 0u) {
            uint first = v - v % 3u;
            vec3 q[3];
            for (uint k = 0u; k < 3u; ++k) {
                uint w = first + k;
                q[k] = w == v ? p : (w < j.vertexCount ? deformedPosition(j, w) : p);
            }
            n = normalizedOr(cross(q[1] - q[0], q[2] - q[0]), vec3(0.0, 0.0, 1.0));
        } else {
            n = morph3(j.baseNormals, j.morphNormals, j, v);
            if (skinned) {
                n = mat3(m) * n;
            }
            n = normalizedOr(n, n);
        }
        j.outNormals.v[3u * v] = n.x;
        j.outNormals.v[3u * v + 1u] = n.y;
        j.outNormals.v[3u * v + 2u] = n.z;
    }

    if (uvec2(j.outTangents) != uvec2(0u)) {
        vec4 t = load4(j.baseTangents, v);
        if (has(j.morphTangents)) {
            for (uint k = 0u; k < j.targetCount; ++k) {
                float w = j.morphWeights.v[k];
                if (w != 0.0) {
                    t.xyz += w * load3(j.morphTangents, k * j.vertexCount + v);
                }
            }
        }
        if (skinned) {
            t.xyz = mat3(m) * t.xyz;
        }
        t.xyz = normalizedOr(t.xyz, t.xyz);
        j.outTangents.v[4u * v] = t.x;
        j.outTangents.v[4u * v + 1u] = t.y;
        j.outTangents.v[4u * v + 2u] = t.z;
        j.outTangents.v[4u * v + 3u] = t.w;
    }
}
