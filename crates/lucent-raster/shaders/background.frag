#version 460
// The unfiltered environment behind the geometry (drawn first, no depth).
#include "lighting.glsl"

layout(location = 0) in vec2 vNdc;
layout(location = 0) out vec4 outColor;

void main() {
    // Two points on the pixel's ray (near plane and halfway in depth): works for perspective
    // (also with an infinite far plane) and orthographic projections.
    vec4 a = frame.invViewProj * vec4(vNdc, 0.0, 1.0);
    vec4 b = frame.invViewProj * vec4(vNdc, 0.5, 1.0);
    vec3 dir = normalize(b.xyz / b.w - a.xyz / a.w);
    outColor = vec4(environmentRadiance(dir), 0.0);
}
