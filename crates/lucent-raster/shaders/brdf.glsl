// glTF metallic-roughness BRDF, the model the path tracer uses too:
// F0 = mix(0.04, baseColor, metallic); specular = D_GGX(alpha = roughness^2) x Smith
// height-correlated visibility x Schlick Fresnel; diffuse = (1 - F)(1 - metallic) baseColor / pi.
#ifndef LUCENT_RASTER_BRDF_GLSL
#define LUCENT_RASTER_BRDF_GLSL

#include "common.glsl"

// Keeps D finite for roughness 0 (a perfect mirror has no point-light highlight anyway).
const float MIN_ALPHA = 1e-3;

float distributionGgx(float NoH, float alpha) {
    float a2 = alpha * alpha;
    float d = NoH * NoH * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

float visibilitySmithHeightCorrelated(float NoV, float NoL, float alpha) {
    float a2 = alpha * alpha;
    float gv = NoL * sqrt(NoV * NoV * (1.0 - a2) + a2);
    float gl = NoV * sqrt(NoL * NoL * (1.0 - a2) + a2);
    float s = gv + gl;
    return s > 0.0 ? 0.5 / s : 0.0;
}

vec3 fresnelSchlick(vec3 f0, float VoH) {
    float k = pow(1.0 - clamp(VoH, 0.0, 1.0), 5.0);
    return f0 + (1.0 - f0) * k;
}

// BRDF x cos(theta_l) for one light direction.
vec3 brdfCos(vec3 baseColor, float metallic, float roughness, vec3 N, vec3 V, vec3 L) {
    float NoL = dot(N, L);
    if (NoL <= 0.0) {
        return vec3(0.0);
    }
    float NoV = max(dot(N, V), 1e-4);
    vec3 H = normalize(V + L);
    float NoH = clamp(dot(N, H), 0.0, 1.0);
    float VoH = clamp(dot(V, H), 0.0, 1.0);
    float alpha = max(roughness * roughness, MIN_ALPHA);
    vec3 f0 = mix(vec3(0.04), baseColor, metallic);
    vec3 F = fresnelSchlick(f0, VoH);
    vec3 specular = F * (distributionGgx(NoH, alpha) * visibilitySmithHeightCorrelated(NoV, NoL, alpha));
    vec3 diffuse = (1.0 - F) * (1.0 - metallic) * baseColor / PI;
    return (diffuse + specular) * NoL;
}

#endif
