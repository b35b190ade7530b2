// KHR_texture_transform, shared by both renderers: uv' = T * R * S * uv with
// R = [[c, s], [-s, c]] (rows), i.e. uv' = (c·u + s·v, −s·u + c·v) after scaling: the rotation
// sense the Khronos TextureTransformTest model marks as correct (the extension README's GLSL
// snippet has it transposed).
#ifndef LUCENT_TEXTURE_TRANSFORM_GLSL
#define LUCENT_TEXTURE_TRANSFORM_GLSL

vec2 lucent_transform_uv(GltfTextureInfo info, vec2 uv) {
    vec2 s = uv * info.scale;
    float c = cos(info.rotation);
    float n = sin(info.rotation);
    return vec2(c * s.x + n * s.y, c * s.y - n * s.x) + info.offset;
}

#endif
