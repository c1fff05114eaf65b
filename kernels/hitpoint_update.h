/* How one photon updates one HitPoint, under the rule the program was built for.
 * Per-photon rule (UPDATE_PER_PHOTON, the thesis' M = 1): the photon claims the HitPoint's
 * next count k -> k + 1, re-testing against R^2(k) after any lost race, so the result equals
 * the sequential algorithm in the order the claims succeeded.
 * Batch rule (Hachisuka's M photons per pass): radius fixed during the batch, sums only.
 *
 * Either rule has two forms. By default each field is its own atomic: a compare-exchange on
 * the count and one loop per component of the sum, four locked instructions a photon. Under
 * UPDATE_LOCKED the statistics' lock word is taken by one compare-exchange and the fields are
 * then read and written plainly (bench/microbenchmarks.cpp: HitPointUpdateLocked against
 * HitPointUpdate). A lock needs its holder to run while others wait for it, which GPUs
 * without independent thread scheduling do not promise, and ordering that OpenCL 1.2 does not
 * give: only PoCL's CPU device on x86 gets it (takesUpdateLocks, host/device/kernel_options.h,
 * says why). Every access under the lock must stay volatile: that, not mem_fence (empty in
 * PoCL), keeps the compiler from moving it past the lock's compare-exchange or release. */
#ifndef PPMCL_HITPOINT_UPDATE_H
#define PPMCL_HITPOINT_UPDATE_H

#include "atomics.h"
#include "shared/estimator.h"
#include "shared/types.h"

/* Per-photon rule: R^2 after k photons, the schedule's R^2(k) for R0 = 1 scaled by these
 * statistics' own R0^2 (a pixel's, in SPPM). */
static inline float radius2AfterCount(__global const HitPointState* state, uint k, __global const float* radius2Table, ScheduleTail schedule) {
    return perPhotonRadius2(state->radius2, k, radius2Table, schedule);
}

/* The radius photons are accepted within now, under the rule the program was built for. */
static inline float currentRadius2(__global const HitPointState* state, __global const float* radius2Table, ScheduleTail schedule) {
#ifdef UPDATE_PER_PHOTON
    return radius2AfterCount(state, state->count, radius2Table, schedule);
#else
    return state->radius2;
#endif
}

/* Tests only: hold the count k that was read until another work-item takes it (or the window
 * ends), so that races happen even where they are rare (PoCL) and the retry path runs. */
static inline void holdRaceWindowForTests(volatile __global uint* count, uint k) {
#ifdef RACE_WINDOW_FOR_TESTS
    for (uint spin = 0; spin < RACE_WINDOW_FOR_TESTS && *count == k; ++spin) {
    }
#endif
}

/* Tests only: batchCount is unused by the per-photon rule, so it can count lost races. */
#if defined(COUNT_LOST_EXCHANGES_FOR_TESTS) && !defined(UPDATE_PER_PHOTON)
#error "COUNT_LOST_EXCHANGES_FOR_TESTS counts in batchCount, which the batch rule uses for M"
#endif
static inline void countLostRaceForTests(__global HitPointState* state) {
#ifdef COUNT_LOST_EXCHANGES_FOR_TESTS
    atomic_inc((volatile __global uint*)&state->batchCount);
#endif
}

#ifdef UPDATE_LOCKED
/* One try: a work-item that fails goes round its loop again rather than spinning here, so
 * work-items run in lockstep (the SIMD lanes of a vectorising CPU compiler) let the holder
 * reach its unlock in the same pass. */
static inline int tryLock(__global HitPointState* state) {
    if (atomic_cmpxchg((volatile __global uint*)&state->lock, 0u, 1u) == 0u) return 1;
    countLostRaceForTests(state);
    return 0;
}

static inline void unlock(__global HitPointState* state) {
    mem_fence(CLK_GLOBAL_MEM_FENCE); /* what OpenCL 1.2 offers; the volatile writes are what order */
    *(volatile __global uint*)&state->lock = 0u;
}

/* The sum's read-modify-write, by the lock's holder only; in double where the device has fp64. */
static inline void addToBatchSumLocked(__global HitPointState* state, float3 value) {
#ifdef ACCUMULATE_DOUBLE
    volatile __global double* sum = (volatile __global double*)state->batchFluxBits;
    sum[0] += (double)value.x;
    sum[1] += (double)value.y;
    sum[2] += (double)value.z;
#else
    volatile __global float* sum = (volatile __global float*)state->batchFluxBits;
    sum[0] += value.x;
    sum[1] += value.y;
    sum[2] += value.z;
#endif
}

/* The update itself, under the lock: the fields are read and written plainly (and volatile:
 * see the top of this file). */
static inline void updateUnderLock(__global HitPointState* state, float distance2, float3 flux,
                            __global const float* radius2Table, ScheduleTail schedule) {
    for (int done = 0; !done;) {
        if (!tryLock(state)) continue;
#ifdef UPDATE_PER_PHOTON
        volatile __global uint* count = (volatile __global uint*)&state->count;
        uint k = *count;
        float radius2 = radius2AfterCount(state, k, radius2Table, schedule);
        holdRaceWindowForTests(count, k);
        if (distance2 <= radius2 && radius2 > 0.0f) {
            addToBatchSumLocked(state, flux / radius2);
            *count = k == COUNT_SATURATED ? k : k + 1;
        }
#else
        volatile __global uint* batchCount = (volatile __global uint*)&state->batchCount;
        uint m = *batchCount;
        holdRaceWindowForTests(batchCount, m);
        *batchCount = m + 1;
        addToBatchSumLocked(state, flux);
#endif
        unlock(state);
        done = 1;
    }
}
#endif

static inline void updateHitPoint(__global HitPointState* state, float distance2, float3 flux,
                           __global const float* radius2Table, ScheduleTail schedule) {
#if defined(UPDATE_LOCKED)
    /* Radii only shrink, so a photon outside R^2 now is outside it under the lock too. */
    if (distance2 > currentRadius2(state, radius2Table, schedule)) return;
    updateUnderLock(state, distance2, flux, radius2Table, schedule);
#elif defined(UPDATE_PER_PHOTON)
    volatile __global uint* count = (volatile __global uint*)&state->count;
    for (;;) {
        uint k = *count;
        float radius2 = radius2AfterCount(state, k, radius2Table, schedule);
        /* R^2 can underflow to 0 (alpha counting with small alpha shrinks as k^(1 - 1/alpha)):
         * such a HitPoint is frozen rather than handed phi / 0; so is one whose R0 is not set. */
        if (distance2 > radius2 || radius2 <= 0.0f) return;
        holdRaceWindowForTests(count, k);
        /* A saturated count freezes the radius instead of wrapping to R0. */
        if (k == COUNT_SATURATED || atomic_cmpxchg(count, k, k + 1) == k) {
            ADD_TO_BATCH_SUM(state, flux / radius2);
            return;
        }
        countLostRaceForTests(state);
    }
#else
    if (distance2 > state->radius2) return;
    atomic_inc((volatile __global uint*)&state->batchCount);
    ADD_TO_BATCH_SUM(state, flux);
#endif
}

#endif
