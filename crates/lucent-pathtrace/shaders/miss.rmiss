#version 460
#extension GL_EXT_ray_tracing : require
// A path ray left the scene: the ray generation shader evaluates (and MIS-weights) the
// environment itself, it knows the pdfs involved.
#include "common.glsl"

layout(location = 0) rayPayloadInEXT PathPayload payload;

void main() {
    payload.t = -1.0;
}
