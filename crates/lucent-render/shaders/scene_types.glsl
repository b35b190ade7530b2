// GPU layout of Lucent's scene mirror (crate lucent-render). Include from any shader that
// reads the scene; the Rust mirrors live in src/gpu_types.rs and a test checks both agree
// through SPIR-V reflection. Requires GL_EXT_buffer_reference.
#ifndef LUCENT_SCENE_TYPES_GLSL
#define LUCENT_SCENE_TYPES_GLSL

// One entry per render node: SSBO entry i is TLAS instance i (gl_InstanceID / gl_InstanceIndex).
struct GltfRenderNode {
    mat4 objectToWorld;
    mat4 worldToObject;
    int materialID;    // -1: the default material (stored at index materialCount)
    int renderPrimID;  // index into renderPrimitives[] and the BLAS array
};

// KHR_texture_transform and the texture of one material slot.
struct GltfTextureInfo {
    int index;      // into the texture descriptor array, -1: none
    int texCoord;   // UV set (0 or 1), after KHR_texture_transform's override
    float rotation;
    float _pad;
    vec2 offset;
    vec2 scale;
};

// Metallic-roughness core material.
struct GltfMaterial {
    vec4 baseColorFactor;
    vec3 emissiveFactor;
    float emissiveStrength;   // KHR_materials_emissive_strength (1 when absent)
    float metallicFactor;
    float roughnessFactor;
    float normalScale;
    float occlusionStrength;
    float alphaCutoff;
    int alphaMode;            // 0 opaque, 1 mask, 2 blend
    int doubleSided;
    int flags;                // bit 0 unlit, bit 1 transmission, bit 2 volume
    GltfTextureInfo baseColorTexture;
    GltfTextureInfo metallicRoughnessTexture;
    GltfTextureInfo normalTexture;
    GltfTextureInfo occlusionTexture;
    GltfTextureInfo emissiveTexture;
    // The ratified extensions the material model layers over the core (defaults when absent).
    float ior;                       // KHR_materials_ior (>= 1)
    float specularFactor;            // KHR_materials_specular
    float transmissionFactor;        // KHR_materials_transmission
    float clearcoatFactor;           // KHR_materials_clearcoat (0: no coat)
    vec3 specularColorFactor;
    float clearcoatRoughnessFactor;
    vec3 sheenColorFactor;           // KHR_materials_sheen (black: no sheen)
    float sheenRoughnessFactor;
    float clearcoatNormalScale;
    float iridescenceFactor;         // KHR_materials_iridescence (0: no film)
    float iridescenceIor;
    float iridescenceThicknessMin;   // nm
    float iridescenceThicknessMax;   // nm
    float anisotropyStrength;        // KHR_materials_anisotropy (0: isotropic)
    float anisotropyRotation;        // radians from the tangent, counter-clockwise
    float dispersion;                // KHR_materials_dispersion: 20 / Abbe number (0: none)
    GltfTextureInfo specularTexture;            // A
    GltfTextureInfo specularColorTexture;       // sRGB RGB
    GltfTextureInfo transmissionTexture;        // R
    GltfTextureInfo clearcoatTexture;           // R
    GltfTextureInfo clearcoatRoughnessTexture;  // G
    GltfTextureInfo clearcoatNormalTexture;
    GltfTextureInfo sheenColorTexture;          // sRGB RGB
    GltfTextureInfo sheenRoughnessTexture;      // A
    GltfTextureInfo iridescenceTexture;         // R
    GltfTextureInfo iridescenceThicknessTexture; // G
    GltfTextureInfo anisotropyTexture;          // RG direction, B strength
    vec3 attenuationColor;           // KHR_materials_volume
    float attenuationDistance;       // 0: infinite (no absorption)
    float thicknessFactor;           // 0: thin-walled
    float _pad3;
    float _pad4;
    float _pad5;
    GltfTextureInfo thicknessTexture;           // G
    vec3 diffuseTransmissionColorFactor; // KHR_materials_diffuse_transmission
    float diffuseTransmissionFactor;     // 0: none
    GltfTextureInfo diffuseTransmissionTexture;      // A
    GltfTextureInfo diffuseTransmissionColorTexture; // sRGB RGB
};

// KHR_lights_punctual light placed in the world.
struct GltfLight {
    vec3 position;
    float intensity;
    vec3 direction;        // the light's -Z axis in world space
    float range;           // 0: infinite
    vec3 color;
    int type;              // 0 directional, 1 point, 2 spot
    float innerConeAngle;
    float outerConeAngle;
    int visible;
    int _pad;
};

layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer LucentFloats { float v[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer LucentUints { uint v[]; };

// Where one render primitive's data lives (device addresses; 0 when the attribute is absent).
// positions/normals: 3 floats per vertex; tangents/colors: 4; uv0/uv1: 2; indices: u32.
struct GltfRenderPrimitive {
    LucentFloats positions;
    LucentFloats normals;
    LucentFloats tangents;
    LucentFloats uv0;
    LucentFloats uv1;
    LucentFloats colors;
    LucentUints indices;
    uint vertexCount;
    uint indexCount;
    uint topology;          // 0 points, 1 lines, 2 triangles
    uint flags;             // bit 0: has a BLAS
};

layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer LucentRenderNodes { GltfRenderNode renderNodes[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer LucentMaterials { GltfMaterial materials[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer LucentLights { GltfLight lights[]; };
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer LucentPrimitives { GltfRenderPrimitive renderPrimitives[]; };

// The scene table: the one small buffer a shader needs to reach everything else.
struct GltfSceneTable {
    LucentRenderNodes renderNodes;
    LucentMaterials materials;
    LucentLights lights;
    LucentPrimitives primitives;
    uint renderNodeCount;
    uint materialCount;
    uint lightCount;
    uint primitiveCount;
    LucentFloats sheenAlbedo;   // KHR_materials_sheen's albedo table (material_model.glsl)
    uint _pad0;
    uint _pad1;
};

#endif
