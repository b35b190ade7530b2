// Shared declarations of the path tracer's stages: bindings, payloads, the random numbers.
// The Rust side of every binding and of the Globals block lives in src/descriptors.rs and
// src/settings.rs (GpuGlobals); keep both in step.
#ifndef LUCENT_PT_COMMON_GLSL
#define LUCENT_PT_COMMON_GLSL

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#extension GL_EXT_nonuniform_qualifier : require

#include "scene_types.glsl"
#include "material_model.glsl"

const float PI = 3.14159265358979;
const float INV_PI = 0.31830988618379;
const float TWO_PI = 6.28318530717959;
const float T_INFINITE = 1.0e30;

// Environment kinds (Globals.env.x), see src/environment.rs.
const uint ENV_SKY = 0u;
const uint ENV_UNIFORM = 1u;
const uint ENV_EQUIRECT = 2u;

// Values written to the AOV buffer where a primary ray missed.
const uint NO_HIT = 0xFFFFFFFFu;
const uint DEFAULT_MATERIAL_ID = 0xFFFFFFFEu;

// Hit groups / miss shaders (SBT offsets): 0 = path rays, 1 = shadow rays.
const uint SBT_PATH = 0u;
const uint SBT_SHADOW = 1u;

layout(set = 0, binding = 0) uniform accelerationStructureEXT tlas;
layout(set = 0, binding = 1, rgba32f) uniform image2D accumImage;

struct Aov {
    uint id;
    uint material;
    uint primitive;
    float depth;
    vec4 normal;   // xyz
    vec4 albedo;   // xyz
};
layout(set = 0, binding = 2, std430) writeonly buffer Aovs { Aov aovs[]; };

layout(set = 0, binding = 3, std140) uniform Globals {
    mat4 clipToWorld;      // inverse(projection(w/h) * view)
    vec4 cameraPosition;   // xyz
    vec4 cameraForward;    // xyz: the camera's -Z in world space
    vec4 envColor;         // Uniform environment radiance (rgb)
    uvec4 size;            // width, height, total samples, seed
    uvec4 env;             // kind, equirect width, equirect height, max bounces
    vec4 params;           // firefly clamp (0 = off), 1 / env CDF total, 0, 0
} g;

layout(set = 0, binding = 4, std430) readonly buffer SceneTable { GltfSceneTable scene; };

layout(set = 0, binding = 5) uniform sampler2D textures[];
layout(set = 0, binding = 6) uniform sampler2D envMap;
// Equirect importance sampling: [0, H] marginal CDF over rows (H + 1 entries), then H rows of
// conditional CDFs (W + 1 entries each). Unnormalised running sums; see src/environment.rs.
layout(set = 0, binding = 7, std430) readonly buffer EnvCdf { float envCdf[]; };

layout(push_constant) uniform Push {
    uint sampleBase;   // index of the first sample of this dispatch
    uint sampleCount;  // samples per pixel in this dispatch
} pc;

// What a path ray brings back from its closest hit (location 0).
// The alpha-test key of the AOV ray: BLEND surfaces count where alpha >= 0.5 (as in the
// rasterizer's AOV pass) instead of stochastically.
const uint BLEND_AOV_KEY = 0xFFFFFFFFu;

struct PathPayload {
    uint seed;         // in: key of the stochastic alpha test of BLEND materials
    float t;           // out: hit distance, < 0 on a miss
    uint instance;     // gl_InstanceID
    uint material;     // materialID or DEFAULT_MATERIAL_ID
    uint primitive;    // gl_InstanceCustomIndexEXT
    uint flags;        // HIT_* bits
    vec3 position;
    vec3 normal;       // shading normal, facing the incoming ray
    vec3 geometric;    // geometric normal, facing the incoming ray
    vec3 emission;
    LucentLayers layers;   // the material at the hit (baseColor: factor x texture x vertex colour)
    vec4 medium;           // HIT_VOLUME: absorption coefficient per unit length (rgb), ior (a)
};

const uint HIT_UNLIT = 1u;   // KHR_materials_unlit: base colour is the radiance
const uint HIT_CULLED = 2u;  // back face of a single-sided material: not seen
const uint HIT_BACK = 4u;    // the ray hit the surface's back (normals flipped to face it)
const uint HIT_VOLUME = 8u;  // KHR_materials_volume with a thickness: the surface bounds a medium

// What a shadow ray brings back (location 1).
struct ShadowPayload {
    uint seed;
    uint visible;
};

// PCG hash (O'Neill's permuted congruential generator, one round as a hash).
uint pcg(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform in [0, 1): 24 random bits.
float rand(inout uint state) {
    state = pcg(state);
    return float(state >> 8) * (1.0 / 16777216.0);
}

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

// Orthonormal basis around a unit vector (Duff et al., "Building an Orthonormal Basis,
// Revisited").
void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

vec3 toWorld(vec3 v, vec3 n) {
    vec3 t, b;
    basis(n, t, b);
    return v.x * t + v.y * b + v.z * n;
}

vec3 cosineHemisphere(vec2 u) {
    float r = sqrt(u.x);
    float phi = TWO_PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

#endif
