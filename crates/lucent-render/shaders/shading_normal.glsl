// Shading normals, shared by the rasterizer and the path tracer so that both read a normal
// map, and keep a mapped normal usable, in exactly one way (as sky.glsl shares the sky).
//
// glTF's tangent space: tangent.xyz follows +U; the bitangent is cross(normal, tangent.xyz)
// * tangent.w and points *up* the texture image. The UV origin is the image's top-left
// corner, so up is the direction of decreasing V. The normal map's red channel is +X (along
// the tangent), green +Y (along the bitangent), blue +Z (along the normal).
#ifndef LUCENT_SHADING_NORMAL_GLSL
#define LUCENT_SHADING_NORMAL_GLSL

// A tangent in glTF's convention from one triangle's parametrisation, for a primitive with no
// TANGENT stream (the construction MikkTSpace starts from): e1, e2 are the edges p1 - p0,
// p2 - p0, d1, d2 the matching UV differences, n the surface normal. Where the UVs have no
// parametrisation (degenerate), any unit tangent orthogonal to n, with w = +1.
vec4 lucent_uv_tangent(vec3 e1, vec3 e2, vec2 d1, vec2 d2, vec3 n) {
    float r = d1.x * d2.y - d2.x * d1.y;
    if (abs(r) < 1e-20) {
        vec3 a = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
        return vec4(normalize(cross(a, n)), 1.0);
    }
    vec3 dpdu = (e1 * d2.y - e2 * d1.y) / r;
    vec3 dpdv = (e2 * d1.x - e1 * d2.x) / r;
    // Up the image is -dP/dv: w = -1 where cross(n, t) runs along +dP/dv (a mirrored island).
    return vec4(dpdu, dot(cross(n, dpdu), dpdv) > 0.0 ? -1.0 : 1.0);
}

// The normal a normal map gives: `texel` is the texture's rgb in [0, 1], `scale` the
// material's normalTexture.scale, `n` the interpolated normal and `tangent` the interpolated
// tangent (any length; w's sign is the handedness), both in the same space and for the
// surface's front side. A tangent with no direction off the normal leaves n as it is.
vec3 lucent_normal_mapped(vec3 n, vec4 tangent, vec3 texel, float scale) {
    // Gram-Schmidt: interpolation leaves the tangent slightly off the normal.
    vec3 t = tangent.xyz - n * dot(n, tangent.xyz);
    float t2 = dot(t, t);
    if (!(t2 > 1e-24) || isinf(t2)) {
        return n;
    }
    t *= inversesqrt(t2);
    vec3 b = cross(n, t) * (tangent.w < 0.0 ? -1.0 : 1.0);
    vec3 tn = texel * 2.0 - 1.0;
    tn.xy *= scale;
    vec3 m = tn.x * t + tn.y * b + tn.z * n;
    float m2 = dot(m, m);
    return (m2 > 1e-24 && !isinf(m2)) ? m * inversesqrt(m2) : n;
}

// A shading normal whose mirror reflection of the view direction `v` leaves the geometric
// surface. A normal map (or interpolated normals) can tilt n so far that the reflection
// points into the surface: a path tracer would end the path there (smooth metal turns black)
// and an environment lookup would read what lies behind the surface. Like production path
// tracers, n is moved toward the geometric normal `ng` (which faces v) just far enough that
// the reflection clears the surface by a small margin; n = ng always qualifies, and a
// bisection over the blend keeps a qualifying end. All three are unit vectors on v's side.
vec3 lucent_reflectable_normal(vec3 n, vec3 ng, vec3 v) {
    // At grazing views the margin shrinks with ng.v, so ng itself still qualifies.
    float margin = min(0.9 * dot(ng, v), 0.01);
    if (dot(ng, reflect(-v, n)) >= margin) {
        return n;
    }
    float lo = 0.0;
    float hi = 1.0;
    for (int i = 0; i < 12; i++) {
        float mid = 0.5 * (lo + hi);
        vec3 m = mix(n, ng, mid);
        bool ok = dot(m, m) > 1e-12 && dot(ng, reflect(-v, normalize(m))) >= margin;
        if (ok) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    vec3 m = mix(n, ng, hi);
    return dot(m, m) > 1e-12 ? normalize(m) : ng;
}

#endif
