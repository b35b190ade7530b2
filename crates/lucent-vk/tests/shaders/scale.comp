#version 460

layout(local_size_x = 64) in;
layout(set = 0, binding = 0, std430) buffer Data { uint values[]; } data;
layout(push_constant) uniform Push { uint count; uint mul; uint add; } pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < pc.count) {
        data.values[i] = data.values[i] * pc.mul + pc.add;
    }
}
