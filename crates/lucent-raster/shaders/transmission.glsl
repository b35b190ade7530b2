// Transmission (KHR_materials_transmission) with its volume (KHR_materials_volume) in raster,
// as the Khronos sample viewer approximates it: what lies behind a transmissive surface is read
// from a copy of the opaque scene (every mip, so rougher surfaces read blurrier levels) where the
// refracted view ray leaves a slab of the material's thickness, and Beer–Lambert attenuates it
// over that thickness. Other transmissive surfaces are not in the copy: they do not see each
// other (blended ones drawn later still cover them).
#ifndef LUCENT_RASTER_TRANSMISSION_GLSL
#define LUCENT_RASTER_TRANSMISSION_GLSL

#include "material.glsl"

layout(set = 0, binding = 7) uniform sampler2D sceneCopy;

// Mean length of render node `node`'s basis vectors: thickness is given in its object space.
float nodeScale(uint node) {
    mat4 w = frame.scene.renderNodes.renderNodes[node].objectToWorld;
    return (length(w[0].xyz) + length(w[1].xyz) + length(w[2].xyz)) / 3.0;
}

// The opaque scene where a view ray refracted by `ior` at P leaves a slab `thickness` thick.
vec3 seenThrough(vec3 P, vec3 N, vec3 V, float ior, float thickness, float lod) {
    vec3 ray = refract(-V, N, 1.0 / ior);
    ray = dot(ray, ray) > 0.0 ? normalize(ray) : -V;
    vec4 clip = frame.viewProj * vec4(P + ray * thickness, 1.0);
    return textureLod(sceneCopy, clip.xy / clip.w * 0.5 + 0.5, lod).rgb;
}

// Radiance reaching P through the surface toward V, before the layers' weights. With
// KHR_materials_dispersion each channel refracts by the ior of its wavelength.
vec3 transmittedRadiance(vec3 P, vec3 N, vec3 V, float roughness, GltfMaterial m) {
    float thickness = m.thicknessFactor * sampleSlot(m.thicknessTexture).g * nodeScale(vNode);
    // An ior of 1 does not bend light and so does not blur it (the sample viewer's rule).
    float lod = frame.sceneCopyMaxLod * roughness * clamp(m.ior * 2.0 - 2.0, 0.0, 1.0);
    vec3 behind;
    if (m.dispersion > 0.0 && thickness > 0.0) {
        for (int c = 0; c < 3; ++c) {
            float ior = lucent_dispersed_ior(m.ior, m.dispersion, LUCENT_CHANNEL_WAVELENGTHS[c]);
            behind[c] = seenThrough(P, N, V, ior, thickness, lod)[c];
        }
    } else {
        behind = seenThrough(P, N, V, m.ior, thickness, lod);
    }
    if (m.attenuationDistance > 0.0 && thickness > 0.0) {
        behind *= pow(m.attenuationColor, vec3(thickness / m.attenuationDistance));
    }
    return behind;
}

#endif
