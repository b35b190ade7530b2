// Lucent's material model: the glTF 2.0 metallic-roughness BRDF with the ratified extensions
// layered over it as the Khronos specification's appendix and the extension texts describe.
// Shared by the rasterizer and the path tracer (as sky.glsl and shading_normal.glsl are), so
// the two evaluate one model and cannot drift.
//
//   dielectric F0  = min(((ior - 1) / (ior + 1))² · specularColor, 1) · specular,  F90 = specular
//   metal F0       = baseColor,                                                   F90 = 1
//   (iridescence replaces both Fresnels by the thin-film one, mixed by its intensity)
//   base           = D·V·mix(F_dielectric, F_metal, metallic)   (D·V anisotropic GGX with
//                    alpha_t = mix(alpha, 1, strength²) along the anisotropy direction)
//                    + (1 - metallic)(1 - max(F_dielectric))(1 - transmission) · baseColor / π
//   sheen layer    = sheenColor · D_charlie · V_neubelt / max(E, 1) + base · (1 - max(sheenColor) · E)
//   clearcoat      = sheen layer · (1 - clearcoat · Fc(n_c.v)) + clearcoat · Fc(v.h_c) · D_c·V_c
//
// with D = GGX (alpha = roughness²), V = height-correlated Smith visibility, Fresnel by
// Schlick, Fc for the coat's fixed ior 1.5, and E the sheen lobe's directional albedo
// (tabulated by lucent-render's sheen.rs). The diffuse lobe is scaled by 1 - max(F) of the
// dielectric Fresnel rather than per channel, so a coloured specular tint never adds energy.
//
// Include after scene_types.glsl; material_layers.glsl reads a GltfMaterial into LucentLayers.
#ifndef LUCENT_MATERIAL_MODEL_GLSL
#define LUCENT_MATERIAL_MODEL_GLSL

const float LUCENT_PI = 3.14159265358979;
// Below this GGX alpha the peak overflows what a float can carry usefully.
const float LUCENT_MIN_ALPHA = 1.0e-3;
// The smoothest sheen the table covers (sheen.rs, MIN_SHEEN_ROUGHNESS).
const float LUCENT_MIN_SHEEN_ROUGHNESS = 0.07;
const int LUCENT_SHEEN_ALBEDO_SIZE = 32;
const float LUCENT_CLEARCOAT_F0 = 0.04;   // ior 1.5

// A material at one surface point, textures applied.
struct LucentLayers {
    vec3 baseColor;
    float metallic;
    float roughness;
    float transmission;
    vec3 dielectricF0;        // ior and KHR_materials_specular applied
    float specularWeight;     // dielectric F90
    float clearcoat;
    float clearcoatRoughness;
    vec3 clearcoatNormal;     // shading normal of the coat (the geometry's without its map)
    vec3 sheenColor;
    float sheenRoughness;
    float iridescence;
    float iridescenceIor;
    float iridescenceThickness;   // nm
    vec3 anisotropyDirection;     // world space, in the tangent plane (unit; zero when isotropic)
    float anisotropyStrength;
    float dispersion;             // 20 / Abbe number (0: one ior for every wavelength)
    float diffuseTransmission;    // share of the diffuse lobe sent to the other side
    vec3 diffuseTransmissionColor;
};

// The wavelengths (nm) the red, green and blue channels stand for where the ior depends on the
// wavelength: the dominant wavelengths of the sRGB primaries.
const vec3 LUCENT_CHANNEL_WAVELENGTHS = vec3(611.4, 549.1, 464.2);

// KHR_materials_dispersion: the ior at wavelength `nm` of a material whose ior (at the
// Fraunhofer d line, 587.56 nm) is `ior` and whose dispersion is 20 / V, by the extension's
// Cauchy fit through the F and C lines.
float lucent_dispersed_ior(float ior, float dispersion, float nm) {
    if (dispersion <= 0.0) {
        return ior;
    }
    float abbe = 20.0 / dispersion;
    return max(ior + (ior - 1.0) / abbe * (523655.0 / (nm * nm) - 1.5168), 1.0);
}

