#version 460
#extension GL_EXT_ray_query : require

// The validator's look into the built TLAS (src/probe.rs). One short ray per probe, aimed
// by the CPU through the centre of one triangle of render node `instance` as the Scene places
// it. Pass 1 treats every triangle as non-opaque and commits none, so it sees every candidate
// on the segment: how often the probed instance was hit, where (t), which triangle and custom
// index the TLAS reports, and whether an instance outside the render-node range was met.
// Pass 2 uses no ray flags: an instance built with FORCE_OPAQUE is committed by the
// implementation (never a candidate), any other comes back as a candidate.

layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform accelerationStructureEXT tlas;

struct ProbeRay {
    vec3 origin;
    float tmin;
    vec3 dir;
    float tmax;
    uint instance;
    uint pad0;
    uint pad1;
    uint pad2;
};

struct ProbeResult {
    uint hits;
    uint customIndex;
    uint primitive;
    uint opacity;   // bit 0: committed as opaque, bit 1: reported as a non-opaque candidate
    float t;
    uint stray;     // candidates of instances >= instanceCount
    uint pad0;
    uint pad1;
};

layout(set = 0, binding = 1, std430) readonly buffer Rays { ProbeRay rays[]; };
layout(set = 0, binding = 2, std430) writeonly buffer Results { ProbeResult results[]; };
layout(push_constant) uniform Push { uint rayCount; uint instanceCount; } pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.rayCount) {
        return;
    }
    ProbeRay r = rays[i];
    ProbeResult res;
    res.hits = 0u;
    res.customIndex = 0xFFFFFFFFu;
    res.primitive = 0xFFFFFFFFu;
    res.opacity = 0u;
    res.t = -1.0;
    res.stray = 0u;
    res.pad0 = 0u;
    res.pad1 = 0u;
    float centre = 0.5 * (r.tmin + r.tmax);
    float best = 3.0e38;

    rayQueryEXT q;
    rayQueryInitializeEXT(q, tlas, gl_RayFlagsNoOpaqueEXT, 0xFFu, r.origin, r.tmin, r.dir, r.tmax);
    while (rayQueryProceedEXT(q)) {
        if (rayQueryGetIntersectionTypeEXT(q, false) != gl_RayQueryCandidateIntersectionTriangleEXT) {
            continue;
        }
        uint id = uint(rayQueryGetIntersectionInstanceIdEXT(q, false));
        if (id >= pc.instanceCount) {
            res.stray += 1u;
        }
        if (id != r.instance) {
            continue;
        }
        res.hits += 1u;
        float t = rayQueryGetIntersectionTEXT(q, false);
        if (abs(t - centre) < best) {
            best = abs(t - centre);
            res.t = t;
            res.customIndex = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(q, false));
            res.primitive = uint(rayQueryGetIntersectionPrimitiveIndexEXT(q, false));
        }
    }

    if (res.hits > 0u) {
        rayQueryEXT o;
        rayQueryInitializeEXT(o, tlas, gl_RayFlagsNoneEXT, 0xFFu, r.origin, r.tmin, r.dir, r.tmax);
        while (rayQueryProceedEXT(o)) {
            if (rayQueryGetIntersectionTypeEXT(o, false) == gl_RayQueryCandidateIntersectionTriangleEXT
                && uint(rayQueryGetIntersectionInstanceIdEXT(o, false)) == r.instance) {
                res.opacity |= 2u;
            }
        }
        if (rayQueryGetIntersectionTypeEXT(o, true) == gl_RayQueryCommittedIntersectionTriangleEXT
            && uint(rayQueryGetIntersectionInstanceIdEXT(o, true)) == r.instance) {
            res.opacity |= 1u;
        }
    }
    results[i] = res;
}
