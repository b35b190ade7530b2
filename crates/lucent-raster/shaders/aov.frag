#version 460
// AOV pass (not multisampled): ids, world normal, albedo and view depth of the nearest surface.
// MASK surfaces discard below their cutoff; BLEND surfaces are recorded where alpha >= 0.5.
#define LUCENT_BASE_LOD
#include "material.glsl"

layout(location = 0) out uint outId;
layout(location = 1) out uint outMaterial;
layout(location = 2) out uint outPrimitive;
layout(location = 3) out vec4 outNormal;
layout(location = 4) out vec4 outAlbedo;
layout(location = 5) out float outDepth;

const uint DEFAULT_MATERIAL_ID = 0xFFFFFFFEu;

void main() {
    Surface s = evalSurface(gl_FrontFacing);
    if (s.alphaMode == 1 && s.baseColor.a < s.alphaCutoff) {
        discard;
    }
    if (s.alphaMode == 2 && s.baseColor.a < 0.5) {
        discard;
    }
    int matID = frame.scene.renderNodes.renderNodes[vNode].materialID;
    outId = vNode;
    outMaterial = matID < 0 ? DEFAULT_MATERIAL_ID : uint(matID);
    outPrimitive = uint(frame.scene.renderNodes.renderNodes[vNode].renderPrimID);
    outNormal = vec4(s.N, 0.0);
    outAlbedo = vec4(s.baseColor.rgb, 1.0);
    outDepth = dot(vWorldPos - frame.cameraPos.xyz, frame.cameraForward.xyz);
}
