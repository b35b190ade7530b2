// Sampling the material model (material_model.glsl, shared with the rasterizer) in the path
// tracer. Its reflective part is lucent_brdf_cos; this file adds the thin-walled
// KHR_materials_transmission lobe, (1 - max F) (1 - metallic) transmission baseColor below the
// sheen and the coat, leaving through the surface along the mirror image (in the surface
// plane) of a GGX reflection — the straight-through direction for a smooth thin sheet.
//
// One lobe is picked per sample: the coat (by its Fresnel at n.v), the base's specular (by
// its Fresnel luminance), the sheen (by its albedo), the diffuse and transmission lobes (by
// the luminance of their albedo). Reflective samples are weighted by the pdf of all
// reflective lobes together, which the environment's MIS also uses; the sheen is sampled
// like the diffuse lobe (cosine-weighted).
#ifndef LUCENT_PT_BRDF_GLSL
#define LUCENT_PT_BRDF_GLSL

#include "common.glsl"


float smithG1(float nv, float a2) {
    return 2.0 * nv / (nv + sqrt(a2 + (1.0 - a2) * nv * nv));
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals": a microfacet normal seen
// from `v` (local frame, n = +z), alphas along x and y.
vec3 sampleGgxVisibleNormal(vec3 v, vec2 alpha, vec2 u) {
    vec3 vh = normalize(vec3(alpha.x * v.x, alpha.y * v.y, v.z));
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
    return normalize(vec3(alpha.x * nh.x, alpha.y * nh.y, max(1e-6, nh.z)));
}

// A GGX lobe in a frame: normal n, tangent t (the x alpha's axis) and bitangent b.
struct GgxLobe {
    vec3 n;
    vec3 t;
    vec3 b;
    vec2 alpha;
};

GgxLobe isotropicLobe(vec3 n, float alpha) {
    GgxLobe g;
    g.n = n;
    basis(n, g.t, g.b);
    g.alpha = vec2(alpha);
    return g;
}

// A GGX reflection of v: the direction and its half vector.
vec3 sampleGgxReflection(GgxLobe g, vec3 v, vec2 u, out vec3 h) {
    vec3 local = vec3(dot(v, g.t), dot(v, g.b), dot(v, g.n));
    vec3 m = sampleGgxVisibleNormal(local, g.alpha, u);
    h = m.x * g.t + m.y * g.b + m.z * g.n;
    return reflect(-v, h);
}

// The pdf of sampleGgxReflection producing l: G1(v) D(h) / (4 n.v).
float ggxReflectionPdf(GgxLobe g, vec3 v, vec3 l) {
    float nv = dot(g.n, v);
    if (nv <= 0.0 || dot(g.n, l) <= 0.0) {
        return 0.0;
    }
    vec3 h = normalize(v + l);
    float nh = max(dot(g.n, h), 0.0);
    float lambdaV = length(vec3(g.alpha.x * dot(g.t, v), g.alpha.y * dot(g.b, v), nv));
    float g1 = 2.0 * nv / (nv + lambdaV);
    float d = lucent_ggx_d_aniso(dot(g.t, h), dot(g.b, h), nh, g.alpha.x, g.alpha.y);
    return g1 * d / (4.0 * nv);
}

struct Bsdf {
    LucentLayers m;
    LucentView w;
    GgxLobe base;       // the base's specular lobe (anisotropic with KHR_materials_anisotropy)
    GgxLobe coat;
    float pCoat;
    float pSpecular;
    float pCosine;      // diffuse and sheen
    float pTransmission;
    float pDiffuseTransmission; // KHR_materials_diffuse_transmission: cosine, other side
    float transmissionWeight;   // what reaches the transmission lobe through coat and sheen
    bool refracts;      // a volume's boundary: transmission refracts (else thin-walled)
    float eta;          // refracts: index outside / index inside the side entered
};

// The sheen albedo table, from the scene table (a local copy: the table's block is readonly).
LucentFloats sheenTable() {
    LucentFloats t = scene.sheenAlbedo;
    return t;
}

Bsdf makeBsdf(LucentLayers m, vec3 n, vec3 v) {
    Bsdf b;
    b.m = m;
    b.w = lucent_view(m, sheenTable(), n, v);
    b.base = isotropicLobe(n, lucent_ggx_alpha(m.roughness));
    if (m.anisotropyStrength > 0.0) {
        lucent_aniso_frame(m, n, b.base.t, b.base.b);
        b.base.alpha = lucent_aniso_alphas(m.roughness, m.anisotropyStrength);
    }
    b.coat = isotropicLobe(m.clearcoatNormal, lucent_ggx_alpha(m.clearcoatRoughness));
    float nv = clamp(dot(n, v), 0.0, 1.0);
    vec3 fDielectric, fMetal;
    lucent_base_fresnel(m, b.w, nv, fDielectric, fMetal);
    // Energy that reaches the base: through the coat, then past the sheen.
    float below = (1.0 - b.w.coatFresnelV) * b.w.sheenScaleV;
    float dielectric = below * (1.0 - m.metallic) * (1.0 - lucent_max3(fDielectric));
    float ws = max(below * luminance(mix(fDielectric, fMetal, m.metallic)), 1e-3);
    float wd = dielectric * luminance(m.baseColor) * (1.0 - m.transmission) *
               (1.0 - m.diffuseTransmission);
    float wdt = dielectric * luminance(m.diffuseTransmissionColor) * (1.0 - m.transmission) *
                m.diffuseTransmission;
    float wsh = (1.0 - b.w.coatFresnelV) * (1.0 - b.w.sheenScaleV);
    float wt = dielectric * luminance(m.baseColor) * m.transmission;
    float wc = dot(m.clearcoatNormal, v) > 0.0 ? b.w.coatFresnelV : 0.0;
    float sum = ws + wd + wsh + wt + wc + wdt;
    b.pCoat = wc / sum;
    b.pSpecular = ws / sum;
    b.pCosine = (wd + wsh) / sum;
    b.pTransmission = wt / sum;
    b.pDiffuseTransmission = wdt / sum;
    b.transmissionWeight = below * (1.0 - m.metallic) * m.transmission;
    b.refracts = false;
    b.eta = 1.0;
    return b;
}

// BSDF x |cosine| for light direction l (reflective lobes above n, diffuse transmission below),
// and the pdf with which bsdfSample() would produce l from a non-delta lobe (for MIS).
vec3 bsdfEval(Bsdf b, vec3 n, vec3 v, vec3 l, out float pdf) {
    pdf = 0.0;
    if (dot(n, v) <= 0.0) {
        return vec3(0.0);
    }
    vec3 f = lucent_brdf_cos(b.m, b.w, sheenTable(), n, v, l) +
             lucent_diffuse_btdf_cos(b.m, b.w, n, v, l);
    pdf = b.pSpecular * ggxReflectionPdf(b.base, v, l) + b.pCosine * max(dot(n, l), 0.0) * INV_PI +
          b.pDiffuseTransmission * max(-dot(n, l), 0.0) * INV_PI;
    if (b.pCoat > 0.0) {
        pdf += b.pCoat * ggxReflectionPdf(b.coat, v, l);
    }
    return f;
}

// Samples a direction. Returns false when the path ends. `weight` = f cos / pdf; `delta` is
// true for the transmission lobe, which light sampling does not cover (so a transmitted ray
// that reaches the environment takes it unweighted); its direction goes through the surface,
// except for total internal reflection at a volume's boundary.
bool bsdfSample(Bsdf b, vec3 n, vec3 v, vec3 u, out vec3 l, out vec3 weight, out float pdf,
                out bool delta) {
    delta = false;
    vec3 h;
    float pick = u.x;
    if (pick < b.pCoat) {
        l = sampleGgxReflection(b.coat, v, u.yz, h);
    } else if (pick < b.pCoat + b.pSpecular + b.pTransmission) {
        l = sampleGgxReflection(b.base, v, u.yz, h);
        if (pick >= b.pCoat + b.pSpecular) {
            float nv = max(dot(n, v), 1e-6);
            vec3 fDielectric, fMetal;
            lucent_base_fresnel(b.m, b.w, dot(v, h), fDielectric, fMetal);
            // What this lobe carries: the share 1 - F that the specular lobe leaves.
            float share = (1.0 - lucent_max3(fDielectric)) * b.transmissionWeight / b.pTransmission;
            if (b.refracts) {
                // Through a volume's boundary: refraction at the microfacet, or total internal
                // reflection where there is none (the same share, reflected and untinted, so
                // reflection and TIR together keep all the energy).
                vec3 r = refract(-v, h, b.eta);
                if (dot(r, r) == 0.0) {
                    weight = vec3(share);
                    pdf = 0.0;
                    delta = true;
                    return dot(n, l) > 0.0;
                }
                l = r;
            } else {
                // Thin-walled: mirror the reflection through the surface plane.
                l = l - 2.0 * dot(l, n) * n;
            }
            float nl = abs(dot(n, l));
            // G2 / G1 of the (isotropic-equivalent) lobe, from the mean alpha.
            float a2 = b.base.alpha.x * b.base.alpha.y;
            float g2OverG1 = lucent_smith_v(nl, nv, a2) * 4.0 * nl * nv / smithG1(nv, a2);
            weight = b.m.baseColor * (share * g2OverG1);
            pdf = 0.0;
            delta = true;
            return dot(n, l) < 0.0;
        }
    } else if (pick < 1.0 - b.pDiffuseTransmission) {
        l = toWorld(cosineHemisphere(u.yz), n);
    } else {
        l = toWorld(cosineHemisphere(u.yz), -n);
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
