#version 460
#extension GL_EXT_ray_tracing : require
#extension GL_EXT_buffer_reference : require
#include "scene_types.glsl"

// Reads the hit render node through the scene table's device address and reports what the
// TLAS says (instance id, custom index) next to what the SSBO says (renderPrimID).
layout(set = 0, binding = 2, std430) readonly buffer Table { GltfSceneTable scene; };

layout(location = 0) rayPayloadInEXT uvec4 payload;

void main() {
    GltfRenderNode node = scene.renderNodes.renderNodes[gl_InstanceID];
    payload = uvec4(uint(gl_InstanceID), uint(gl_InstanceCustomIndexEXT), uint(node.renderPrimID), 1u);
}
