// Punctual lights (KHR_lights_punctual) with shadow maps, and pre-filtered environment light,
// through the shared material model (material_model.glsl); the weight of transmitted light
// (transmission.glsl reads the light itself).
#ifndef LUCENT_RASTER_LIGHTING_GLSL
#define LUCENT_RASTER_LIGHTING_GLSL

#include "common.glsl"
#include "material_model.glsl"
#include "shadow_block.glsl"

layout(set = 0, binding = 2) uniform sampler2D envMap;       // unfiltered equirect (background)
layout(set = 0, binding = 3) uniform sampler2D specularMap;  // GGX pre-filtered, roughness per mip
layout(set = 0, binding = 4) uniform sampler2D brdfLut;      // split-sum (A, B) by (NoV, roughness)
layout(set = 0, binding = 6) uniform sampler2DArrayShadow shadowMap; // ShadowBlock's layers

// The layer of a shadowed light (first layer, layer count) that sees P: the cascade of P's
// view depth, the cube face of the major axis from a point light, or the spot's one layer.
int shadowLayer(ivec4 owned, int type, vec3 P, vec3 lightPos) {
    if (type == 0) {
        float depth = dot(P - frame.cameraPos.xyz, frame.cameraForward.xyz);
        int c = 0;
        while (c < owned.y - 1 && depth > shadows.cascadeEnds[c]) {
            ++c;
        }
        return owned.x + c;
    }
    if (type == 1) {
        vec3 d = P - lightPos;
        vec3 a = abs(d);
        int face = a.x >= a.y && a.x >= a.z ? (d.x > 0.0 ? 0 : 1)
                 : a.y >= a.z               ? (d.y > 0.0 ? 2 : 3)
                                            : (d.z > 0.0 ? 4 : 5);
        return owned.x + face;
    }
    return owned.x;
}

// Fraction of light `index` reaching P (1: unshadowed or outside its maps). The lookup point
// moves off the surface along the face normal by about a texel at its distance (more where
// the light grazes it), then a 3x3 grid of filtered comparisons softens the edge.
float shadowVisibility(uint index, GltfLight l, vec3 P, vec3 ng, vec3 L) {
    if (index >= MAX_SHADOW_LIGHTS || shadows.lights[index].y == 0) {
        return 1.0;
    }
    int layer = shadowLayer(shadows.lights[index], l.type, P, l.position);
    ShadowLayer s = shadows.layers[layer];
    vec3 n = dot(ng, L) < 0.0 ? -ng : ng;
    float texel = s.texel.y > 0.5 ? s.texel.x * length(P - l.position) : s.texel.x;
    float grazing = 1.0 - clamp(dot(n, L), 0.0, 1.0);
    vec4 clip = s.viewProj * vec4(P + n * (texel * (1.0 + 2.0 * grazing)), 1.0);
    if (clip.w <= 0.0) {
        return 1.0;
    }
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || ndc.z < 0.0 ||
        ndc.z > 1.0) {
        return 1.0;
    }
    vec2 step = vec2(1.0 / float(shadows.info.x));
    float lit = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            lit += texture(shadowMap, vec4(uv + vec2(x, y) * step, float(layer), ndc.z));
        }
    }
    return lit / 9.0;
}

// `ng`: the face normal (either side), for the shadow lookup's offset.
vec3 punctualLights(vec3 P, vec3 N, vec3 ng, vec3 V, LucentLayers m, LucentView w) {
    vec3 sum = vec3(0.0);
    uint count = frame.scene.lightCount;
    for (uint i = 0u; i < count; ++i) {
        GltfLight l = frame.scene.lights.lights[i];
        if (l.visible == 0) {
            continue;
        }
        vec3 L;
        float attenuation;
        if (l.type == 0) {
            // Directional: illuminance in lux along -direction.
            L = -l.direction;
            attenuation = 1.0;
        } else {
            vec3 d = l.position - P;
            float dist2 = max(dot(d, d), 1e-12);
            float dist = sqrt(dist2);
            L = d / dist;
            // Intensity in candela, inverse square law, with the spec's range window.
            attenuation = 1.0 / dist2;
            if (l.range > 0.0) {
                float r = dist / l.range;
                attenuation *= clamp(1.0 - r * r * r * r, 0.0, 1.0);
            }
            if (l.type == 2) {
                float cosOuter = cos(l.outerConeAngle);
                float cosInner = cos(l.innerConeAngle);
                float scale = 1.0 / max(1e-3, cosInner - cosOuter);
                float t = clamp((dot(l.direction, -L) - cosOuter) * scale, 0.0, 1.0);
                attenuation *= t * t;
            }
        }
        if (attenuation <= 0.0) {
            continue;
        }
        attenuation *= shadowVisibility(i, l, P, ng, L);
        // Light from behind reaches the viewer only by diffuse transmission.
        vec3 f = lucent_brdf_cos(m, w, frame.scene.sheenAlbedo, N, V, L) +
                 lucent_diffuse_btdf_cos(m, w, N, V, L);
        sum += f * l.color * (l.intensity * attenuation);
    }
    return sum;
}

vec3 shIrradiance(vec3 n) {
    vec3 e = frame.sh[0].rgb * 0.282095;
    e += frame.sh[1].rgb * (0.488603 * n.y);
    e += frame.sh[2].rgb * (0.488603 * n.z);
    e += frame.sh[3].rgb * (0.488603 * n.x);
    e += frame.sh[4].rgb * (1.092548 * n.x * n.y);
    e += frame.sh[5].rgb * (1.092548 * n.y * n.z);
    e += frame.sh[6].rgb * (0.315392 * (3.0 * n.z * n.z - 1.0));
    e += frame.sh[7].rgb * (1.092548 * n.x * n.z);
    e += frame.sh[8].rgb * (0.546274 * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0));
}

