#version 460
// Shadow pass: the mesh vertex seen from one shadow-map layer (push constant).
#include "mesh_vertex.glsl"
#include "shadow_block.glsl"

layout(push_constant) uniform ShadowPush {
    uint layer;
} push;

void main() {
    lucentMeshVertex(shadows.layers[push.layer].viewProj);
}
