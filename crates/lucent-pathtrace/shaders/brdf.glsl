// The metallic-roughness BSDF, identical in its reflective part to the rasterizer's:
//   F0 = mix(((ior - 1) / (ior + 1))^2, baseColor, metallic)   (0.04 for the default ior 1.5)
//   specular = D_GGX(alpha = roughness^2) * V_SmithHeightCorrelated * F_Schlick(v.h)
//   diffuse  = (1 - F) * (1 - metallic) * (1 - transmission) * baseColor / pi
// plus a thin-walled KHR_materials_transmission lobe: (1 - F) * (1 - metallic) * transmission
// * baseColor, leaving through the surface along the mirror image (in the surface plane) of a
// GGX reflection, which is the straight-through direction for a smooth thin sheet.
//
// Sampling picks one lobe (specular by the Fresnel luminance at n.v, diffuse / transmission by
// the luminance of their albedo); reflective samples are weighted by the full reflective pdf
// (both lobes), which the environment's MIS also uses.
#ifndef LUCENT_PT_BRDF_GLSL
#define LUCENT_PT_BRDF_GLSL

#include "common.glsl"

// Below this roughness GGX's peak overflows what a float pdf can carry usefully.
const float MIN_ALPHA = 1.0e-3;

struct Bsdf {
    vec3 baseColor;
    float metallic;
    vec3 f0;
    float alpha;
    float transmission;
    float pSpecular;
    float pDiffuse;
    float pTransmission;
};

vec3 fresnelSchlick(vec3 f0, float cosTheta) {
    float k = 1.0 - clamp(cosTheta, 0.0, 1.0);
    float k2 = k * k;
    return f0 + (1.0 - f0) * (k2 * k2 * k);
}

float ggxD(float nh, float a2) {
    float d = nh * nh * (a2 - 1.0) + 1.0;
    return a2 / (PI * d * d);
}

// Height-correlated Smith visibility, G2 / (4 n.l n.v).
float smithVisibility(float nl, float nv, float a2) {
    float gv = nl * sqrt(nv * nv * (1.0 - a2) + a2);
    float gl = nv * sqrt(nl * nl * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-12);
}

float smithG1(float nv, float a2) {
    return 2.0 * nv / (nv + sqrt(a2 + (1.0 - a2) * nv * nv));
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals": a microfacet normal seen
// from `v` (local frame, n = +z), isotropic alpha.
vec3 sampleGgxVisibleNormal(vec3 v, float alpha, vec2 u) {
    vec3 vh = normalize(vec3(alpha * v.x, alpha * v.y, v.z));
    float len2 = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = len2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(len2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = TWO_PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha * nh.x, alpha * nh.y, max(1e-6, nh.z)));
}

Bsdf makeBsdf(vec3 baseColor, float metallic, float roughness, float transmission, float ior,
              float nv) {
    Bsdf b;
    b.baseColor = baseColor;
    b.metallic = metallic;
    b.transmission = transmission;
    float r = (ior - 1.0) / (ior + 1.0);
    b.f0 = mix(vec3(r * r), baseColor, metallic);
    b.alpha = max(roughness * roughness, MIN_ALPHA);
    float fv = luminance(fresnelSchlick(b.f0, nv));
    float dielectric = (1.0 - metallic) * luminance(baseColor) * (1.0 - fv);
    float ws = max(fv, 1e-3);
    float wd = dielectric * (1.0 - transmission);
    float wt = dielectric * transmission;
    float sum = ws + wd + wt;
    b.pSpecular = ws / sum;
    b.pDiffuse = wd / sum;
    b.pTransmission = wt / sum;
    return b;
}

// Reflective BSDF x cosine for light direction l, and the pdf with which bsdfSample() would
// produce l from a reflective lobe (for MIS).
vec3 bsdfEval(Bsdf b, vec3 n, vec3 v, vec3 l, out float pdf) {
    float nl = dot(n, l);
    float nv = dot(n, v);
    pdf = 0.0;
    if (nl <= 0.0 || nv <= 0.0) {
        return vec3(0.0);
    }
    vec3 h = normalize(v + l);
    float nh = max(dot(n, h), 0.0);
    float vh = max(dot(v, h), 0.0);
    float a2 = b.alpha * b.alpha;
    vec3 f = fresnelSchlick(b.f0, vh);
    float d = ggxD(nh, a2);
    vec3 specular = f * (d * smithVisibility(nl, nv, a2));
    vec3 diffuse = (1.0 - f) * ((1.0 - b.metallic) * (1.0 - b.transmission) * INV_PI) * b.baseColor;
    float pdfSpecular = smithG1(nv, a2) * d / (4.0 * nv);
    pdf = b.pSpecular * pdfSpecular + b.pDiffuse * nl * INV_PI;
    return (specular + diffuse) * nl;
}

// Samples a direction. Returns false when the path ends. `weight` = f cos / pdf; `delta` is
// true for the transmission lobe, which light sampling does not cover (so a transmitted ray
// that reaches the environment takes it unweighted).
bool bsdfSample(Bsdf b, vec3 n, vec3 v, vec3 u, out vec3 l, out vec3 weight, out float pdf,
                out bool delta) {
    delta = false;
    vec3 t, bt;
    basis(n, t, bt);
    vec3 vLocal = vec3(dot(v, t), dot(v, bt), dot(v, n));
    if (u.x < b.pSpecular + b.pTransmission) {
        vec3 h = sampleGgxVisibleNormal(vLocal, b.alpha, u.yz);
        vec3 hw = h.x * t + h.y * bt + h.z * n;
        l = reflect(-v, hw);
        if (u.x >= b.pSpecular) {
            // Thin-walled transmission: mirror the reflection through the surface plane.
            l = l - 2.0 * dot(l, n) * n;
            float nv = max(vLocal.z, 1e-6);
            float nl = abs(dot(n, l));
            float a2 = b.alpha * b.alpha;
            vec3 f = fresnelSchlick(b.f0, dot(v, hw));
            float g2OverG1 = smithVisibility(nl, nv, a2) * 4.0 * nl * nv / smithG1(nv, a2);
            weight = (1.0 - f) * b.baseColor *
                     ((1.0 - b.metallic) * b.transmission * g2OverG1 / b.pTransmission);
            pdf = 0.0;
            delta = true;
            return dot(n, l) < 0.0;
        }
    } else {
        l = toWorld(cosineHemisphere(u.yz), n);
    }
    vec3 f = bsdfEval(b, n, v, l, pdf);
    if (pdf <= 0.0) {
        return false;
    }
    weight = f / pdf;
    return true;
}

float powerHeuristic(float a, float b) {
    float a2 = a * a;
    float b2 = b * b;
    return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}

#endif
