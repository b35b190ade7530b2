#version 460
// Colour pass: the glTF material model (material_model.glsl) under punctual lights and the
// environment.
#include "material.glsl"
#include "lighting.glsl"
#include "transmission.glsl"

layout(location = 0) out vec4 outColor;

// The triangle's own normal (unnormalised, either side): vWorldPos is linear over the
// triangle, so its screen derivatives span the triangle's plane.
vec3 facePlaneNormal() {
    return cross(dFdx(vWorldPos), dFdy(vWorldPos));
}

// `c` made a unit vector facing V; `fallback` where the face is seen edge-on.
vec3 facing(vec3 c, vec3 V, vec3 fallback) {
    float c2 = dot(c, c);
    if (!(c2 > 1e-36) || isinf(c2)) {
        return fallback;
    }
    c *= inversesqrt(c2);
    return dot(c, V) < 0.0 ? -c : c;
}

void main() {
    // Derivatives before any discard or branch, where all of the quad still runs.
    vec3 face = facePlaneNormal();
    Surface s = evalSurface(gl_FrontFacing);
    float alpha = s.baseColor.a;
    if (s.alphaMode == 1) {
        if (alpha < s.alphaCutoff) {
            discard;
        }
        alpha = 1.0;
    } else if (s.alphaMode == 0) {
        alpha = 1.0;
    }
    vec3 color;
    if (s.unlit) {
        color = s.baseColor.rgb;
    } else {
        vec3 V = normalize(frame.cameraPos.xyz - vWorldPos);
        // Orthographic cameras look along one axis everywhere.
        if (frame.cameraPos.w > 0.5) {
            V = -frame.cameraForward.xyz;
        }
        // As in the path tracer: a mapped normal whose mirror direction enters the surface
        // is bent toward the face's own normal before it lights anything.
        vec3 ng = facing(face, V, s.N);
        vec3 N = lucent_reflectable_normal(s.N, ng, V);
        LucentLayers m = s.layers;
        m.clearcoatNormal = lucent_reflectable_normal(m.clearcoatNormal, ng, V);
        LucentView w = lucent_view(m, frame.scene.sheenAlbedo, N, V);
        color = s.emissive;
        color += punctualLights(vWorldPos, N, ng, V, m, w);
        color += s.occlusion * environmentLight(N, V, m, w);
        if (m.transmission > 0.0) {
            GltfMaterial material = frame.scene.materials.materials[s.materialIndex];
            color += transmissionWeight(N, V, m, w) *
                     transmittedRadiance(vWorldPos, N, V, m.roughness, material);
        }
    }
    // Blending uses (src alpha, 1 - src alpha) for colour and (1, 1 - src alpha) for coverage.
    outColor = vec4(color, alpha);
}
