// Shadow maps of the punctual lights: the block mirrored by `ShadowUniforms` in
// src/shadow.rs (std140) and the depth array they are rendered into. A directional light owns
// SHADOW_CASCADES layers (cascades split by view depth), a spot light one (perspective down
// its cone), a point light six (cube faces +X, -X, +Y, -Y, +Z, -Z).
#ifndef LUCENT_RASTER_SHADOW_BLOCK_GLSL
#define LUCENT_RASTER_SHADOW_BLOCK_GLSL

const uint MAX_SHADOW_LIGHTS = 8u;
const uint MAX_SHADOW_LAYERS = 24u;
const int SHADOW_CASCADES = 3;

struct ShadowLayer {
    mat4 viewProj;   // world -> light clip space (depth 0..1)
    vec4 texel;      // x: world size of a texel (ortho) or its size per unit distance
                     // (perspective); y: 1 for perspective; zw: unused
};

layout(set = 0, binding = 5, std140) uniform ShadowBlock {
    vec4 cascadeEnds;   // view depth where cascades 0, 1, 2 end
    uvec4 info;         // x: map size in texels; y: layers in use
    ivec4 lights[MAX_SHADOW_LIGHTS]; // per light index: x first layer, y layer count (0: none)
    ShadowLayer layers[MAX_SHADOW_LAYERS];
} shadows;

#endif