float lucent_max3(vec3 v) {
    return max(v.x, max(v.y, v.z));
}

vec3 lucent_schlick(vec3 f0, vec3 f90, float cosTheta) {
    float k = 1.0 - clamp(cosTheta, 0.0, 1.0);
    float k2 = k * k;
    return f0 + (f90 - f0) * (k2 * k2 * k);
}

float lucent_ggx_d(float nh, float a2) {
    float d = nh * nh * (a2 - 1.0) + 1.0;
    return a2 / (LUCENT_PI * d * d);
}

// Height-correlated Smith visibility, G2 / (4 n.l n.v).
float lucent_smith_v(float nl, float nv, float a2) {
    float gv = nl * sqrt(nv * nv * (1.0 - a2) + a2);
    float gl = nv * sqrt(nl * nl * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-12);
}

float lucent_ggx_alpha(float roughness) {
    return max(roughness * roughness, LUCENT_MIN_ALPHA);
}

// --- KHR_materials_anisotropy: GGX with alpha_t along the direction t, alpha_b across it -----

float lucent_ggx_d_aniso(float th, float bh, float nh, float at, float ab) {
    vec3 f = vec3(ab * th, at * bh, at * ab * nh);
    float w2 = at * ab / max(dot(f, f), 1e-30);
    return at * ab * w2 * w2 / LUCENT_PI;
}

float lucent_smith_v_aniso(vec3 tbnV, vec3 tbnL, float at, float ab) {
    float gv = tbnL.z * length(vec3(at * tbnV.x, ab * tbnV.y, tbnV.z));
    float gl = tbnV.z * length(vec3(at * tbnL.x, ab * tbnL.y, tbnL.z));
    return 0.5 / max(gv + gl, 1e-12);
}

// Alphas along and across the anisotropy direction: the spec stretches alpha toward 1 along it.
vec2 lucent_aniso_alphas(float roughness, float strength) {
    float a = lucent_ggx_alpha(roughness);
    return vec2(mix(a, 1.0, strength * strength), a);
}

// The anisotropy frame around `n`: t along the direction (re-projected onto n's plane), b.
void lucent_aniso_frame(LucentLayers l, vec3 n, out vec3 t, out vec3 b) {
    vec3 d = l.anisotropyDirection - n * dot(n, l.anisotropyDirection);
    float d2 = dot(d, d);
    if (d2 < 1e-12) {
        vec3 a = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
        d = cross(a, n);
        d2 = dot(d, d);
    }
    t = d * inversesqrt(d2);
    b = cross(n, t);
}

// D·V of the base's specular lobe (isotropic or anisotropic) for half vector h.
float lucent_base_dv(LucentLayers l, vec3 n, vec3 v, vec3 L, vec3 h) {
    float nl = dot(n, L);
    float nv = dot(n, v);
    float nh = clamp(dot(n, h), 0.0, 1.0);
    if (l.anisotropyStrength > 0.0) {
        vec3 t, b;
        lucent_aniso_frame(l, n, t, b);
        vec2 a = lucent_aniso_alphas(l.roughness, l.anisotropyStrength);
        return lucent_ggx_d_aniso(dot(t, h), dot(b, h), nh, a.x, a.y) *
               lucent_smith_v_aniso(vec3(dot(t, v), dot(b, v), nv), vec3(dot(t, L), dot(b, L), nl), a.x, a.y);
    }
    float a2 = pow(lucent_ggx_alpha(l.roughness), 2.0);
    return lucent_ggx_d(nh, a2) * lucent_smith_v(nl, nv, a2);
}

// --- KHR_materials_sheen -------------------------------------------------------------------

float lucent_charlie_d(float alpha, float nh) {
    float inv = 1.0 / alpha;
    float sin2 = max(1.0 - nh * nh, 0.0);
    return (2.0 + inv) * pow(sin2, 0.5 * inv) / (2.0 * LUCENT_PI);
}

float lucent_neubelt_v(float nl, float nv) {
    return 1.0 / max(4.0 * (nl + nv - nl * nv), 1e-12);
}

