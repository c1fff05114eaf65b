/* Between photon batches: the batch rule's shrink (thesis eqs. 3.2-3.3, one HitPoint per
 * work-item), the per-photon rule's reset of its drained sums, and the kd-tree refit that
 * makes every node carry the largest current radius below it. */
#include "atomics.h"
#include "hitpoint_update.h"
#include "shared/estimator.h"
#include "shared/types.h"

static inline float3 batchSum(__global const HitPointState* state) {
#ifdef ACCUMULATE_DOUBLE
    return (float3)((float)as_double(state->batchFluxBits[0]), (float)as_double(state->batchFluxBits[1]),
                    (float)as_double(state->batchFluxBits[2]));
#else
    return vload3(0, (__global const float*)state->batchFluxBits);
#endif
}

/* Adds x to the unevaluated sum hi + lo (Knuth's two-sum, then renormalised): about 48
 * significant bits from float arithmetic alone, for devices without fp64. It needs IEEE
 * float without reassociation, which OpenCL C gives unless -cl-fast-relaxed-math is set. */
static inline void addCompensated(__global float* hi, __global float* lo, float x) {
    float sum = *hi + x;
    float virtualX = sum - *hi;
    float error = (*hi - (sum - virtualX)) + (x - virtualX);
    float low = *lo + error;
    float high = sum + low;
    *lo = low - (high - sum);
    *hi = high;
}

/* totals: the per-photon rule's running u = tau / R^2 per HitPoint, 32 bytes each, kept on the
 * device so the host never reads the states between batches: 4 doubles (as bits) where the
 * device sums in double, else float pairs hi[0..2], lo[0..2] (then 2 unused floats). */
__kernel void endBatch(__global HitPointState* states, uint hitPointCount, float alpha, __global ulong* totals) {
    uint i = get_global_id(0);
    if (i >= hitPointCount) return;
    __global HitPointState* state = states + i;
#if defined(UPDATE_PER_PHOTON) && defined(ACCUMULATE_DOUBLE)
    for (int c = 0; c < 3; ++c)
        totals[4 * i + c] = as_ulong(as_double(totals[4 * i + c]) + as_double(state->batchFluxBits[c]));
#elif defined(UPDATE_PER_PHOTON)
    __global float* pairs = (__global float*)(totals + 4 * i);
    __global const float* batch = (__global const float*)state->batchFluxBits;
    for (int c = 0; c < 3; ++c) addCompensated(pairs + c, pairs + 3 + c, batch[c]);
#endif
#ifdef UPDATE_BATCH
    uint m = state->batchCount;
    if (m > 0) {
#ifdef COUNTING_UNIT
        float n = (float)state->count;
#else
        float n = alpha * (float)state->count;
#endif
        float ratio = batchShrinkRatio(n, (float)m, alpha);
        /* A radius whose square would underflow freezes the HitPoint, as the per-photon rule
         * does: tau / R^2 would become 0 / 0. */
        if (state->radius2 * ratio >= FLT_MIN) {
            state->radius2 *= ratio;
            state->flux = (state->flux + (float4)(batchSum(state), 0.0f)) * ratio;
            state->count = saturatingAdd(state->count, m);
        }
    }
    state->batchCount = 0;
#endif
    for (int c = 0; c < 4; ++c) state->batchFluxBits[c] = 0;
}

__kernel void refitLeaves(__global const KdNode* kdNodes, __global float* kdMaxRadius2,
                          int firstLeaf, int leafCount, __global const HitPoint* hitPoints,
                          __global const HitPointState* states,
                          __global const float* radius2Table, ScheduleTail schedule) {
    int leaf = get_global_id(0);
    if (leaf >= leafCount) return;
    int node = firstLeaf + leaf;
    float largest = -1.0f; /* an empty leaf is never entered */
    for (int i = kdNodes[node].first; i < kdNodes[node].first + kdNodes[node].count; ++i)
        largest = fmax(largest, currentRadius2(states + hitPoints[i].state, radius2Table, schedule));
    kdMaxRadius2[node] = largest;
}

/* One level of inner nodes, [firstNode, firstNode + nodeCount), from their children. */
__kernel void refitLevel(__global float* kdMaxRadius2, int firstNode, int nodeCount) {
    int index = get_global_id(0);
    if (index >= nodeCount) return;
    int node = firstNode + index;
    kdMaxRadius2[node] = fmax(kdMaxRadius2[2 * node + 1], kdMaxRadius2[2 * node + 2]);
}

/* Several devices and processes (host/render/replicas.cpp): each statistics' batch sums out to
 * the host, to be added over all of them, and the sums back in, 16 to 28 bytes a statistics
 * rather than the 64 of a HitPointState. counts: the per-photon rule's running count (the host
 * takes off the count the batch began with), the batch rule's batchCount. flux: 3 per
 * statistics, IEEE doubles as bits where the device sums in double, else floats as bits in
 * the low half. */
__kernel void exportBatchSums(__global const HitPointState* states, uint stateCount, __global uint* counts, __global ulong* flux) {
    uint i = get_global_id(0);
    if (i >= stateCount) return;
#ifdef UPDATE_PER_PHOTON
    counts[i] = states[i].count;
#else
    counts[i] = states[i].batchCount;
#endif
#ifdef ACCUMULATE_DOUBLE
    for (int c = 0; c < 3; ++c) flux[3 * i + c] = states[i].batchFluxBits[c];
#else
    __global const uint* sum = (__global const uint*)states[i].batchFluxBits;
    for (int c = 0; c < 3; ++c) flux[3 * i + c] = sum[c];
#endif
}

__kernel void importBatchSums(__global HitPointState* states, uint stateCount, __global const uint* counts,
                              __global const ulong* flux) {
    uint i = get_global_id(0);
    if (i >= stateCount) return;
#ifdef UPDATE_PER_PHOTON
    states[i].count = counts[i];
#else
    states[i].batchCount = counts[i];
#endif
#ifdef ACCUMULATE_DOUBLE
    for (int c = 0; c < 3; ++c) states[i].batchFluxBits[c] = flux[3 * i + c];
#else
    __global uint* sum = (__global uint*)states[i].batchFluxBits;
    for (int c = 0; c < 3; ++c) sum[c] = (uint)flux[3 * i + c];
#endif
}

/* An SPPM eye pass split over devices sets R0 only in the pixels each traced: the radii of
 * the statistics go out from the device that traced them and in to all (4 bytes a pixel). */
__kernel void exportRadii(__global const HitPointState* states, uint firstPixel, uint pixelEnd, __global float* radius2) {
    uint i = firstPixel + get_global_id(0);
    if (i >= pixelEnd) return;
    radius2[i] = states[i].radius2;
}

__kernel void importRadii(__global HitPointState* states, uint stateCount, __global const float* radius2) {
    uint i = get_global_id(0);
    if (i >= stateCount) return;
    states[i].radius2 = radius2[i];
}
