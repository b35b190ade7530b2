#version 460
#extension GL_EXT_ray_tracing : require
// Closest hit of a path ray: reconstructs the surface (position, geometric and shading
// normals with normal mapping, UVs, vertex colour) from the render primitive's streams and
// evaluates the material's textures. Lighting happens in the ray generation shader, which
// keeps the pipeline at recursion depth 1.
#include "surface.glsl"
#include "shading_normal.glsl"

// The hit's UVs, for the material library's texture reads.
vec2 hitUv0;
vec2 hitUv1;

vec4 lucent_material_texture(GltfTextureInfo t) {
    return t.index < 0 ? vec4(1.0) : sampleTexture(t, hitUv0, hitUv1);
}

#include "material_layers.glsl"

layout(location = 0) rayPayloadInEXT PathPayload payload;
hitAttributeEXT vec2 bary;

vec3 safeNormalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return (l2 > 1e-30 && !isinf(l2)) ? v * inversesqrt(l2) : fallback;
}

void main() {
    GltfRenderNode node = scene.renderNodes.renderNodes[gl_InstanceID];
    GltfMaterial m = loadMaterial(node.materialID);
    GltfRenderPrimitive prim = scene.primitives.renderPrimitives[gl_InstanceCustomIndexEXT];
    uvec3 idx = triangleIndices(prim, uint(gl_PrimitiveID));
    vec3 w = barycentricWeights(bary);

    mat3 objToWorld = mat3(node.objectToWorld);
    // Normals transform with the inverse transpose; for a mirroring matrix this keeps the
    // glTF front side (counter-clockwise) as the positive side.
    mat3 normalToWorld = transpose(mat3(node.worldToObject));
    vec3 p0 = load3(prim.positions, idx.x);
    vec3 p1 = load3(prim.positions, idx.y);
    vec3 p2 = load3(prim.positions, idx.z);
    vec3 pObj = p0 * w.x + p1 * w.y + p2 * w.z;
    vec3 dir = gl_WorldRayDirectionEXT;
    vec3 ng = safeNormalize(normalToWorld * cross(p1 - p0, p2 - p0), -dir);
    vec3 n = present(prim.normals)
        ? safeNormalize(normalToWorld * interp3(prim.normals, idx, w), ng)
        : ng;

    vec2 uv0, uv1;
    vec4 base = surfaceBaseColor(m, prim, idx, w, uv0, uv1);
    hitUv0 = uv0;
    hitUv1 = uv1;
    float metallic, roughness;
    lucent_metallic_roughness(m, metallic, roughness);
    vec3 interpolated = n;
    bool wantsTangent = m.normalTexture.index >= 0 || m.anisotropyStrength > 0.0 ||
                        (m.clearcoatFactor > 0.0 && m.clearcoatNormalTexture.index >= 0);
    vec4 t = vec4(0.0);
    if (wantsTangent) {
        if (present(prim.tangents)) {
            t = interp4(prim.tangents, idx, w);
            // A mirroring world matrix flips the handedness of the tangent frame (as in
            // the rasterizer's vertex shader).
            float mirror = determinant(objToWorld) < 0.0 ? -1.0 : 1.0;
            t = vec4(objToWorld * t.xyz, (t.w < 0.0 ? -1.0 : 1.0) * mirror);
        } else {
            // The UV set of the normal texture (else the coat's, else anisotropy's)
            // parametrises the tangent, as for generated TANGENT streams.
            GltfTextureInfo mapped = m.normalTexture.index >= 0 ? m.normalTexture
                : m.clearcoatNormalTexture.index >= 0 ? m.clearcoatNormalTexture
                : m.anisotropyTexture;
            bool second = mapped.texCoord == 1 && present(prim.uv1);
            LucentFloats uvs = second ? prim.uv1 : prim.uv0;
            vec2 a = present(uvs) ? load2(uvs, idx.x) : vec2(0.0);
            vec2 b = present(uvs) ? load2(uvs, idx.y) : vec2(1.0, 0.0);
            vec2 c = present(uvs) ? load2(uvs, idx.z) : vec2(0.0, 1.0);
            t = lucent_uv_tangent(objToWorld * (p1 - p0), objToWorld * (p2 - p0), b - a, c - a, n);
        }
    }
    if (m.normalTexture.index >= 0) {
        vec3 texel = sampleTexture(m.normalTexture, uv0, uv1).xyz;
        n = lucent_normal_mapped(n, t, texel, m.normalScale);
    }
    LucentLayers layers = lucent_material_layers(m, base.rgb, metallic, roughness, interpolated,
                                                 n, t, wantsTangent);
    vec3 emission = m.emissiveFactor * m.emissiveStrength;
    if (m.emissiveTexture.index >= 0 && any(greaterThan(emission, vec3(0.0)))) {
        emission *= sampleTexture(m.emissiveTexture, uv0, uv1).rgb;
    }
    // Shade the side the ray sees. A back face of a single-sided material is culled, as the
    // rasterizer does: the ray generation shader continues the ray past it. (Facing is decided
    // here from the glTF winding and the determinant rule rather than by ray flags, so it does
    // not depend on the TLAS's facing convention.) Transmission and volume materials are seen
    // from both sides, like the mirror's CULL_DISABLE instances.
    uint flags = (m.flags & 1) != 0 ? HIT_UNLIT : 0u;
    if (dot(ng, dir) > 0.0) {
        flags |= HIT_BACK;
        ng = -ng;
        n = -n;
        layers.clearcoatNormal = -layers.clearcoatNormal;
        if (m.doubleSided == 0 && (m.flags & 6) == 0) {
            flags |= HIT_CULLED;
        }
    }

    payload.t = gl_HitTEXT;
    payload.instance = uint(gl_InstanceID);
    payload.material = node.materialID < 0 ? DEFAULT_MATERIAL_ID : uint(node.materialID);
    payload.primitive = uint(gl_InstanceCustomIndexEXT);
    payload.flags = flags;
    payload.position = (node.objectToWorld * vec4(pObj, 1.0)).xyz;
    payload.normal = n;
    payload.geometric = ng;
    payload.emission = emission;
    payload.layers = layers;
    // A volume with a thickness bounds a medium (thickness itself is for rasterizers: the
    // path tracer measures the geometry). Beer-Lambert: sigma = -ln(colour) / distance.
    payload.medium = vec4(0.0, 0.0, 0.0, m.ior);
    if ((m.flags & 4) != 0 && m.thicknessFactor > 0.0) {
        payload.flags |= HIT_VOLUME;
        if (m.attenuationDistance > 0.0) {
            payload.medium.rgb = -log(max(m.attenuationColor, vec3(1e-6))) / m.attenuationDistance;
        }
    }
}