// E(n.v, roughness): bilinear in the table at `table` (row-major by roughness).
float lucent_sheen_albedo(LucentFloats table, float nv, float roughness) {
    const float last = float(LUCENT_SHEEN_ALBEDO_SIZE - 1);
    vec2 p = clamp(vec2(nv, roughness), 0.0, 1.0) * last;
    ivec2 i = min(ivec2(p), ivec2(LUCENT_SHEEN_ALBEDO_SIZE - 2));
    vec2 f = p - vec2(i);
    int row = i.y * LUCENT_SHEEN_ALBEDO_SIZE + i.x;
    float a = mix(table.v[row], table.v[row + 1], f.x);
    float b = mix(table.v[row + LUCENT_SHEEN_ALBEDO_SIZE], table.v[row + LUCENT_SHEEN_ALBEDO_SIZE + 1], f.x);
    return mix(a, b, f.y);
}

float lucent_sheen_roughness(float r) {
    return max(r, LUCENT_MIN_SHEEN_ROUGHNESS);
}

// --- KHR_materials_iridescence (Belcour and Barla 2017, "A Practical Extension to Microfacet
// Theory for the Modeling of Varying Iridescence") ---------------------------------------------

float lucent_ior_to_f0(float transmitted, float incident) {
    float r = (transmitted - incident) / (transmitted + incident);
    return r * r;
}

vec3 lucent_f0_to_ior(vec3 f0) {
    vec3 s = sqrt(clamp(f0, 0.0, 0.9999));
    return (1.0 + s) / (1.0 - s);
}

// The Fourier transform of the CIE colour matching functions (fitted by Gaussians in the
// paper) at optical path difference `opd` (nm) and phase shift `shift`, as linear Rec. 709.
vec3 lucent_film_sensitivity(float opd, vec3 shift) {
    float phase = 2.0 * LUCENT_PI * opd * 1.0e-9;
    const vec3 val = vec3(5.4856e-13, 4.4201e-13, 5.2481e-13);
    const vec3 pos = vec3(1.6810e+06, 1.7953e+06, 2.2084e+06);
    const vec3 var = vec3(4.3278e+09, 9.3046e+09, 6.6121e+09);
    vec3 xyz = val * sqrt(2.0 * LUCENT_PI * var) * cos(pos * phase + shift) * exp(-phase * phase * var);
    xyz.x += 9.7470e-14 * sqrt(2.0 * LUCENT_PI * 4.5282e+09) * cos(2.2399e+06 * phase + shift.x) *
             exp(-4.5282e+09 * phase * phase);
    xyz /= 1.0685e-7;
    // XYZ to linear Rec. 709 (columns).
    const mat3 toRgb = mat3(3.2404542, -0.9692660, 0.0556434,
                            -1.5371385, 1.8760108, -0.2040259,
                            -0.4985314, 0.0415560, 1.0572252);
    return toRgb * xyz;
}

