// The environment: Lucent's procedural sky (shared with the rasterizer), a uniform colour, or
// an equirectangular map. Mapping (keep identical to src/environment.rs):
//   u = 0.5 + atan(dir.x, -dir.z) / (2 pi),  v = acos(dir.y) / pi   (v = 0 is +Y, row 0)
//   dir = (sin(theta) sin(phi), cos(theta), -sin(theta) cos(phi)),  phi = 2 pi (u - 0.5),
//   theta = pi v.
// Light sampling: the sky and the uniform colour sample the cosine hemisphere around the
// shading normal; the map samples its texels by luminance x sin(theta) through the CDF that
// src/environment.rs builds (marginal over rows, then a conditional CDF per row, both
// normalised to 1).
#ifndef LUCENT_PT_ENVIRONMENT_GLSL
#define LUCENT_PT_ENVIRONMENT_GLSL

#include "common.glsl"
#include "sky.glsl"

vec2 directionToUv(vec3 d) {
    return vec2(0.5 + atan(d.x, -d.z) / TWO_PI, acos(clamp(d.y, -1.0, 1.0)) / PI);
}

vec3 uvToDirection(vec2 uv) {
    float phi = TWO_PI * (uv.x - 0.5);
    float theta = PI * uv.y;
    float s = sin(theta);
    return vec3(s * sin(phi), cos(theta), -s * cos(phi));
}

vec3 envRadiance(vec3 d) {
    if (g.env.x == ENV_SKY) {
        return lucent_sky(d);
    }
    if (g.env.x == ENV_UNIFORM) {
        return g.envColor.rgb;
    }
    return textureLod(envMap, directionToUv(d), 0.0).rgb;
}

// Largest i in [first, first + count) with envCdf[i] <= x, as an offset from `first`.
uint cdfSearch(uint first, uint count, float x) {
    uint lo = 0u;
    uint hi = count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1;
        if (envCdf[first + mid] <= x) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// Solid-angle pdf of the map's texel sampling for direction d.
float equirectPdf(vec3 d) {
    uint w = g.env.y;
    uint h = g.env.z;
    vec2 uv = directionToUv(d);
    uint col = min(uint(uv.x * float(w)), w - 1u);
    uint row = min(uint(uv.y * float(h)), h - 1u);
    float sinTheta = sqrt(max(0.0, 1.0 - d.y * d.y));
    if (sinTheta < 1e-6) {
        return 0.0;
    }
    uint rowStart = h + 1u + row * (w + 1u);
    float p = (envCdf[row + 1u] - envCdf[row]) * (envCdf[rowStart + col + 1u] - envCdf[rowStart + col]);
    return p * float(w) * float(h) / (2.0 * PI * PI * sinTheta);
}

// pdf of envSample() at the shading point with normal n.
float envPdf(vec3 n, vec3 d) {
    if (g.env.x == ENV_EQUIRECT) {
        return equirectPdf(d);
    }
    return max(dot(n, d), 0.0) * INV_PI;
}

vec3 envSample(vec3 n, vec4 u, out float pdf) {
    if (g.env.x != ENV_EQUIRECT) {
        vec3 local = cosineHemisphere(u.xy);
        pdf = local.z * INV_PI;
        return toWorld(local, n);
    }
    uint w = g.env.y;
    uint h = g.env.z;
    uint row = cdfSearch(0u, h, u.x);
    uint rowStart = h + 1u + row * (w + 1u);
    uint col = cdfSearch(rowStart, w, u.y);
    vec2 uv = vec2((float(col) + u.z) / float(w), (float(row) + u.w) / float(h));
    vec3 d = uvToDirection(uv);
    pdf = equirectPdf(d);
    return d;
}

#endif
