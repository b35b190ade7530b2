#version 460
// Colour pass: metallic-roughness PBR under punctual lights and the environment.
#include "material.glsl"
#include "lighting.glsl"

layout(location = 0) out vec4 outColor;

void main() {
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
        vec3 base = s.baseColor.rgb;
        color = s.emissive;
        color += punctualLights(vWorldPos, s.N, V, base, s.metallic, s.roughness);
        color += s.occlusion * environmentLight(s.N, V, base, s.metallic, s.roughness);
    }
    // Blending uses (src alpha, 1 - src alpha) for colour and (1, 1 - src alpha) for coverage.
    outColor = vec4(color, alpha);
}