// Reflectance of a thin film of index `filmIor` and `thickness` nm, in air, over a base of
// normal-incidence reflectance `baseF0`, seen at cosine `cosTheta`.
vec3 lucent_iridescence_fresnel(float filmIor, float thickness, vec3 baseF0, float cosTheta) {
    // A vanishing film fades to no film at all.
    float eta2 = mix(1.0, filmIor, smoothstep(0.0, 0.03, thickness));
    float sin2Sq = (1.0 - cosTheta * cosTheta) / (eta2 * eta2);
    float cos2Sq = 1.0 - sin2Sq;
    if (cos2Sq < 0.0) {
        return vec3(1.0);   // total internal reflection
    }
    float cos2 = sqrt(cos2Sq);
    // Air / film interface.
    float r12 = lucent_schlick(vec3(lucent_ior_to_f0(eta2, 1.0)), vec3(1.0), cosTheta).x;
    float t121 = 1.0 - r12;
    float phi12 = eta2 < 1.0 ? LUCENT_PI : 0.0;
    float phi21 = LUCENT_PI - phi12;
    // Film / base interface.
    vec3 baseIor = lucent_f0_to_ior(baseF0);
    vec3 r1 = vec3(lucent_ior_to_f0(baseIor.x, eta2), lucent_ior_to_f0(baseIor.y, eta2),
                   lucent_ior_to_f0(baseIor.z, eta2));
    vec3 r23 = lucent_schlick(r1, vec3(1.0), cos2);
    vec3 phi23 = vec3(baseIor.x < eta2 ? LUCENT_PI : 0.0, baseIor.y < eta2 ? LUCENT_PI : 0.0,
                      baseIor.z < eta2 ? LUCENT_PI : 0.0);
    float opd = 2.0 * eta2 * thickness * cos2;
    vec3 phi = vec3(phi21) + phi23;
    vec3 r123 = clamp(r12 * r23, 1e-5, 0.9999);
    vec3 sr123 = sqrt(r123);
    vec3 rs = t121 * t121 * r23 / (1.0 - r123);
    vec3 result = r12 + rs;
    vec3 cm = rs - t121;
    for (int m = 1; m <= 2; m++) {
        cm *= sr123;
        result += cm * 2.0 * lucent_film_sensitivity(float(m) * opd, float(m) * phi);
    }
    return clamp(result, 0.0, 1.0);
}

// --- Evaluating it ------------------------------------------------------------------------

// What every direction at one shading point shares: Fresnel terms at the view, sheen albedo.
struct LucentView {
    vec3 dielectricF90;
    vec3 filmDielectric;   // thin-film Fresnel at n.v (iridescence only)
    vec3 filmMetal;
    float sheenAlbedoV;    // E(n.v), capped at 1
    float sheenScaleV;     // 1 - max(sheenColor) E(n.v)
    float sheenNorm;       // 1 / max(E(n.v), 1)
    float coatFresnelV;    // clearcoat · Fc(n_c.v)
};

LucentView lucent_view(LucentLayers l, LucentFloats sheenTable, vec3 n, vec3 v) {
    LucentView w;
    float nv = clamp(dot(n, v), 1e-4, 1.0);
    w.dielectricF90 = vec3(l.specularWeight);
    w.filmDielectric = vec3(0.0);
    w.filmMetal = vec3(0.0);
    if (l.iridescence > 0.0) {
        // Evaluated once at n.v, as the Khronos sample viewer does, rather than per microfacet.
        // The film sits on the dielectric's own F0; the specular weight scales the result
        // (lucent_base_fresnel), so it is taken out of the base here.
        vec3 baseF0 = l.specularWeight > 0.0 ? l.dielectricF0 / l.specularWeight : vec3(0.0);
        w.filmDielectric = lucent_iridescence_fresnel(l.iridescenceIor, l.iridescenceThickness,
                                                      baseF0, nv);
        w.filmMetal = lucent_iridescence_fresnel(l.iridescenceIor, l.iridescenceThickness,
                                                 l.baseColor, nv);
    }
    w.sheenAlbedoV = 0.0;
    w.sheenScaleV = 1.0;
    w.sheenNorm = 1.0;
    float sheenMax = lucent_max3(l.sheenColor);
    if (sheenMax > 0.0) {
        float e = lucent_sheen_albedo(sheenTable, nv, l.sheenRoughness);
        w.sheenAlbedoV = min(e, 1.0);
        w.sheenScaleV = 1.0 - sheenMax * w.sheenAlbedoV;
        w.sheenNorm = 1.0 / max(e, 1.0);
    }
    w.coatFresnelV = 0.0;
    if (l.clearcoat > 0.0) {
        float ncv = clamp(dot(l.clearcoatNormal, v), 0.0, 1.0);
        w.coatFresnelV = l.clearcoat * lucent_schlick(vec3(LUCENT_CLEARCOAT_F0), vec3(1.0), ncv).x;
    }
    return w;
}

