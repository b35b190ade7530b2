#version 460
#extension GL_EXT_ray_tracing : require

layout(location = 0) rayPayloadInEXT uvec4 payload;

void main() {
    payload = uvec4(uint(gl_InstanceID), uint(gl_InstanceCustomIndexEXT),
                    uint(gl_PrimitiveID), 1u + uint(gl_GeometryIndexEXT));
}
