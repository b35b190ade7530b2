#version 460
#extension GL_EXT_ray_tracing : require
// Nothing between the shading point and the light.
#include "common.glsl"

layout(location = 1) rayPayloadInEXT ShadowPayload payload;

void main() {
    payload.visible = 1u;
}
