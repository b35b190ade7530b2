#version 450
// Shows the viewport's linear radiance on the (UNORM) swapchain image: exposure, the tone
// mapper chosen in the UI, the sRGB transfer function. The curves are those of
// lucent-render's output.rs (the PNG writer), so a screenshot matches a headless render.
// The frame's render-node ids outline the selection and brighten what the pointer is over.
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 outColor;

layout(set = 0, binding = 0) uniform sampler2D radiance;
// R32_UINT (rasterizer) or RGBA32_UINT records of idStride texels (path tracer), id first.
layout(set = 0, binding = 1) uniform usampler2D ids;

layout(push_constant) uniform Push {
    uint mapper;     // 0 PBR Neutral, 1 AgX, 2 ACES fit, 3 none: the image holds screen values
    float exposure;  // EV
    uvec2 selected;  // render nodes selected.x .. selected.y (empty: none)
    uvec2 hovered;
    uint idStride;
} pc;

const vec3 OUTLINE = vec3(1.0, 0.55, 0.1);

uint idAt(ivec2 p, ivec2 size) {
    p = clamp(p, ivec2(0), size - 1);
    return texelFetch(ids, ivec2(p.x * int(pc.idStride), p.y), 0).r;
}

bool within(uint id, uvec2 range) {
    return id >= range.x && id < range.y;
}

// The selection's silhouette: a pixel inside whose neighbour is outside, or the reverse.
bool onOutline(ivec2 p, ivec2 size) {
    bool inside = within(idAt(p, size), pc.selected);
    const ivec2 taps[4] = ivec2[](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int i = 0; i < 4; i++) {
        if (within(idAt(p + taps[i], size), pc.selected) != inside) {
            return true;
        }
    }
    return false;
}

vec3 pbrNeutral(vec3 c) {
    const float start = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < start) {
        return c;
    }
    float d = 1.0 - start;
    float newPeak = 1.0 - d * d / (peak + d - start);
    c *= newPeak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - newPeak) + 1.0);
    return mix(c, vec3(newPeak), g);
}

vec3 acesFit(vec3 c) {
    return (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14);
}

float agxCurve(float x) {
    float x2 = x * x;
    float x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2
        + 0.1191 * x - 0.00232;
}

vec3 agx(vec3 c) {
    const mat3 inset = mat3(0.84247906, 0.04232824, 0.042375654,
                            0.0784336, 0.8784686, 0.0784336,
                            0.079223745, 0.07916613, 0.879143);
    const mat3 outset = mat3(1.196879, -0.05289685, -0.052971635,
                             -0.09802088, 1.1519031, -0.09804345,
                             -0.09902974, -0.09896118, 1.1510737);
    const float minEv = -12.47393;
    const float maxEv = 4.026069;
    vec3 v = inset * max(c, vec3(1e-10));
    v = (clamp(log2(v), vec3(minEv), vec3(maxEv)) - minEv) / (maxEv - minEv);
    v = outset * vec3(agxCurve(v.r), agxCurve(v.g), agxCurve(v.b));
    return pow(max(v, vec3(0.0)), vec3(2.2));
}

float srgb(float l) {
    l = clamp(l, 0.0, 1.0);
    return l <= 0.0031308 ? l * 12.92 : 1.055 * pow(l, 1.0 / 2.4) - 0.055;
}

void main() {
    bool screenValues = pc.mapper == 3u;
    vec3 t;
    if (screenValues) {
        // An AOV view: texels fetched, never filtered, so ids keep their exact false colour.
        ivec2 rs = textureSize(radiance, 0);
        t = texelFetch(radiance, min(ivec2(uv * vec2(rs)), rs - 1), 0).rgb;
    } else {
        vec3 c = max(texture(radiance, uv).rgb * exp2(pc.exposure), vec3(0.0));
        t = pc.mapper == 1u ? agx(c) : (pc.mapper == 2u ? acesFit(c) : pbrNeutral(c));
        t = clamp(t, vec3(0.0), vec3(1.0));
    }
    ivec2 size = textureSize(ids, 0);
    size.x /= int(max(pc.idStride, 1u));
    ivec2 p = ivec2(uv * vec2(size));
    uint id = idAt(p, size);
    if (!screenValues && within(id, pc.hovered) && !within(id, pc.selected)) {
        t = mix(t, vec3(1.0), 0.15);
    }
    if (pc.selected.y > pc.selected.x && onOutline(p, size)) {
        t = OUTLINE;
    }
    outColor = screenValues ? vec4(t, 1.0) : vec4(srgb(t.r), srgb(t.g), srgb(t.b), 1.0);
}
