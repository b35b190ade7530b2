#version 460
// Shadow pass: depth only. Opaque surfaces cast everywhere; MASK surfaces where alpha reaches
// their cutoff; BLEND surfaces where alpha >= 0.5 (the rule of the AOV pass).
#define LUCENT_BASE_LOD
#include "material.glsl"

void main() {
    int matID = frame.scene.renderNodes.renderNodes[vNode].materialID;
    int index = matID < 0 ? int(frame.scene.materialCount) : matID;
    GltfMaterial m = frame.scene.materials.materials[index];
    if (m.alphaMode == 0) {
        return;
    }
    float alpha = m.baseColorFactor.a * sampleSlot(m.baseColorTexture).a * vColor.a;
    if (alpha < (m.alphaMode == 1 ? m.alphaCutoff : 0.5)) {
        discard;
    }
}
