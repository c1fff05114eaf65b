/* Kernels that expose the renderer's device functions one call per work-item, so the tests
 * can compare them with host double-precision references. */
#include "shared/geometry.h"
#include "shared/optics.h"
#include "shared/camera.h"
#include "shared/microfacet.h"
#include "shared/kdtree.h"
#include "hitpoint_update.h"
#include "emission.h"
#include "bounce_guiding.h"
#include "batch.cl"
#include "photon.cl"

__kernel void intersectEach(__global const Primitive* primitives, __global const float4* origins,
                            __global const float4* directions, __global float* distances, int count) {
    int i = get_global_id(0);
    if (i < count)
        distances[i] = intersectPrimitive(primitives + i, origins[i].xyz, directions[i].xyz, 0.0f, NO_HIT);
}

/* in: (cos incident, eta); out: (reflectance, cos transmitted) */
__kernel void fresnelEach(__global const float2* input, __global float2* output, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    float cosTransmitted;
    float reflectance = fresnelDielectric(input[i].x, input[i].y, &cosTransmitted);
    output[i] = (float2)(reflectance, cosTransmitted);
}

/* in: (rasterX, rasterY, lensU, lensV); out: the camera ray's origin and direction, and in
 * filterOffsets, filterOffset(filter, u) for u = lensU and lensV. */
__kernel void cameraRayEach(__global const Camera* camera, __global const float4* samples, __global float4* origins,
                            __global float4* directions, __global float2* filterOffsets, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    float4 s = samples[i];
    float3 origin, direction;
    cameraRay(camera, s.x, s.y, s.z, s.w, &origin, &direction);
    origins[i] = (float4)(origin, 0.0f);
    directions[i] = (float4)(direction, 0.0f);
    filterOffsets[i] = (float2)(filterOffset(camera->filter, s.z), filterOffset(camera->filter, s.w));
}

/* The rough conductor in the local frame. in: wo (w = alpha), wi, random numbers (x, y);
 * out: (bsdf, pdf, sampling weight, 0) and the sampled direction. */
__kernel void conductorEach(__global const float4* wo, __global const float4* wi, __global const float2* u,
                            __global float4* values, __global float4* sampled, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    float alpha = wo[i].w, weight;
    float3 direction = sampleConductor(wo[i].xyz, alpha, u[i].x, u[i].y, &weight);
    values[i] = (float4)(conductorBsdf(wo[i].xyz, wi[i].xyz, alpha), conductorPdf(wo[i].xyz, wi[i].xyz, alpha), weight, 0.0f);
    sampled[i] = (float4)(direction, 0.0f);
}

/* Refracted direction through a surface whose normal faces the incident side (zero at TIR). */
__kernel void refractEach(__global const float4* directions, __global const float4* normals,
                          __global const float* etas, __global float4* output, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    float3 d = directions[i].xyz, n = normals[i].xyz;
    float cosIncident = -dot(d, n), cosTransmitted;
    float reflectance = fresnelDielectric(cosIncident, etas[i], &cosTransmitted);
    output[i] = reflectance < 1.0f
                    ? (float4)(refractDirection(d, n, etas[i], cosIncident, cosTransmitted), 0.0f)
                    : (float4)(0.0f);
}

/* Indices of the HitPoints within their current radius of each point, by the tree walk. */
__kernel void queryEach(__global const float4* points, int count, __global const KdNode* kdNodes,
                        __global const float* kdMaxRadius2, int firstLeaf,
                        __global const HitPoint* hitPoints, __global const HitPointState* states,
                        __global int* matches, int maxMatches, __global int* matchCounts) {
    int q = get_global_id(0);
    if (q >= count) return;
    float3 p = points[q].xyz;
    int found = 0;
    for (int leaf = kdFindLeaf(0, p, kdNodes, kdMaxRadius2, firstLeaf); leaf >= 0;
         leaf = kdFindLeaf(kdSkipSubtree(leaf), p, kdNodes, kdMaxRadius2, firstLeaf)) {
        for (int i = kdNodes[leaf].first; i < kdNodes[leaf].first + kdNodes[leaf].count; ++i) {
            float3 d = p - hitPoints[i].position.xyz;
            if (dot(d, d) <= states[i].radius2) {
                if (found < maxMatches) matches[q * maxMatches + found] = i;
                ++found;
            }
        }
    }
    matchCounts[q] = found;
}

/* `photons` work-items each offer one photon of equal flux to the same HitPoint. */
__kernel void feedOneHitPoint(__global HitPointState* state, float distance2, float4 flux,
                              __global const float* radius2Table, ScheduleTail schedule, uint photons) {
    if (get_global_id(0) < photons) updateHitPoint(state, distance2, flux.xyz, radius2Table, schedule);
}