// The dielectric and metal Fresnels at v.h (thin film mixed in).
void lucent_base_fresnel(LucentLayers l, LucentView w, float vh, out vec3 dielectric, out vec3 metal) {
    dielectric = lucent_schlick(l.dielectricF0, w.dielectricF90, vh);
    metal = lucent_schlick(l.baseColor, vec3(1.0), vh);
    if (l.iridescence > 0.0) {
        dielectric = mix(dielectric, w.filmDielectric * l.specularWeight, l.iridescence);
        metal = mix(metal, w.filmMetal, l.iridescence);
    }
}

// KHR_materials_diffuse_transmission: the Lambertian BTDF x |n.l| for light `L` arriving from
// the other side of the surface (n.l < 0), viewed from `v` (n.v > 0). It takes the share of
// the diffuse lobe the reflective BRDF leaves, under the same Fresnel weight (at n.v) and the
// layers above the base on the viewer's side (sheen, coat). Thin-walled.
vec3 lucent_diffuse_btdf_cos(LucentLayers l, LucentView w, vec3 n, vec3 v, vec3 L) {
    float nl = dot(n, L);
    float nv = dot(n, v);
    if (l.diffuseTransmission <= 0.0 || nl >= 0.0 || nv <= 0.0) {
        return vec3(0.0);
    }
    vec3 fDielectric, fMetal;
    lucent_base_fresnel(l, w, nv, fDielectric, fMetal);
    float share = (1.0 - l.metallic) * (1.0 - lucent_max3(fDielectric)) * (1.0 - l.transmission) *
                  l.diffuseTransmission * w.sheenScaleV * (1.0 - w.coatFresnelV);
    return l.diffuseTransmissionColor * (share / LUCENT_PI * -nl);
}

// The reflective BRDF x n.l for light direction `L` (transmission is not part of it).
vec3 lucent_brdf_cos(LucentLayers l, LucentView w, LucentFloats sheenTable, vec3 n, vec3 v, vec3 L) {
    float nl = dot(n, L);
    float nv = dot(n, v);
    vec3 f = vec3(0.0);
    if (nl > 0.0 && nv > 0.0) {
        vec3 h = normalize(v + L);
        float nh = clamp(dot(n, h), 0.0, 1.0);
        float vh = clamp(dot(v, h), 0.0, 1.0);
        vec3 fDielectric, fMetal;
        lucent_base_fresnel(l, w, vh, fDielectric, fMetal);
        float dv = lucent_base_dv(l, n, v, L, h);
        vec3 base = dv * mix(fDielectric, fMetal, l.metallic);
        base += ((1.0 - l.metallic) * (1.0 - lucent_max3(fDielectric)) * (1.0 - l.transmission) *
                 (1.0 - l.diffuseTransmission) / LUCENT_PI) * l.baseColor;
        float sheenMax = lucent_max3(l.sheenColor);
        if (sheenMax > 0.0) {
            float alpha = l.sheenRoughness * l.sheenRoughness;
            float el = lucent_sheen_albedo(sheenTable, nl, l.sheenRoughness);
            float scale = min(w.sheenScaleV, 1.0 - sheenMax * min(el, 1.0));
            vec3 sheen = l.sheenColor * (lucent_charlie_d(alpha, nh) * lucent_neubelt_v(nl, nv) * w.sheenNorm);
            base = sheen + base * scale;
        }
        f = base * nl * (1.0 - w.coatFresnelV);
    }
    if (l.clearcoat > 0.0) {
        vec3 nc = l.clearcoatNormal;
        float cl = dot(nc, L);
        float cv = dot(nc, v);
        if (cl > 0.0 && cv > 0.0) {
            vec3 h = normalize(v + L);
            float a2 = pow(lucent_ggx_alpha(l.clearcoatRoughness), 2.0);
            float fc = lucent_schlick(vec3(LUCENT_CLEARCOAT_F0), vec3(1.0), clamp(dot(v, h), 0.0, 1.0)).x;
            f += vec3(l.clearcoat * fc * lucent_ggx_d(clamp(dot(nc, h), 0.0, 1.0), a2) * lucent_smith_v(cl, cv, a2) * cl);
        }
    }
    return f;
}

#endif
