// Shared by every rasterizer shader: the per-frame uniform block (mirrored by
// `FrameUniforms` in src/uniforms.rs) and the scene declarations of lucent-render.
#ifndef LUCENT_RASTER_COMMON_GLSL
#define LUCENT_RASTER_COMMON_GLSL

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#extension GL_EXT_nonuniform_qualifier : require

#include "scene_types.glsl"
#include "sky.glsl"

const float PI = 3.14159265358979;

// Environment kinds (FrameUniforms::env_kind).
const uint ENV_SKY = 0u;
const uint ENV_UNIFORM = 1u;
const uint ENV_EQUIRECT = 2u;

layout(set = 0, binding = 0, std140) uniform FrameBlock {
    // Copied from GpuScene every render: buffers may be re-created by syncs.
    GltfSceneTable scene;
    mat4 viewProj;
    mat4 invViewProj;
    vec4 cameraPos;      // xyz: eye position (world)
    vec4 cameraForward;  // xyz: unit view axis (world), for the depth AOV
    vec4 envConstant;    // rgb: radiance of Environment::Uniform
    vec4 sh[9];          // cosine-convolved SH9 irradiance: E(n) = sum sh[i] * Y_i(n)
    uint envKind;
    float specularMaxLod; // last mip of the pre-filtered specular map (roughness 1)
    float sceneCopyMaxLod; // last mip of the opaque scene copy (transmission)
    uint _pad0;
} frame;

// Equirect mapping shared with the path tracer: u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi.
vec2 equirectUv(vec3 dir) {
    return vec2(0.5 + atan(dir.x, -dir.z) / (2.0 * PI), acos(clamp(dir.y, -1.0, 1.0)) / PI);
}

bool present(LucentFloats r) {
    return uvec2(r) != uvec2(0u);
}

#endif