/* As if m photons of the given flux had arrived in this batch (the batch rule's sums). */
__kernel void addBatch(__global HitPointState* state, uint m, float4 flux) {
    state->batchCount += m;
    float components[3] = {flux.x, flux.y, flux.z};
#ifdef ACCUMULATE_DOUBLE
    for (int c = 0; c < 3; ++c)
        state->batchFluxBits[c] = as_ulong(as_double(state->batchFluxBits[c]) + (double)components[c] * m);
#else
    __global float* sum = (__global float*)state->batchFluxBits;
    for (int c = 0; c < 3; ++c) sum[c] += components[c] * (float)m;
#endif
}

/* The first random number of photon streams[i], to check that 64-bit stream indices differ. */
__kernel void firstRandom(__global const ulong* streams, __global uint* out, ulong seed, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    Rng rng = rngCreate(seed, streams[i]);
    out[i] = rngNextUint(&rng);
}

/* Photon i's emission from the lights; flux.w = 0. */
__kernel void emitEach(__global const Light* lights, int lightCount, __global const EmissionCone* cones,
                       __global float4* origins, __global float4* directions, __global float4* fluxes,
                       ulong seed, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    Rng rng = rngCreate(seed, (ulong)i);
    float3 origin, direction, flux;
    SceneView scene = {0};
    scene.lights = lights;
    scene.lightCount = lightCount;
    EmissionStratum independent = {0, 0, 0, 0};
    emitPhoton(&scene, cones, 0, 0, 1.0f, &rng, independent, &origin, &direction, &flux);
    origins[i] = (float4)(origin, 0.0f);
    directions[i] = (float4)(direction, 0.0f);
    fluxes[i] = (float4)(flux, 0.0f);
}

/* sizeof each struct that crosses to the device, to compare with the host's. */
__kernel void structSizes(__global int* sizes) {
    sizes[0] = sizeof(Primitive);
    sizes[1] = sizeof(Material);
    sizes[2] = sizeof(Light);
    sizes[3] = sizeof(EmissionCone);
    sizes[4] = sizeof(BvhNode);
    sizes[5] = sizeof(KdNode);
    sizes[6] = sizeof(HitPoint);
    sizes[7] = sizeof(HitPointState);
    sizes[8] = sizeof(Camera);
    sizes[9] = sizeof(ScheduleTail);
    sizes[10] = sizeof(EyePassParameters);
    sizes[11] = sizeof(PhotonPassParameters);
    sizes[12] = sizeof(DirectLightParameters);
    sizes[13] = sizeof(Instance);
    sizes[14] = sizeof(AuxiliaryParameters);
}

__kernel void structOffsets(__global int* offsets) {
    int n = 0;
#define STRUCT_FIELD(type, field) offsets[n++] = (int)__builtin_offsetof(type, field);
#include "struct_fields.h"
#undef STRUCT_FIELD
}

/* Bounce i off a diffuse surface at `point` with `normal`, guided toward the spheres. */
__kernel void bounceEach(float4 point, float4 normal, __global const float4* spheres, int sphereCount, float boost,
                         __global float4* directions, ulong seed, int count) {
    int i = get_global_id(0);
    if (i >= count) return;
    Rng rng = rngCreate(seed, (ulong)i);
    float weight;
    float3 direction = guidedBounce(point.xyz, normal.xyz, spheres, sphereCount, boost, &rng, &weight);
    directions[i] = (float4)(direction, weight);
}

/* Photon i deposited as the photon pass does (depositPhoton: the tree walk, the facing test,
 * the HitPoint's weight and response), at points[i] arriving along directions[i] on the side
 * facings[i]. */
__kernel void depositEach(__global const float4* points, __global const float4* facings,
                          __global const float4* directions, __global const float4* fluxes, uint count,
                          __global const HitPoint* hitPoints, __global HitPointState* states,
                          __global const Material* materials, __global const KdNode* kdNodes,
                          __global const float* kdMaxRadius2, int kdFirstLeaf,
                          __global const float* radius2Table, ScheduleTail schedule) {
    uint i = get_global_id(0);
    if (i >= count) return;
    HitPointView view = {hitPoints, states, kdNodes, kdMaxRadius2, radius2Table, schedule, kdFirstLeaf};
    depositPhoton(points[i].xyz, facings[i].xyz, directions[i].xyz, fluxes[i].xyz, &view, materials);
}
