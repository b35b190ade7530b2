#version 460
// Colour and AOV passes: the mesh vertex seen through the camera.
#include "mesh_vertex.glsl"

void main() {
    lucentMeshVertex(frame.viewProj);
}
