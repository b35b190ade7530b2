#version 460
#extension GL_EXT_buffer_reference : require
// Declares every scene struct in the std430 blocks the mirror uploads, so the layout test can
// compare SPIR-V reflection with the Rust mirrors.
#include "scene_types.glsl"

layout(local_size_x = 1) in;
layout(std430, set = 0, binding = 0) buffer RenderNodeBlock { GltfRenderNode renderNodes[]; };
layout(std430, set = 0, binding = 1) readonly buffer MaterialBlock { GltfMaterial materials[]; };
layout(std430, set = 0, binding = 2) readonly buffer LightBlock { GltfLight lights[]; };
layout(std430, set = 0, binding = 3) readonly buffer PrimitiveBlock { GltfRenderPrimitive primitives[]; };
layout(std430, set = 0, binding = 4) readonly buffer TableBlock { GltfSceneTable table; };

void main() {
    renderNodes[0].renderPrimID = materials[0].alphaMode + lights[0].type
        + int(primitives[0].flags) + int(table.lightCount);
}
