// Lucent's procedural sky, shared by the rasterizer and the path tracer so both light and
// show the same environment. Direction is world space, +Y up. Returns linear radiance.
#ifndef LUCENT_SKY_GLSL
#define LUCENT_SKY_GLSL

const vec3 LUCENT_SKY_ZENITH = vec3(0.32, 0.52, 0.92);
const vec3 LUCENT_SKY_HORIZON = vec3(0.85, 0.90, 0.98);
const vec3 LUCENT_SKY_GROUND = vec3(0.30, 0.28, 0.26);
const vec3 LUCENT_SUN_DIRECTION = vec3(0.3713907, 0.7427814, 0.5570860); // normalize(0.4, 0.8, 0.6)
const vec3 LUCENT_SUN_RADIANCE = vec3(0.0); // the sky has no sun disk: punctual lights carry the sun

vec3 lucent_sky(vec3 dir) {
    float y = clamp(dir.y, -1.0, 1.0);
    if (y >= 0.0) {
        return mix(LUCENT_SKY_HORIZON, LUCENT_SKY_ZENITH, sqrt(y));
    }
    // Below the horizon: a dim ground that blends into the horizon within a few degrees.
    return mix(LUCENT_SKY_HORIZON, LUCENT_SKY_GROUND, clamp(-y * 8.0, 0.0, 1.0));
}

#endif