vec3 prefilteredRadiance(vec3 dir, float roughness) {
    return textureLod(specularMap, equirectUv(dir), roughness * frame.specularMaxLod).rgb;
}

// Anisotropic reflections stretch along the anisotropy direction: the pre-filtered lookup
// uses a normal bent toward the one that reflects V within the plane across that direction,
// the more the stronger and smoother (the approximation the Khronos sample viewer uses).
vec3 anisotropicBentNormal(vec3 N, vec3 V, LucentLayers m) {
    if (m.anisotropyStrength <= 0.0) {
        return N;
    }
    vec3 t, b;
    lucent_aniso_frame(m, N, t, b);
    vec3 across = cross(b, V);
    vec3 normal = cross(across, b);
    float bend = pow(1.0 - m.anisotropyStrength * (1.0 - m.roughness), 4.0);
    vec3 bent = mix(normal, N, bend);
    return dot(bent, bent) > 1e-12 ? normalize(bent) : N;
}

// Split-sum image-based light: SH irradiance for the diffuse lobe, the pre-filtered map and the
// BRDF LUT (A, B: reflectance = F0 A + F90 B) for the specular ones. Iridescence mixes the
// film's Fresnel at n.v into F0 and F90 alike; sheen reflects its albedo times the cosine-
// weighted irradiance (an approximation: no sheen pre-filtered map); diffuse transmission passes
// on the irradiance around −N (environment light only: the scene behind is not seen); the coat
// adds its own
// pre-filtered reflection around its normal and dims what lies below by its Fresnel at n.v.
// Split-sum directional albedo (A, B) of the base's GGX lobe at N, V.
vec2 baseLobeAlbedo(vec3 N, vec3 V, LucentLayers m) {
    return texture(brdfLut, vec2(clamp(dot(N, V), 1e-4, 1.0), m.roughness)).rg;
}

// Reflectance of the dielectric base over the hemisphere (F0 A + F90 B), thin film mixed in.
vec3 dielectricAlbedo(vec2 ab, LucentLayers m, LucentView w) {
    vec3 dielectric = m.dielectricF0 * ab.x + w.dielectricF90 * ab.y;
    if (m.iridescence > 0.0) {
        dielectric = mix(dielectric, w.filmDielectric * m.specularWeight * (ab.x + ab.y), m.iridescence);
    }
    return dielectric;
}

// What the layers pass on of light arriving from behind the surface: the dielectric base's
// transmitted share (1 − metallic) · transmission · (1 − reflectance), tinted by the base
// colour, under the sheen and the coat like the rest of the base.
vec3 transmissionWeight(vec3 N, vec3 V, LucentLayers m, LucentView w) {
    vec3 weight = (1.0 - m.metallic) * m.transmission *
                  (1.0 - dielectricAlbedo(baseLobeAlbedo(N, V, m), m, w)) * m.baseColor;
    if (lucent_max3(m.sheenColor) > 0.0) {
        weight *= w.sheenScaleV;
    }
    return weight * (1.0 - w.coatFresnelV);
}

vec3 environmentLight(vec3 N, vec3 V, LucentLayers m, LucentView w) {
    vec2 ab = baseLobeAlbedo(N, V, m);
    vec3 dielectric = dielectricAlbedo(ab, m, w);
    vec3 metal = m.baseColor * ab.x + ab.y;
    if (m.iridescence > 0.0) {
        metal = mix(metal, w.filmMetal * (ab.x + ab.y), m.iridescence);
    }
    vec3 irradiance = shIrradiance(N);
    vec3 base = mix(dielectric, metal, m.metallic) *
                prefilteredRadiance(reflect(-V, anisotropicBentNormal(N, V, m)), m.roughness);
    float diffuse = (1.0 - m.metallic) * (1.0 - lucent_max3(dielectric)) * (1.0 - m.transmission) / PI;
    base += diffuse * (1.0 - m.diffuseTransmission) * m.baseColor * irradiance;
    if (m.diffuseTransmission > 0.0) {
        // KHR_materials_diffuse_transmission: the irradiance of the other side, passed on.
        base += diffuse * m.diffuseTransmission * m.diffuseTransmissionColor * shIrradiance(-N);
    }
    if (lucent_max3(m.sheenColor) > 0.0) {
        base = base * w.sheenScaleV + m.sheenColor * (w.sheenAlbedoV / PI) * irradiance;
    }
    vec3 color = base * (1.0 - w.coatFresnelV);
    if (m.clearcoat > 0.0) {
        vec3 nc = m.clearcoatNormal;
        float cv = clamp(dot(nc, V), 1e-4, 1.0);
        vec2 c = texture(brdfLut, vec2(cv, m.clearcoatRoughness)).rg;
        color += m.clearcoat * (LUCENT_CLEARCOAT_F0 * c.x + c.y) *
                 prefilteredRadiance(reflect(-V, nc), m.clearcoatRoughness);
    }
    return color;
}

// The unfiltered environment in direction `dir` (background).
vec3 environmentRadiance(vec3 dir) {
    if (frame.envKind == ENV_SKY) {
        return lucent_sky(dir);
    }
    if (frame.envKind == ENV_UNIFORM) {
        return frame.envConstant.rgb;
    }
    return textureLod(envMap, equirectUv(dir), 0.0).rgb;
}

#endif
